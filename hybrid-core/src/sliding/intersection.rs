//! Filippov sliding on the intersection of `k` region surfaces (`2 ≤ k ≤ MAX_SURFACES`).
//!
//! Around the intersection of `h₀ = … = h_{k−1} = 0` lie `2ᵏ` region modes with fields `f_c`,
//! indexed by the corner `c = Σⱼ cⱼ 2ʲ` (`cⱼ = 1` on the positive side of `hⱼ`, the surfaces in
//! index order). Filippov's set, the convex hull of the fields, holds in general a whole
//! family of vectors tangent to all surfaces; the engine takes the **multilinear**
//! combination of Dieci and Lopez (*Sliding motion on discontinuity surfaces of high
//! co-dimension*, Numer. Math. 117, 2011):
//!
//! ```text
//! v(λ) = Σ_c w_c(λ) f_c,   w_c(λ) = Πⱼ (cⱼ λⱼ + (1 − cⱼ)(1 − λⱼ)),   λ ∈ [0, 1]ᵏ,
//! ```
//!
//! with `λ` chosen so that `v` is tangent to every surface, `gⱼ(λ) = Σ_c w_c(λ) n_jc = 0`,
//! `n_jc = dhⱼ/dt|f_c` the normal components. For two surfaces (bilinear) this is solved in
//! closed form: with `A = (1 − λ₀) n₀₀ + λ₀ n₀₁`, `B = (1 − λ₀) n₀₂ + λ₀ n₀₃` and `C`, `D` the
//! same for `n₁`, `g₀ = (1 − λ₁) A + λ₁ B`, `g₁ = (1 − λ₁) C + λ₁ D`; eliminating `λ₁` leaves
//! the quadratic `A D − B C = 0` in `λ₀`, and `λ₁` follows from the better conditioned of
//! `A/(A − B)` and `C/(C − D)`. For three, Newton's method from the centre of the cube.
//!
//! For fields that decouple (one relay per surface) `v` is each relay's own Filippov sliding.
//! On a face of the cube (`λⱼ ∈ {0, 1}`) it is the same construction on the other surfaces
//! alone, which is how the motion ends: when `λⱼ` reaches 0 (or 1) the state leaves surface `j`
//! to its negative (positive) side and slides on the others.
//!
//! Where on two surfaces no weights in the square hold the state (at an arrival, or at a face
//! whose pair of modes does not press into the remaining surface, or at a fold where the
//! weights cease to exist), [`Corner::leave`] finds the motion consistent with all four fields.
//!
//! A fold is where the discriminant `Δ = b² − 4ac` of the quadratic `a λ₀² + b λ₀ + c` falls
//! through zero. Both roots meet there and move as `±√Δ`, so the sliding velocity has a
//! square-root singularity in its derivative at the fold. Its scaled value
//! `δ = Δ / (b² + 4|ac|) ∈ [−1, 1]` is an exit function of its own ([`FOLD_EXIT`]). The step
//! loop keeps steps that approach a fold inside the region where the velocity is smooth
//! ([`fold_step`]).

use crate::error::{At, Error, Fault, SurfaceRef};
use crate::eval::{at, Probe};
use crate::geometry::{gradient, newton_onto};
use crate::model::{Model, State};
use crate::motion::Intersection;
use crate::motion::Motion;
use crate::motion::{corner_side, Exits, CORNERS, MAX_SURFACES};
use crate::stepper::Rhs;

/// The exit function of a fold on two surfaces: after `λ₀, 1 − λ₀, λ₁, 1 − λ₁` comes the
/// scaled discriminant `δ` (module docs).
pub(crate) const FOLD_EXIT: usize = 4;

/// The largest step towards a fold of an intersection's weights, from the scaled
/// discriminant `δ₀` at the start of a step of length `dt` and `δ₁` at its end: a quarter of
/// the time `δ₁ / ((δ₀ − δ₁)/dt)` that `δ` takes to reach zero at its current rate, while it
/// is falling and that time exceeds `floor`; `None` otherwise.
///
/// The velocity `v` behaves as `√(t_fold − t)` there, its Taylor series about a point at
/// distance `d` from the fold converges within `d`, and a step of length `d/4` stays inside
/// that disc: its error estimate then measures its error (at `h ≈ d` the two parted by two
/// orders of magnitude). The steps approach the fold geometrically, and the one that is left
/// within `floor` of it (a thousand event tolerances) crosses it.
pub(crate) fn fold_step(d0: f64, d1: f64, dt: f64, floor: f64) -> Option<f64> {
    if !(d1 > 0.0 && d1 < d0 && d0.is_finite() && dt > 0.0) {
        return None;
    }
    let to_fold = d1 * dt / (d0 - d1);
    (to_fold > floor).then_some(0.25 * to_fold)
}

/// Weights `λ` (the first `k` are used).
pub(crate) type Weights = [f64; MAX_SURFACES];

