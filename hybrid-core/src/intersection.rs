//! Filippov sliding on the intersection of two region surfaces (codimension 2).
//!
//! Around the intersection of `h₀ = 0` and `h₁ = 0` lie four region modes with fields `f_c`,
//! indexed by the corner `c = c₀ + 2c₁` (`cⱼ = 1` on the positive side of `hⱼ`). Filippov's
//! set, the convex hull of the four fields, holds in general a whole segment of vectors
//! tangent to both surfaces; the engine takes the **bilinear** combination of Dieci and Lopez
//! (*Sliding motion on discontinuity surfaces of high co-dimension*, Numer. Math. 117, 2011):
//!
//! ```text
//! v(λ) = (1 − λ₁)[(1 − λ₀) f₀ + λ₀ f₁] + λ₁[(1 − λ₀) f₂ + λ₀ f₃],   λ ∈ [0, 1]²,
//! ```
//!
//! with `λ` chosen so that `v` is tangent to both surfaces, `gⱼ(λ) = dhⱼ/dt|v = 0`:
//!
//! ```text
//! g₀ = (1 − λ₁) A + λ₁ B,   A = (1 − λ₀) n₀₀ + λ₀ n₀₁,   B = (1 − λ₀) n₀₂ + λ₀ n₀₃,
//! g₁ = (1 − λ₁) C + λ₁ D,   C = (1 − λ₀) n₁₀ + λ₀ n₁₁,   D = (1 − λ₀) n₁₂ + λ₀ n₁₃,
//! ```
//!
//! `n_jc = dhⱼ/dt|f_c` the normal components. Eliminating `λ₁` leaves the quadratic
//! `A D − B C = 0` in `λ₀`; `λ₁` follows from the better conditioned of `A/(A − B)` and
//! `C/(C − D)`. For fields that decouple (one relay per surface) `v` is each relay's own
//! Filippov sliding; on a face of the square (`λⱼ ∈ {0, 1}`) it is Filippov sliding on the
//! other surface alone, which is how the motion ends: when `λⱼ` reaches 0 (or 1) the state
//! leaves surface `j` to its negative (positive) side and slides on the other one.

use crate::error::{At, Error};
use crate::model::{Model, State};
use crate::sliding::at;
use crate::trajectory::{Motion, Stats};

/// The four fields around an intersection and their normal components.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Corner<const N: usize> {
    /// `f[c]`, corner `c = c₀ + 2c₁`.
    pub f: [State<N>; 4],
    /// `n[j][c] = dhⱼ/dt` along `f[c]`.
    pub n: [[f64; 4]; 2],
}

/// Bilinear interpolation of four corner values at `λ`.
fn bilinear<T>(v: [T; 4], l: [f64; 2]) -> T
where
    T: Copy + core::ops::Mul<f64, Output = T> + core::ops::Add<Output = T>,
{
    let low = v[0] * (1.0 - l[0]) + v[1] * l[0];
    let high = v[2] * (1.0 - l[0]) + v[3] * l[0];
    low * (1.0 - l[1]) + high * l[1]
}

/// The real roots of `a λ² + b λ + c` (a degree lower when `a` is negligible), stably.
fn quadratic_roots(a: f64, b: f64, c: f64) -> [Option<f64>; 2] {
    let scale = a.abs().max(b.abs()).max(c.abs());
    if scale == 0.0 {
        return [None, None];
    }
    if a.abs() <= 1e-12 * scale {
        return [(b != 0.0).then(|| -c / b), None];
    }
    let disc = b * b - 4.0 * a * c;
    if disc < 0.0 {
        return [None, None];
    }
    let q = -0.5 * (b + b.signum() * disc.sqrt());
    [Some(q / a), (q != 0.0).then(|| c / q)]
}

impl<const N: usize> Corner<N> {
    /// `(A, B, C, D)` of the module docs at `λ₀`.
    fn edges(&self, l0: f64) -> [f64; 4] {
        let lerp = |x: f64, y: f64| (1.0 - l0) * x + l0 * y;
        let [n0, n1] = self.n;
        [
            lerp(n0[0], n0[1]),
            lerp(n0[2], n0[3]),
            lerp(n1[0], n1[1]),
            lerp(n1[2], n1[3]),
        ]
    }

