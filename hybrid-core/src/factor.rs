//! The matrix `M = [∇hⱼ · gᵢ]` of held sliding ([`crate::sliding::held`]) kept factorised
//! for the solves of the equivalent control at every stage: by its diagonal where it is
//! diagonal (decoupled relays, contacts acting on their own slip), by a banded LU where its
//! band is narrow (contacts coupled to their neighbours along a chain), else by dense LU,
//! with the held set it was computed for and room for the vectors a stage works with. The [`crate::eval::Probe`] keeps the last one, so that stages on a
//! constant `M` reuse it and allocate nothing.

use crate::motion::{Held, HELD_WORDS};
use nalgebra::{DMatrix, DVector, Dyn, LU};

/// `M` of the held switches `held` factorised ([`Factored`]).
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
    /// Its diagonal.
    Diagonal(DVector<f64>),
    /// Banded LU with partial pivoting.
    Banded(Banded),
    /// Dense LU with partial pivoting.
    Lu(LU<f64, Dyn, Dyn>),
}

impl Factored {
    /// `m` factorised by its structure: diagonal, banded where `4 (p + q) ≤ k` for its lower
    /// and upper bandwidths `p`, `q` (a solve then costs `O(k (2p + q))` against dense LU's
    /// `O(k²)`), else dense; `None` where it is singular.
    pub(crate) fn new(m: &DMatrix<f64>) -> Option<Factored> {
        let k = m.nrows();
        let (mut lower, mut upper) = (0, 0);
        for c in 0..k {
            for r in 0..k {
                if m[(r, c)] != 0.0 {
                    lower = lower.max(r.saturating_sub(c));
                    upper = upper.max(c.saturating_sub(r));
                }
            }
        }
        if lower == 0 && upper == 0 {
            let d = m.diagonal();
            return (d.iter().all(|&v| v != 0.0 && v.is_finite())).then_some(Factored::Diagonal(d));
        }
        if 4 * (lower + upper) <= k {
            return Banded::new(m.clone(), lower, upper).map(Factored::Banded);
        }
        let lu = m.clone().lu();
        lu.is_invertible().then_some(Factored::Lu(lu))
    }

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
            Factored::Banded(lu) => {
                lu.solve_in_place(b.as_mut_slice());
                true
            }
            Factored::Lu(lu) => lu.solve_mut(b),
        };
        solved && b.as_slice().iter().all(|v| v.is_finite())
    }
}

/// LU with partial pivoting of a matrix of lower bandwidth `p` and upper bandwidth `q`
/// (LAPACK's `gbtf2`): at column `j` the pivot is the largest of rows `j … j + p`, rows
/// swapped over columns `j … j + p + q` only (the fill of `U` is at most `p + q` above the
/// diagonal) and the multipliers left in place, so that the solve applies the swaps and the
/// eliminations of each column in turn. `O(k p (p + q))` to factorise, `O(k (2p + q))` to
/// solve.
pub(crate) struct Banded {
    /// `L` (multipliers, below the diagonal) and `U` in the band of `M`'s storage.
    lu: DMatrix<f64>,
    /// The row swapped with row `j` at column `j`.
    pivots: Vec<usize>,
    lower: usize,
    upper: usize,
}

impl Banded {
    /// The factorisation of `m`, whose entries are zero outside the band; `None` where a
    /// pivot is zero or not finite (singular).
    fn new(mut lu: DMatrix<f64>, lower: usize, upper: usize) -> Option<Banded> {
        let k = lu.nrows();
        let mut pivots = Vec::with_capacity(k);
        for j in 0..k {
            let last = (j + lower).min(k - 1);
            let end = (j + lower + upper).min(k - 1);
            let p = (j..=last)
                .max_by(|&a, &b| lu[(a, j)].abs().total_cmp(&lu[(b, j)].abs()))
                .unwrap_or(j);
            let pivot = lu[(p, j)];
            if pivot == 0.0 || !pivot.is_finite() {
                return None;
            }
            pivots.push(p);
            if p != j {
                for c in j..=end {
                    lu.swap((j, c), (p, c));
                }
            }
            for r in j + 1..=last {
                let l = lu[(r, j)] / pivot;
                lu[(r, j)] = l;
                if l != 0.0 {
                    for c in j + 1..=end {
                        let u = lu[(j, c)];
                        lu[(r, c)] -= l * u;
                    }
                }
            }
        }
        Some(Banded {
            lu,
            pivots,
            lower,
            upper,
        })
    }