/// The fields around an intersection of `k` surfaces and their normal components.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Corner<const N: usize> {
    /// Number of surfaces.
    pub k: usize,
    /// `f[c]` for the corners `c < 2ᵏ`.
    pub f: [State<N>; CORNERS],
    /// `n[j][c] = dhⱼ/dt` along `f[c]`.
    pub n: [[f64; CORNERS]; MAX_SURFACES],
}

/// `w_c(λ)` over the first `k` weights.
fn weight(c: usize, l: &Weights, k: usize) -> f64 {
    (0..k)
        .map(|j| if c >> j & 1 == 1 { l[j] } else { 1.0 - l[j] })
        .product()
}

/// `∂w_c/∂λᵢ`.
fn weight_slope(c: usize, i: usize, l: &Weights, k: usize) -> f64 {
    let sign = if c >> i & 1 == 1 { 1.0 } else { -1.0 };
    sign * (0..k)
        .filter(|&j| j != i)
        .map(|j| if c >> j & 1 == 1 { l[j] } else { 1.0 - l[j] })
        .product::<f64>()
}

/// The real roots of `a λ² + b λ + c` by branch, `[(−b − √Δ)/2a, (−b + √Δ)/2a]` (`Δ = b² −
/// 4ac`), computed stably; where `a` is negligible, the one finite root `−c/b` on the branch
/// it continues (`+` for `b > 0`, `−` for `b < 0`).
fn quadratic_roots(a: f64, b: f64, c: f64) -> [Option<f64>; 2] {
    let scale = a.abs().max(b.abs()).max(c.abs());
    if scale == 0.0 {
        return [None, None];
    }
    if a.abs() <= 1e-12 * scale {
        let root = (b != 0.0).then(|| -c / b);
        return if b > 0.0 { [None, root] } else { [root, None] };
    }
    let disc = b * b - 4.0 * a * c;
    if disc < 0.0 {
        return [None, None];
    }
    // q/a is the root of branch −sign(b), c/q that of branch +sign(b).
    let q = -0.5 * (b + b.signum() * disc.sqrt());
    let (by_q, by_c) = (Some(q / a), (q != 0.0).then(|| c / q));
    if b.is_sign_negative() {
        [by_c, by_q]
    } else {
        [by_q, by_c]
    }
}

/// Solves the `k × k` system `m x = r` (`k ≤ 3`) by Gaussian elimination with partial
/// pivoting; `None` when it is singular.
fn solve(mut m: [[f64; MAX_SURFACES]; MAX_SURFACES], mut r: Weights, k: usize) -> Option<Weights> {
    for col in 0..k {
        let pivot = (col..k).max_by(|&a, &b| m[a][col].abs().total_cmp(&m[b][col].abs()))?;
        if m[pivot][col] == 0.0 || !m[pivot][col].is_finite() {
            return None;
        }
        m.swap(col, pivot);
        r.swap(col, pivot);
        let (pivot_row, pivot_r) = (m[col], r[col]);
        for (row, rr) in m.iter_mut().zip(r.iter_mut()).take(k).skip(col + 1) {
            let f = row[col] / pivot_row[col];
            for (v, p) in row.iter_mut().zip(&pivot_row).take(k).skip(col) {
                *v -= f * p;
            }
            *rr -= f * pivot_r;
        }
    }
    let mut x = [0.0; MAX_SURFACES];
    for row in (0..k).rev() {
        let s: f64 = (row + 1..k).map(|c| m[row][c] * x[c]).sum();
        x[row] = (r[row] - s) / m[row][row];
    }
    Some(x)
}

impl<const N: usize> Corner<N> {
    fn corners(&self) -> usize {
        1 << self.k
    }

    /// `gⱼ(λ)` for `j < k`.
    fn tangency(&self, l: &Weights) -> Weights {
        let mut g = [0.0; MAX_SURFACES];
        for (j, gj) in g.iter_mut().enumerate().take(self.k) {
            *gj = (0..self.corners())
                .map(|c| weight(c, l, self.k) * self.n[j][c])
                .sum();
        }
        g
    }

    /// `∂gⱼ/∂λᵢ`.
    fn jacobian(&self, l: &Weights) -> [[f64; MAX_SURFACES]; MAX_SURFACES] {
        let mut m = [[0.0; MAX_SURFACES]; MAX_SURFACES];
        for (j, row) in m.iter_mut().enumerate().take(self.k) {
            for (i, mji) in row.iter_mut().enumerate().take(self.k) {
                *mji = (0..self.corners())
                    .map(|c| weight_slope(c, i, l, self.k) * self.n[j][c])
                    .sum();
            }
        }
        m
    }