    /// `λ₁` solving both tangency conditions at `λ₀`, from the better conditioned one.
    fn second(&self, l0: f64) -> Option<f64> {
        let [a, b, c, d] = self.edges(l0);
        let (num, den) = if (a - b).abs() >= (c - d).abs() {
            (a, a - b)
        } else {
            (c, c - d)
        };
        (den != 0.0).then(|| num / den)
    }

    /// The weights `λ` of the sliding field: the real solution of `g(λ) = 0` nearest to the
    /// unit square (unclamped), or `None` when there is none.
    pub fn weights(&self) -> Option<[f64; 2]> {
        let [n0, n1] = self.n;
        // A D − B C with A = a0 + a1 λ₀, … (coefficients of λ₀⁰ and λ₀¹).
        let (a0, a1) = (n0[0], n0[1] - n0[0]);
        let (b0, b1) = (n0[2], n0[3] - n0[2]);
        let (c0, c1) = (n1[0], n1[1] - n1[0]);
        let (d0, d1) = (n1[2], n1[3] - n1[2]);
        let qa = a1 * d1 - b1 * c1;
        let qb = a0 * d1 + a1 * d0 - b0 * c1 - b1 * c0;
        let qc = a0 * d0 - b0 * c0;
        let outside = |l: &[f64; 2]| {
            l.iter()
                .map(|&v| (-v).max(v - 1.0).max(0.0))
                .fold(0.0, f64::max)
        };
        quadratic_roots(qa, qb, qc)
            .into_iter()
            .flatten()
            .filter_map(|l0| self.second(l0).map(|l1| [l0, l1]))
            .min_by(|p, q| outside(p).total_cmp(&outside(q)))
    }

    /// Exit functions `[λ₀, 1 − λ₀, λ₁, 1 − λ₁]`, all positive while the sliding lasts; `−1`
    /// each when there is no solution at all.
    pub fn exits(&self) -> [f64; 4] {
        match self.weights() {
            Some([l0, l1]) => [l0, 1.0 - l0, l1, 1.0 - l1],
            None => [-1.0; 4],
        }
    }

    /// The sliding velocity `v(λ)` with `λ` clamped to the unit square (so that stage points of
    /// a step that overshoots the end of the sliding still see a field of Filippov's set).
    pub fn velocity(&self) -> State<N> {
        let l = self.weights().unwrap_or([0.5, 0.5]);
        bilinear(self.f, [l[0].clamp(0.0, 1.0), l[1].clamp(0.0, 1.0)])
    }

    /// The Newton correction `δx` that puts the state back on both surfaces to first order,
    /// moving within Filippov's set: `δx = −[∂v/∂λ₀ ∂v/∂λ₁] M⁻¹ h`, `M = ∂g/∂λ` (`∇hⱼ · ∂v/∂λₖ`),
    /// for surface values `h`. `None` when `M` is singular.
    pub fn correction(&self, h: [f64; 2]) -> Option<State<N>> {
        let l = self.weights()?;
        let dv = |v: [State<N>; 4]| {
            (
                (v[1] - v[0]) * (1.0 - l[1]) + (v[3] - v[2]) * l[1],
                (v[2] * (1.0 - l[0]) + v[3] * l[0]) - (v[0] * (1.0 - l[0]) + v[1] * l[0]),
            )
        };
        let (d0, d1) = dv(self.f);
        let dg = |n: [f64; 4]| {
            (
                (n[1] - n[0]) * (1.0 - l[1]) + (n[3] - n[2]) * l[1],
                (n[2] * (1.0 - l[0]) + n[3] * l[0]) - (n[0] * (1.0 - l[0]) + n[1] * l[0]),
            )
        };
        let (m00, m01) = dg(self.n[0]);
        let (m10, m11) = dg(self.n[1]);
        let det = m00 * m11 - m01 * m10;
        if det == 0.0 || !det.is_finite() {
            return None;
        }
        let mu0 = -(m11 * h[0] - m01 * h[1]) / det;
        let mu1 = -(-m10 * h[0] + m00 * h[1]) / det;
        Some(d0 * mu0 + d1 * mu1)
    }
}

