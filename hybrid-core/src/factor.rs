//! The matrix `M = [∇hⱼ · gᵢ]` of held sliding ([`crate::sliding::held`]) kept factorised
//! for the solves of the equivalent control at every stage: by its diagonal where it is
//! diagonal, else by LU, with the held set it was computed for and room for the vectors a
//! stage works with. The [`crate::eval::Probe`] keeps the last one, so that stages on a
//! constant `M` reuse it and allocate nothing.

use crate::motion::{Held, HELD_WORDS};
use nalgebra::{DMatrix, DVector, Dyn, LU};

/// `M` of the held switches `held` factorised: by its diagonal where it is diagonal
/// (decoupled relays, contacts that act on their own slip only), else by LU.
pub(crate) struct HeldFactor {
    /// The held set it was computed for.
    held: [u64; HELD_WORDS],
    /// The held switches, in increasing index.
    pub surfaces: Vec<usize>,
    /// `M`, diagonal or LU-factorised.
    pub m: Factored,
    /// `‖M‖∞` (max entry).
    pub size: f64,
    /// Room for a stage's vectors of `k` entries.
    pub scratch: Scratch,
}

/// A stage's vectors of `k` entries: the control `u` (the last stage's, the predictor of the
/// next), the residual `r` of the tangency.
pub(crate) struct Scratch {
    pub u: DVector<f64>,
    pub r: DVector<f64>,
}

/// `M` factorised.
pub(crate) enum Factored {
    Diagonal(DVector<f64>),
    Lu(LU<f64, Dyn, Dyn>),
}

impl Factored {
    /// `b ← M⁻¹ b`; `false` (and `b` undefined) where `M` is singular or the solution is not
    /// finite.
    pub(crate) fn solve_in_place(&self, b: &mut DVector<f64>) -> bool {
        let solved = match self {
            Factored::Diagonal(d) => {
                for (b, d) in b.as_mut_slice().iter_mut().zip(d.as_slice()) {
                    *b /= d;
                }
                true
            }
            Factored::Lu(lu) => lu.solve_mut(b),
        };
        solved && b.as_slice().iter().all(|v| v.is_finite())
    }
}

impl HeldFactor {
    /// The factorisation of `m` for `held`, or `None` where `m` is singular.
    pub(crate) fn new<M>(held: &Held<M>, m: &DMatrix<f64>) -> Option<HeldFactor> {
        let k = m.nrows();
        let diagonal = (0..k).all(|r| (0..k).all(|c| r == c || m[(r, c)] == 0.0));
        let factored = if diagonal {
            let d = m.diagonal();
            if d.iter().any(|&v| v == 0.0 || !v.is_finite()) {
                return None;
            }
            Factored::Diagonal(d)
        } else {
            let lu = m.clone().lu();
            if !lu.is_invertible() {
                return None;
            }
            Factored::Lu(lu)
        };
        Some(HeldFactor {
            held: held.held,
            surfaces: held.surfaces().collect(),
            m: factored,
            size: m.amax(),
            scratch: Scratch {
                u: DVector::zeros(k),
                r: DVector::zeros(k),
            },
        })
    }

    /// Whether it was computed for the held set of `held`.
    pub(crate) fn is_for<M>(&self, held: &Held<M>) -> bool {
        self.held == held.held
    }

    /// `M⁻¹ b`.
    pub(crate) fn solve(&self, b: &DVector<f64>) -> Option<DVector<f64>> {
        let mut x = b.clone();
        self.m.solve_in_place(&mut x).then_some(x)
    }
}