    /// `(A, B, C, D)` of the module docs at `λ₀` (two surfaces).
    fn edges(&self, l0: f64) -> [f64; 4] {
        let lerp = |x: f64, y: f64| (1.0 - l0) * x + l0 * y;
        let [n0, n1, _] = self.n;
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

    /// The scaled discriminant `δ = (b² − 4ac)/(b² + 4|ac|)` of the quadratic (two surfaces):
    /// negative past a fold; `+∞` where `a` is negligible ([`quadratic_roots`] then solves
    /// a linear equation, which has no fold).
    fn fold_value([qa, qb, qc]: [f64; 3]) -> f64 {
        let scale = qb * qb + 4.0 * (qa * qc).abs();
        if qa.abs() <= 1e-12 * qa.abs().max(qb.abs()).max(qc.abs()) || scale == 0.0 {
            return f64::INFINITY;
        }
        (qb * qb - 4.0 * qa * qc) / scale
    }

    /// Two surfaces: the solutions by branch, one per real root `λ₀` of the quadratic
    /// ([`quadratic_roots`]).
    fn bilinear_weights(&self) -> [Option<Weights>; 2] {
        let [qa, qb, qc] = self.quadratic();
        quadratic_roots(qa, qb, qc).map(|root| root.and_then(|l0| self.completed(l0)))
    }

    /// The weights `[λ₀, λ₁]` from `λ₀` ([`Self::second`]).
    fn completed(&self, l0: f64) -> Option<Weights> {
        self.second(l0).map(|l1| [l0, l1, 0.0])
    }

    /// The coefficients `[a, b, c]` of the quadratic `A D − B C = a λ₀² + b λ₀ + c` (two
    /// surfaces).
    fn quadratic(&self) -> [f64; 3] {
        let [n0, n1, _] = self.n;
        // A = a0 + a1 λ₀, … (coefficients of λ₀⁰ and λ₀¹).
        let (a0, a1) = (n0[0], n0[1] - n0[0]);
        let (b0, b1) = (n0[2], n0[3] - n0[2]);
        let (c0, c1) = (n1[0], n1[1] - n1[0]);
        let (d0, d1) = (n1[2], n1[3] - n1[2]);
        [
            a1 * d1 - b1 * c1,
            a0 * d1 + a1 * d0 - b0 * c1 - b1 * c0,
            a0 * d0 - b0 * c0,
        ]
    }

    /// Two surfaces past a fold (no real root): the weights at the vertex of the quadratic,
    /// `λ₀ = −b/2a`, where both roots met at the fold, so that the velocity of stage points
    /// past the fold continues the one at the fold.
    /// `[a, b, c]` are the quadratic's coefficients ([`Self::quadratic`]).
    fn vertex(&self, [qa, qb, qc]: [f64; 3]) -> Option<Weights> {
        if qa.abs() <= 1e-12 * qa.abs().max(qb.abs()).max(qc.abs()) {
            return None;
        }
        self.completed(-qb / (2.0 * qa))
    }

    /// Three surfaces: Newton's method on `g(λ) = 0` from the centre of the cube, accepted when
    /// `|g|` falls to `1e-12` of the largest normal component.
    fn newton_weights(&self) -> Option<Weights> {
        let tol = self.rounding();
        let mut l = [0.5; MAX_SURFACES];
        for _ in 0..50 {
            let g = self.tangency(&l);
            if g[..self.k].iter().all(|v| v.abs() <= tol) {
                return Some(l);
            }
            let step = solve(self.jacobian(&l), g, self.k)?;
            for j in 0..self.k {
                l[j] -= step[j];
            }
            if !l.iter().all(|v| v.is_finite()) {
                return None;
            }
        }
        None
    }

    /// The weights `λ` of the sliding field (unclamped) on `branch`, or `None` where that
    /// solution does not exist (or, for three surfaces, Newton's method does not find one).
    ///
    /// On two surfaces the tangency conditions have up to two solutions, one per root of the
    /// quadratic in `λ₀`: `branch` 0 takes `(−b − √Δ)/2a`, 1 takes `(−b + √Δ)/2a`. Where both
    /// lie in the square the sliding vector is not unique; a motion keeps the branch it
    /// entered on, so that its velocity is continuous, up to where that branch leaves the
    /// square (or ceases to exist at a fold). There it ends, or, at a face the motion cannot
    /// leave by, goes on with the other branch where that lies inside the square. On three
    /// surfaces `branch` is not used.
    pub fn weights(&self, branch: u8) -> Option<Weights> {
        match self.k {
            2 => self.on_branch(self.quadratic(), branch),
            _ => self.newton_weights(),
        }
    }

    /// Two surfaces: the weights on `branch` from the quadratic's coefficients `[a, b, c]`.
    fn on_branch(&self, [qa, qb, qc]: [f64; 3], branch: u8) -> Option<Weights> {
        quadratic_roots(qa, qb, qc)[usize::from(branch & 1)].and_then(|l0| self.completed(l0))
    }

    /// The solution nearest to the unit cube and its branch (the lower branch on a tie).
    pub fn nearest(&self) -> Option<(Weights, u8)> {
        match self.k {
            2 => self
                .bilinear_weights()
                .into_iter()
                .zip(0u8..)
                .filter_map(|(l, b)| l.map(|l| (l, b)))
                .min_by(|p, q| outside(&p.0, 2).total_cmp(&outside(&q.0, 2))),
            _ => self.newton_weights().map(|l| (l, 0)),
        }
    }

    /// The branch of a solution that lies in the unit cube within `1e-9`, if any
    /// ([`Self::nearest`]).
    pub fn inside(&self) -> Option<u8> {
        self.nearest()
            .filter(|(l, _)| outside(l, self.k) <= 1e-9)
            .map(|(_, b)| b)
    }

    /// The sliding velocity and the exit functions, from the solution on `branch`:
    /// `v(λ)` with `λ` clamped to the unit cube (so that stage points of a step that overshoots
    /// the end of the sliding still see a field of Filippov's set), and
    /// `[λ₀, 1 − λ₀, λ₁, 1 − λ₁, …]`, all positive while the sliding lasts (`+∞` past the `k`
    /// surfaces; `−1` each when there is no solution on `branch`). On two surfaces the fifth is
    /// the scaled discriminant `δ` ([`FOLD_EXIT`]), and past a fold, where the branch has ceased
    /// to exist, both the velocity and the weights' exit values take the weights at the vertex
    /// of the quadratic, which continue those at the fold: `δ` alone marks the fold.
    pub fn solve(&self, branch: u8) -> (State<N>, Exits) {
        let mut e = [f64::INFINITY; 2 * MAX_SURFACES];
        let weights = match self.k {
            2 => {
                let q = self.quadratic();
                e[FOLD_EXIT] = Self::fold_value(q);
                self.on_branch(q, branch).or_else(|| self.vertex(q))
            }
            _ => self.newton_weights(),
        };
        for j in 0..self.k {
            (e[2 * j], e[2 * j + 1]) = match weights {
                Some(l) => (l[j], 1.0 - l[j]),
                None => (-1.0, -1.0),
            };
        }
        let l = weights
            .unwrap_or([0.5; MAX_SURFACES])
            .map(|v| v.clamp(0.0, 1.0));
        let v =
            (0..self.corners()).fold(State::zeros(), |v, c| v + self.f[c] * weight(c, &l, self.k));
        (v, e)
    }
}

/// The Newton correction `δx` that puts a state with surface values `h` back on all `k`
/// surfaces to first order, orthogonally: the least-norm solution of `G δx = −h`, the rows of
/// `G` the gradients `∇hⱼ`, `δx = Gᵀ μ` with `G Gᵀ μ = −h`. `None` when `G Gᵀ` is exactly
/// singular (or not finite); nearly dependent gradients give a large correction, which the
/// caller's threshold then sees.
///
/// Orthogonal rather than within Filippov's set (along `∂v/∂λᵢ`, `∂g/∂λ μ = −h`): that one has
/// a tangential part of order `|h| / |det ∂g/∂λ|`, unbounded where `∂g/∂λ` becomes singular,
/// as it does at a tangential exit from the intersection.
pub(crate) fn onto_surfaces<const N: usize>(g: &[State<N>], h: &Weights) -> Option<State<N>> {
    let k = g.len();
    let mut m = [[0.0; MAX_SURFACES]; MAX_SURFACES];
    for (i, row) in m.iter_mut().enumerate().take(k) {
        for (j, v) in row.iter_mut().enumerate().take(k) {
            *v = g[i].dot(&g[j]);
        }
    }
    let mu = solve(m, h.map(|v| -v), k)?;
    let dx = g
        .iter()
        .zip(&mu)
        .fold(State::<N>::zeros(), |dx, (gj, m)| dx + gj * *m);
    dx.iter().all(|v| v.is_finite()).then_some(dx)
}

/// How the motion leaves a corner of two surfaces where no sliding on their intersection holds
/// it ([`Corner::leave`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Leave {
    /// In the mode at corner `c`, whose field moves into its own region across both surfaces.
    Mode(usize),
    /// Sliding on surface `j` (0 or 1, in the corner's order) between the two corners on the
    /// `positive` (or negative) side of the other surface, into which the sliding field moves.
    Slide {
        /// The surface slid along.
        j: usize,
        /// The side of the other surface.
        positive: bool,
    },
}

