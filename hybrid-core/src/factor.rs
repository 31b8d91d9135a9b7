//! The matrix `M = [∇hⱼ · gᵢ]` of held sliding ([`crate::sliding::held`]) kept factorised
//! for the solves of the equivalent control at every stage: by its diagonal where it is
//! diagonal, else by LU, with the held set it was computed for. The [`crate::eval::Probe`]
//! keeps the last one, so that stages on a constant `M` reuse it.

use crate::motion::{Held, HELD_WORDS};
use nalgebra::{DMatrix, DVector, Dyn, LU};

/// `M` of the held switches `held` factorised: by its diagonal where it is diagonal
/// (decoupled relays, contacts that act on their own slip only), else by LU.
pub(crate) struct HeldFactor {
    /// The held set it was computed for.
    held: [u64; HELD_WORDS],
    /// `M`, diagonal or LU-factorised.
    m: Factored,
    /// `‖M‖∞` (max entry).
    size: f64,
}

enum Factored {
    Diagonal(DVector<f64>),
    Lu(LU<f64, Dyn, Dyn>),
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
            m: factored,
            size: m.amax(),
        })
    }

    /// Whether it was computed for the held set of `held`.
    pub(crate) fn is_for<M>(&self, held: &Held<M>) -> bool {
        self.held == held.held
    }

    /// `‖M‖∞` (its largest entry in magnitude).
    pub(crate) fn size(&self) -> f64 {
        self.size
    }

    /// `M⁻¹ b`.
    pub(crate) fn solve(&self, b: &DVector<f64>) -> Option<DVector<f64>> {
        let x = match &self.m {
            Factored::Diagonal(d) => b.component_div(d),
            Factored::Lu(lu) => lu.solve(b)?,
        };
        x.iter().all(|v| v.is_finite()).then_some(x)
    }
}