    /// `b ← M⁻¹ b`.
    fn solve_in_place(&self, b: &mut [f64]) {
        let k = b.len();
        for (j, &p) in self.pivots.iter().enumerate() {
            b.swap(j, p);
            let bj = b[j];
            let end = (j + self.lower).min(k - 1);
            for (r, br) in b.iter_mut().enumerate().take(end + 1).skip(j + 1) {
                *br -= self.lu[(r, j)] * bj;
            }
        }
        for j in (0..k).rev() {
            let end = (j + self.lower + self.upper).min(k - 1);
            let s: f64 = (j + 1..=end).fold(b[j], |s, c| s - self.lu[(j, c)] * b[c]);
            b[j] = s / self.lu[(j, j)];
        }
    }
}

impl HeldFactor {
    /// The factorisation of `m` for `held`, or `None` where `m` is singular.
    pub(crate) fn new<M>(held: &Held<M>, m: &DMatrix<f64>) -> Option<Box<HeldFactor>> {
        let k = m.nrows();
        let factored = Factored::new(m)?;
        Some(Box::new(HeldFactor {
            held: held.held,
            surfaces: held.surfaces().collect(),
            m: factored,
            size: m.amax(),
            scratch: Scratch {
                u: DVector::zeros(k),
                r: DVector::zeros(k),
            },
        }))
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

#[cfg(test)]
mod tests {
    use super::Factored;
    use nalgebra::{DMatrix, DVector};

    /// A `k × k` matrix of lower and upper bandwidths `p`, `q`, with entries of order one from
    /// a fixed sequence and the diagonal scaled by `diagonal` (small: pivoting needed).
    fn band(k: usize, p: usize, q: usize, diagonal: f64) -> DMatrix<f64> {
        DMatrix::from_fn(k, k, |r, c| {
            if r > c + p || c > r + q {
                return 0.0;
            }
            let v = ((7 * r + 13 * c + 3) % 17) as f64 / 17.0 - 0.45;
            if r == c {
                diagonal * (v + 1.0)
            } else {
                v
            }
        })
    }

    /// Banded solves agree with dense LU's on the same matrices to `10⁻¹²` relative: with
    /// dominant diagonals, with small ones (every column pivots), with a lower band wider than
    /// the upper and the reverse; the structure picked is the one the bandwidths call for.
    #[test]
    fn banded_lu_solves_as_dense_lu_does() {
        for (k, p, q, diagonal) in [
            (12, 1, 1, 4.0),
            (12, 1, 1, 1e-3),
            (16, 2, 1, 1e-2),
            (16, 1, 3, 0.5),
            (64, 1, 1, 1e-3),
        ] {
            let m = band(k, p, q, diagonal);
            let factored = Factored::new(&m).unwrap();
            assert!(matches!(factored, Factored::Banded(_)), "{k} {p} {q}");
            let b = DVector::from_fn(k, |r, _| (r as f64 * 0.37).sin());
            let dense = m.clone().lu().solve(&b).unwrap();
            let mut x = b.clone();
            assert!(factored.solve_in_place(&mut x));
            let error = (&x - &dense).amax() / dense.amax();
            assert!(error < 1e-12, "{k} {p} {q} {diagonal}: {error:e}");
            assert!((&m * &x - &b).amax() < 1e-12 * (m.amax() * x.amax()));
        }
        assert!(matches!(
            Factored::new(&band(6, 1, 1, 1.0)),
            Some(Factored::Lu(_))
        ));
        assert!(matches!(
            Factored::new(&band(6, 0, 0, 1.0)),
            Some(Factored::Diagonal(_))
        ));
    }

    #[test]
    fn a_singular_band_is_none() {
        let mut m = band(12, 1, 1, 2.0);
        for r in 0..12 {
            m[(r, 5)] = 0.0;
        }
        assert!(Factored::new(&m).is_none());
    }
}