impl<const N: usize> Corner<N> {
    /// `10⁻¹²` of the largest normal component: below it a normal component is rounding.
    pub fn rounding(&self) -> f64 {
        let scale = self.n[..self.k]
            .iter()
            .flat_map(|row| row[..self.corners()].iter())
            .fold(0.0f64, |m, v| m.max(v.abs()));
        1e-12 * scale
    }

    /// The motions leaving a corner of two surfaces consistently, by the signs of the normal
    /// components `n_jc` (ignoring those within `10⁻¹²` of the largest, which are rounding):
    ///
    /// * sliding on surface `j` on side `σ` of the other surface `o`: the two corners there
    ///   press into `j` (`n_j = +` on its negative side, `−` on its positive side), and their
    ///   Filippov combination `w n_o,c⁻ + (1 − w) n_o,c⁺`, `w = n_j,c⁺/(n_j,c⁺ − n_j,c⁻)`, moves
    ///   into side `σ` of `o`;
    /// * the mode at corner `c`: its field moves into its own side of both surfaces.
    ///
    /// In that order of preference (slides before modes, positive sides first): the first one
    /// that holds, or `None` when none does. Where the fields' convex hull holds a vector
    /// tangent to both surfaces but none of these hold, the solution stays at the corner.
    /// `except` is a slide known not to leave (tangent to the other surface, and returning to
    /// it to second order), which the first-order signs cannot tell. For a corner of two
    /// surfaces (`k = 2`) only.
    pub fn leave(&self, except: Option<Leave>) -> Option<Leave> {
        debug_assert_eq!(self.k, 2, "a corner of two surfaces");
        let n = &self.n;
        let tol = self.rounding();
        let sign = |c: usize, j: usize| f64::from(corner_side(c, j));
        for j in 0..2 {
            let o = 1 - j;
            for positive in [true, false] {
                let minus = usize::from(positive) << o;
                let plus = minus | 1 << j;
                let (a, b) = (n[j][minus], n[j][plus]);
                if !(a > tol && b < -tol) || except == Some(Leave::Slide { j, positive }) {
                    continue;
                }
                let w = b / (b - a);
                let rate = w * n[o][minus] + (1.0 - w) * n[o][plus];
                if rate * sign(minus, o) > tol {
                    return Some(Leave::Slide { j, positive });
                }
            }
        }
        (0..4)
            .rev()
            .find(|&c| (0..2).all(|j| n[j][c] * sign(c, j) > tol))
            .map(Leave::Mode)
    }
}