/// The four fields and eight normal components at `(t, x)` around the intersection of
/// `surfaces`, counted and checked for finiteness (an error names the corner's mode).
pub(crate) fn corner_point<Md, const N: usize, const S: usize>(
    model: &Md,
    surfaces: [usize; 2],
    modes: [Md::Mode; 4],
    t: f64,
    x: &State<N>,
    stats: &mut Stats,
) -> Result<Corner<N>, Error>
where
    Md: Model<N, S>,
{
    let here = |m: Md::Mode| -> At { at(t, &Motion::Mode(m), x) };
    let mut f = [State::<N>::zeros(); 4];
    let mut n = [[0.0; 4]; 2];
    for c in 0..4 {
        f[c] = model.field(modes[c], t, x);
        if !f[c].iter().all(|v| v.is_finite()) {
            return Err(Error::NonFiniteField(here(modes[c])));
        }
        for j in 0..2 {
            n[j][c] = model.surface_rate(surfaces[j], t, x, &f[c]);
            if !n[j][c].is_finite() {
                return Err(Error::NonFiniteSurface {
                    surface: surfaces[j],
                    at: here(modes[c]),
                });
            }
        }
    }
    stats.field_evaluations += 4;
    stats.surface_evaluations += 8;
    Ok(Corner { f, n })
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::vector;

    /// Two decoupled relays `x' = −sign(x) + a`, `y' = −sign(y) + b`: each slides on its own,
    /// `λ₀ = (1 + a)/2`, `λ₁ = (1 + b)/2`, `v = 0`.
    #[test]
    fn decoupled_relays_give_each_relay_its_own_sliding() {
        let (a, b) = (0.5, -0.3);
        let f = |c: usize| {
            let sx = if c & 1 == 1 { -1.0 } else { 1.0 };
            let sy = if c & 2 == 2 { -1.0 } else { 1.0 };
            vector![sx + a, sy + b]
        };
        let fs = [f(0), f(1), f(2), f(3)];
        let corner = Corner {
            f: fs,
            n: [fs.map(|v| v[0]), fs.map(|v| v[1])],
        };
        let [l0, l1] = corner.weights().unwrap();
        assert!(
            (l0 - 0.75).abs() < 1e-15 && (l1 - 0.35).abs() < 1e-15,
            "{l0} {l1}"
        );
        assert!(corner.velocity().amax() < 1e-15);
        // The correction returns a displaced state to both surfaces at once (linear fields).
        let dx = corner.correction([0.01, -0.02]).unwrap();
        assert!(
            (dx[0] + 0.01).abs() < 1e-15 && (dx[1] - 0.02).abs() < 1e-15,
            "{dx}"
        );
    }

    /// A coupled case solved by hand: the velocity found is tangent to both surfaces.
    #[test]
    fn coupled_fields_give_a_velocity_tangent_to_both_surfaces() {
        let fs = [
            vector![1.0, 0.7, 0.2],
            vector![-0.8, 1.1, -0.4],
            vector![1.3, -0.9, 0.5],
            vector![-0.6, -1.2, 0.1],
        ];
        // h₀ = x₀ + 0.2 x₂, h₁ = x₁ − 0.1 x₀.
        let n0 = fs.map(|v| v[0] + 0.2 * v[2]);
        let n1 = fs.map(|v| v[1] - 0.1 * v[0]);
        let corner = Corner { f: fs, n: [n0, n1] };
        let l = corner.weights().unwrap();
        assert!(l.iter().all(|&v| (0.0..=1.0).contains(&v)), "{l:?}");
        let v = corner.velocity();
        assert!((v[0] + 0.2 * v[2]).abs() < 1e-15 && (v[1] - 0.1 * v[0]).abs() < 1e-15);
    }

    #[test]
    fn quadratic_roots_are_stable() {
        // (λ − 1e-9)(λ − 2): the small root to full relative accuracy.
        let r = quadratic_roots(1.0, -(2.0 + 1e-9), 2e-9);
        let small = r.into_iter().flatten().fold(f64::INFINITY, f64::min);
        assert!((small - 1e-9).abs() < 1e-24, "{small}");
        assert_eq!(quadratic_roots(0.0, 2.0, -1.0), [Some(0.5), None]);
        assert_eq!(quadratic_roots(1.0, 0.0, 1.0), [None, None]);
    }
}