/// Whether the first `k` weights lie inside the unit cube, `1e-9` or more from its faces (where
/// no exit function is about to fire).
pub(crate) fn interior(l: &Weights, k: usize) -> bool {
    l[..k].iter().all(|v| (1e-9..=1.0 - 1e-9).contains(v))
}

/// How far the first `k` weights lie outside the unit cube (0 inside).
fn outside(l: &Weights, k: usize) -> f64 {
    l[..k]
        .iter()
        .map(|&v| (-v).max(v - 1.0).max(0.0))
        .fold(0.0, f64::max)
}

/// The fields and normal components at `(t, x)` around the intersection of `surfaces`
/// (`modes[c]` at corner `c`), counted and checked for finiteness (an error names the
/// corner's mode).
pub(crate) fn corner_point<Md, const N: usize, const S: usize>(
    probe: &mut Probe<'_, Md, N, S>,
    surfaces: &[usize],
    modes: &[Md::Mode],
    t: f64,
    x: &State<N>,
) -> Result<Corner<N>, Fault>
where
    Md: Model<N, S>,
{
    let here = |m: Md::Mode| -> At { at(probe.model, t, &Motion::Mode(m), x) };
    let k = surfaces.len();
    let mut f = [State::<N>::zeros(); CORNERS];
    let mut n = [[0.0; CORNERS]; MAX_SURFACES];
    for (c, &mode) in modes.iter().enumerate().take(1 << k) {
        f[c] = probe.model.field(mode, t, x);
        if !f[c].iter().all(|v| v.is_finite()) {
            return Err(Fault::from(Error::NonFiniteField(here(mode))));
        }
        for (j, &surface) in surfaces.iter().enumerate() {
            n[j][c] = probe.model.surface_rate(surface, t, x, &f[c]);
            if !n[j][c].is_finite() {
                return Err(Fault::from(Error::NonFiniteSurface {
                    surface: SurfaceRef::of(probe.model, surface),
                    at: here(mode),
                }));
            }
        }
    }
    probe.stats.field_evaluations += 1 << k;
    probe.stats.surface_evaluations += k << k;
    Ok(Corner { k, f, n })
}

/// [`corner_point`] for the `count` surfaces and `2^count` modes of a
/// [`Motion::Intersection`].
pub(crate) fn intersection_point<Md, const N: usize, const S: usize>(
    probe: &mut Probe<'_, Md, N, S>,
    surfaces: &[usize; MAX_SURFACES],
    count: u8,
    modes: &[Md::Mode; CORNERS],
    t: f64,
    x: &State<N>,
) -> Result<Corner<N>, Fault>
where
    Md: Model<N, S>,
{
    let k = usize::from(count);
    corner_point(probe, &surfaces[..k], &modes[..1 << k], t, x)
}

/// The stages of a step sliding on an intersection, each leaving its exit values.
pub(crate) struct IntersectionStage<'a, 'm, Md, const N: usize, const S: usize>
where
    Md: Model<N, S>,
{
    pub probe: &'a mut Probe<'m, Md, N, S>,
    pub on: Intersection<Md::Mode>,
}

impl<Md, const N: usize, const S: usize> Rhs<N> for IntersectionStage<'_, '_, Md, N, S>
where
    Md: Model<N, S>,
{
    type Extra = Exits;

    fn eval(&mut self, t: f64, x: &State<N>) -> Result<(State<N>, Exits), Fault> {
        intersection_eval(self.probe, &self.on, t, x)
    }

    /// `N − count`: the motion keeps the state on `count` surfaces.
    fn degrees_of_freedom(&self) -> usize {
        N.saturating_sub(usize::from(self.on.count)).max(1)
    }
}

/// The velocity of sliding on the intersection `on` at `(t, x)`, checked for finiteness, with
/// its exit values (one solution for the weights, on its branch, serves both).
pub(crate) fn intersection_eval<Md, const N: usize, const S: usize>(
    probe: &mut Probe<'_, Md, N, S>,
    on: &Intersection<Md::Mode>,
    t: f64,
    x: &State<N>,
) -> Result<(State<N>, Exits), Fault>
where
    Md: Model<N, S>,
{
    let point = intersection_point(probe, &on.surfaces, on.count, &on.modes, t, x)?;
    let (v, e) = point.solve(u8::from(on.branch));
    if v.iter().all(|c| c.is_finite()) {
        Ok((v, e))
    } else {
        let motion = Motion::Intersection(Intersection { entered: 0, ..*on });
        Err(Fault::from(Error::NonFiniteField(at(
            probe.model,
            t,
            &motion,
            x,
        ))))
    }
}

/// Projects a state sliding on the intersection `on` back onto all its surfaces by the
/// orthogonal Newton step ([`onto_surfaces`]), and says whether it moved; skipped, and a
/// second step not taken, while the correction is below a thousandth of the tolerance (the
/// scaled norm with `(atol, rtol)`).
pub(crate) fn onto_intersection<Md, const N: usize, const S: usize>(
    probe: &mut Probe<'_, Md, N, S>,
    on: Intersection<Md::Mode>,
    t: f64,
    x: &mut State<N>,
    scale: (f64, f64),
) -> Result<bool, Fault>
where
    Md: Model<N, S>,
{
    let motion = Motion::Intersection(on);
    let surfaces = on.surfaces();
    newton_onto(x, scale, |x| {
        let mut h = [0.0; MAX_SURFACES];
        for (hj, &s) in h.iter_mut().zip(surfaces) {
            *hj = probe.surface(&motion, s, t, x)?;
        }
        if h.iter().all(|&v| v == 0.0) {
            return Ok(None);
        }
        let mut g = [State::<N>::zeros(); MAX_SURFACES];
        for (gj, &s) in g.iter_mut().zip(surfaces) {
            *gj = gradient(probe, s, t, x);
        }
        Ok(onto_surfaces(&g[..surfaces.len()], &h))
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{vector, SVector};

    /// `k` decoupled relays `xⱼ' = −sign(xⱼ) + dⱼ` in `k` dimensions.
    fn relays<const K: usize>(d: [f64; K]) -> Corner<K> {
        let mut f = [SVector::<f64, K>::zeros(); CORNERS];
        let mut n = [[0.0; CORNERS]; MAX_SURFACES];
        for (c, fc) in f.iter_mut().enumerate().take(1 << K) {
            *fc = SVector::<f64, K>::from_fn(|j, _| {
                let sign = if c >> j & 1 == 1 { 1.0 } else { -1.0 };
                -sign + d[j]
            });
            for j in 0..K {
                n[j][c] = fc[j];
            }
        }
        Corner { k: K, f, n }
    }

    /// Decoupled relays: each slides on its own, `λⱼ = (1 + dⱼ)/2`, `v = 0`.
    #[test]
    fn decoupled_relays_give_each_relay_its_own_sliding() {
        let two = relays([0.5, -0.3]);
        let (l, branch) = two.nearest().unwrap();
        assert!(
            (l[0] - 0.75).abs() < 1e-15 && (l[1] - 0.35).abs() < 1e-15,
            "{l:?}"
        );
        assert!(two.solve(branch).0.amax() < 1e-15);

        let three = relays([0.5, -0.3, 0.2]);
        let l = three.weights(0).unwrap();
        for (lj, dj) in l.iter().zip([0.5, -0.3, 0.2]) {
            assert!((lj - (1.0 + dj) / 2.0).abs() < 1e-14, "{l:?}");
        }
        assert!(three.solve(0).0.amax() < 1e-14);
        assert_eq!(three.solve(0).1[5], 1.0 - l[2]);
    }

    /// Coupled cases: the velocity found is tangent to every surface.
    #[test]
    fn coupled_fields_give_a_velocity_tangent_to_all_surfaces() {
        let mut f = [SVector::<f64, 3>::zeros(); CORNERS];
        f[..4].copy_from_slice(&[
            vector![1.0, 0.7, 0.2],
            vector![-0.8, 1.1, -0.4],
            vector![1.3, -0.9, 0.5],
            vector![-0.6, -1.2, 0.1],
        ]);
        // h₀ = x₀ + 0.2 x₂, h₁ = x₁ − 0.1 x₀.
        let rates = |f: &[SVector<f64, 3>; CORNERS], g: &dyn Fn(&SVector<f64, 3>) -> f64| {
            let mut r = [0.0; CORNERS];
            for (rc, fc) in r.iter_mut().zip(f) {
                *rc = g(fc);
            }
            r
        };
        let h0 = |v: &SVector<f64, 3>| v[0] + 0.2 * v[2];
        let h1 = |v: &SVector<f64, 3>| v[1] - 0.1 * v[0];
        let two = Corner {
            k: 2,
            f,
            n: [rates(&f, &h0), rates(&f, &h1), [0.0; CORNERS]],
        };
        let branch = two.inside().unwrap();
        let v = two.solve(branch).0;
        assert!(h0(&v).abs() < 1e-15 && h1(&v).abs() < 1e-15);

        // Three relays coupled through the other relays' signs.
        let mut f3 = [SVector::<f64, 3>::zeros(); CORNERS];
        for (c, fc) in f3.iter_mut().enumerate() {
            let s = |j: usize| if c >> j & 1 == 1 { 1.0 } else { -1.0 };
            *fc = vector![
                -s(0) + 0.3 + 0.2 * s(1) - 0.1 * s(2),
                -s(1) - 0.2 + 0.15 * s(0) * s(2),
                -s(2) + 0.1 - 0.25 * s(0)
            ];
        }
        let h2 = |v: &SVector<f64, 3>| v[2];
        let three = Corner {
            k: 3,
            f: f3,
            n: [
                rates(&f3, &|v| v[0]),
                rates(&f3, &|v| v[1]),
                rates(&f3, &h2),
            ],
        };
        assert!(three.inside().is_some(), "{:?}", three.weights(0));
        assert!(three.solve(0).0.amax() < 1e-12, "{}", three.solve(0).0);
    }

    /// Constant fields `f[c]` around the corner of `x = 0` and `y = 0` in the plane.
    fn plane(f: [[f64; 2]; 4]) -> Corner<2> {
        let mut fields = [SVector::<f64, 2>::zeros(); CORNERS];
        let mut n = [[0.0; CORNERS]; MAX_SURFACES];
        for (c, fc) in f.iter().enumerate() {
            fields[c] = SVector::<f64, 2>::from(*fc);
            n[0][c] = fc[0];
            n[1][c] = fc[1];
        }
        Corner { k: 2, f: fields, n }
    }

    #[test]
    fn a_fold_is_where_the_scaled_discriminant_falls_through_zero() {
        // n₀ = (−2, −2, −2, 2), n₁ = (−2, 1, 1, q): a = −12, b = 16 − 2q, c = −6, so
        // Δ = (16 − 2q)² − 288 and δ = Δ / ((16 − 2q)² + 288), zero at q* = 8 − 6√2, where
        // both roots meet inside the square (λ ≈ (0.71, 0.71)).
        let corner = |q: f64| plane([[-2.0, -2.0], [-2.0, 1.0], [-2.0, 1.0], [2.0, q]]);
        let q_fold = 8.0 - 6.0 * 2f64.sqrt();
        for q in [q_fold - 1e-3, q_fold + 1e-3, -1.0, 0.5] {
            let b2 = (16.0 - 2.0 * q) * (16.0 - 2.0 * q);
            let delta = (b2 - 288.0) / (b2 + 288.0);
            let (_, e) = corner(q).solve(1);
            assert!((e[FOLD_EXIT] - delta).abs() < 1e-15, "{q}: {e:?}");
        }
        let (before, after) = (corner(q_fold - 1e-6), corner(q_fold + 1e-6));
        assert!(before.inside().is_some() && after.weights(0).is_none());
        // Past the fold the weights' exit values are the vertex's, which continue the
        // branch's: only δ changes sign.
        let (e0, e1) = (before.solve(1).1, after.solve(1).1);
        assert!(e0[FOLD_EXIT] > 0.0 && e1[FOLD_EXIT] < 0.0);
        for k in 0..FOLD_EXIT {
            assert!(e0[k] > 0.2 && (e0[k] - e1[k]).abs() < 1e-2, "{e0:?} {e1:?}");
        }
    }

    #[test]
    fn steps_towards_a_fold_end_a_quarter_of_the_way_to_it() {
        // δ fell from 0.5 to 0.25 in 1: at that rate it reaches 0 in 1 more.
        assert_eq!(fold_step(0.5, 0.25, 1.0, 1e-9), Some(0.25));
        assert_eq!(fold_step(0.25, 0.5, 1.0, 1e-9), None, "rising");
        assert_eq!(
            fold_step(0.5, 0.25, 1.0, 2.0),
            None,
            "within the floor: crosses"
        );
        assert_eq!(fold_step(f64::INFINITY, 0.25, 1.0, 1e-9), None);
        assert_eq!(fold_step(0.5, -0.25, 1.0, 1e-9), None, "past the fold");
    }

    #[test]
    fn a_corner_is_left_in_the_motion_consistent_with_all_four_fields() {
        // Relay 0 holds, relay 1's drift 1.5 carries it up across y = 0 on both sides: the
        // weights leave the square (λ₁ = 1.25), and the motion is relay 0's slide above y = 0.
        let relay = relays([0.5, 1.5]);
        assert!(relay.inside().is_none());
        let slide = Leave::Slide {
            j: 0,
            positive: true,
        };
        assert_eq!(relay.leave(None), Some(slide));
        // Only the field of corner 2 (x < 0, y > 0) moves into its own region; the slides
        // along x = 0 below y = 0 and along y = 0 right of x = 0 move towards the corner.
        let c = plane([
            [0.027, 0.322],
            [-0.851, 1.247],
            [-1.583, 1.701],
            [-0.714, -1.856],
        ]);
        assert!(c.inside().is_none());
        assert_eq!(c.leave(None), Some(Leave::Mode(2)));
        // Every field points away into its own region: each is consistent, the positive one
        // is taken.
        let away = plane([[-1.0, -1.0], [1.0, -1.0], [-1.0, 1.0], [1.0, 1.0]]);
        assert_eq!(away.leave(None), Some(Leave::Mode(3)));
        // A rotation around the corner: nothing leaves it.
        let spin = plane([[1.0, -1.0], [1.0, 1.0], [-1.0, -1.0], [-1.0, 1.0]]);
        assert_eq!(spin.leave(None), None);
    }

    #[test]
    fn quadratic_roots_are_stable() {
        // (λ − 1e-9)(λ − 2): the small root to full relative accuracy.
        let r = quadratic_roots(1.0, -(2.0 + 1e-9), 2e-9);
        let small = r.into_iter().flatten().fold(f64::INFINITY, f64::min);
        assert!((small - 1e-9).abs() < 1e-24, "{small}");
        assert_eq!(quadratic_roots(0.0, 2.0, -1.0), [None, Some(0.5)]);
        assert_eq!(quadratic_roots(0.0, -2.0, 1.0), [Some(0.5), None]);
        // λ² − 3λ + 2 and its negation: the branches are (3 ∓ 1)/2 whatever the signs.
        assert_eq!(quadratic_roots(1.0, -3.0, 2.0), [Some(1.0), Some(2.0)]);
        assert_eq!(quadratic_roots(-1.0, 3.0, -2.0), [Some(2.0), Some(1.0)]);
        assert_eq!(quadratic_roots(1.0, 0.0, 1.0), [None, None]);
    }

    #[test]
    fn small_systems_are_solved_with_pivoting() {
        let m = [[0.0, 2.0, 1.0], [1.0, 1.0, 0.0], [3.0, 0.0, 1.0]];
        let x = solve(m, [5.0, 3.0, 6.0], 3).unwrap();
        // 2y + z = 5, x + y = 3, 3x + z = 6 → x = 1.4, y = 1.6, z = 1.8.
        assert!((x[0] - 1.4).abs() < 1e-14 && (x[1] - 1.6).abs() < 1e-14);
        assert!((x[2] - 1.8).abs() < 1e-14);
        assert!(solve([[1.0, 2.0, 0.0], [2.0, 4.0, 0.0], [0.0; 3]], [1.0; 3], 2).is_none());
    }

    /// The correction onto two planes through the origin is the orthogonal projection onto
    /// their line of intersection (closed form: subtract the components along the normals).
    #[test]
    fn the_correction_is_the_orthogonal_projection_onto_the_intersection() {
        // h₀ = x₀ + x₂, h₁ = x₁; the line x₀ = −x₂, x₁ = 0 has direction (1, 0, −1)/√2.
        let (g0, g1) = (vector![1.0, 0.0, 1.0], vector![0.0, 1.0, 0.0]);
        let x = vector![0.3, -0.2, 0.5];
        let h = [x[0] + x[2], x[1], 0.0];
        let dx = onto_surfaces(&[g0, g1], &h).unwrap();
        let d = vector![1.0, 0.0, -1.0] / 2f64.sqrt();
        let nearest = d * d.dot(&x);
        assert!((x + dx - nearest).amax() < 1e-15, "{}", x + dx);
        // Dependent gradients have no correction.
        assert!(onto_surfaces(&[g0, g0 * 2.0], &h).is_none());
    }
}
