//! Filippov sliding on the intersection of any number `k` of switches: Utkin's equivalent
//! control for fields affine in the switches' signs, and the active-set decision of which
//! switches hold (a box-constrained linear complementarity problem).
//!
//! A switch `i` enters the fields through `σᵢ = sign(hᵢ)` ([`Model::switch_side`]). Where the
//! fields are affine in the signs of the switches `A` held,
//!
//! ```text
//! f(σ) = f₀ + Σ_{i∈A} σᵢ gᵢ,
//! ```
//!
//! Filippov's set on the intersection `{hᵢ = 0, i ∈ A}` is `f₀ + Σ uᵢ gᵢ`, `uᵢ ∈ [−1, 1]`, and
//! the sliding motion is the one tangent to every held surface: with `qⱼ = dhⱼ/dt|f₀` and
//! `Mⱼᵢ = ∇hⱼ · gᵢ`, the *equivalent control* `u` solves the `k × k` system
//!
//! ```text
//! q + M u = 0,    v = f₀ + Σᵢ uᵢ gᵢ.
//! ```
//!
//! `f₀` is the field with the held signs zero ([`Model::field_with_signs`]) and `gᵢ` the
//! difference of the field with `σᵢ = 1` from it (`M` from `k + 1` fields and `k (k + 1)`
//! rates). `M` is kept factorised from stage to stage ([`HeldFactor`]: diagonal, banded or
//! dense LU) and checked at each by the residual of the tangency it gives ([`held_point`]):
//! a stage evaluates the field at the last stage's control and corrects it, the velocity by
//! the field's derivative in the signs ([`Model::field_sign_derivative`]) or else by a second
//! field; on a constant `M` it costs one field, one derivative, `2k` rates and one solve. The
//! motion holds while every `uᵢ` stays in `(−1, 1)`; its exit function is
//! `minᵢ (1 − |uᵢ|)`, and where it reaches zero switch `i` is left to the side of `sign(uᵢ)`.
//!
//! Which switches hold at an instant where several are reached (or left) is the box
//! complementarity problem: find `u ∈ [−1, 1]ᵏ` with `w = q + M u` such that `w_i = 0` where
//! `|uᵢ| < 1`, `wᵢ ≤ 0` where `uᵢ = −1` (the state moves into the negative side) and `wᵢ ≥ 0`
//! where `uᵢ = 1`. It has exactly one solution for every `q` when `−M` is a P-matrix (all
//! principal minors positive: decoupled relays, friction contacts whose gains dominate their
//! couplings); [`active_set`] finds it by principal pivoting with the least-index rule
//! (Murty's scheme, which terminates for P-matrices). Otherwise Filippov's solution may not
//! be unique, and [`decide`] reports it for up to [`ENUMERATED`] switches, whose solutions it
//! counts (where `−M` is not diagonally dominant, a P-matrix); beyond, it takes the solution
//! the search reaches (see the crate docs).

use crate::error::{Error, Fault};
use crate::eval::{all_finite, at, max_abs, Probe};
use crate::factor::HeldFactor;
use crate::geometry::newton_onto;
use crate::model::{Model, State};
use crate::motion::{Exits, Held, Motion, MAX_SURFACES};
use crate::stepper::Rhs;
use nalgebra::{DMatrix, DVector};

/// The most switches whose solutions [`decide`] enumerates (`3ᵏ` classifications).
pub(crate) const ENUMERATED: usize = 6;

/// The field of a sliding motion on switches, split by their signs at one point ([`gains`],
/// over the switches it was given).
pub(crate) struct Gains<const N: usize> {
    /// `f₀`: the field with the signs of the switches zero.
    pub f0: State<N>,
    /// `gᵢ`: the field with `σᵢ = 1` less `f₀`, for each of the switches.
    pub g: Vec<State<N>>,
    /// `Mⱼᵢ = ∇hⱼ · gᵢ` (row `j`, column `i`, both over the switches).
    pub m: DMatrix<f64>,
    /// `qⱼ = dhⱼ/dt` along `f₀`.
    pub q: DVector<f64>,
}

impl<const N: usize> Gains<N> {
    /// The equivalent control: `u` with `q + M u = 0`, or `None` where `M` is singular.
    pub(crate) fn control(&self) -> Option<DVector<f64>> {
        let u = self.m.clone().lu().solve(&(-&self.q))?;
        u.iter().all(|v| v.is_finite()).then_some(u)
    }
}

/// The signs `σ` of every switch of `mode` (0 for the surfaces that are not switches and for
/// `zero`).
fn signs<Md, const N: usize, const S: usize>(model: &Md, mode: Md::Mode, zero: &[usize]) -> [f64; S]
where
    Md: Model<N, S>,
{
    let mut s = [0.0; S];
    for (i, v) in s.iter_mut().enumerate() {
        if let Some(side) = model.switch_side(mode, i) {
            *v = side.sign();
        }
    }
    for &i in zero {
        s[i] = 0.0;
    }
    s
}

/// The field of `mode` with the signs `signs`, counted and checked.
fn field_with<Md, const N: usize, const S: usize>(
    probe: &mut Probe<'_, Md, N, S>,
    mode: Md::Mode,
    t: f64,
    x: &State<N>,
    signs: &[f64; S],
) -> Result<State<N>, Fault>
where
    Md: Model<N, S>,
{
    probe.stats.field_evaluations += 1;
    match probe.model.field_with_signs(mode, t, x, signs) {
        Some(f) if all_finite(&f, []) => Ok(f),
        Some(_) => Err(Fault::from(Error::NonFiniteField(at(
            probe.model,
            t,
            &Motion::Mode(mode),
            x,
        )))),
        None => Err(Fault::from(Error::IntersectionSliding {
            surfaces: Vec::new(),
            reason: "the model declares switches but does not evaluate its fields with given \
                     signs (`Model::field_with_signs`)",
            at: at(probe.model, t, &Motion::Mode(mode), x),
        })),
    }
}

/// The split `f₀ + Σ σᵢ gᵢ` of `mode`'s field in the signs of `surfaces` at `(t, x)`, with
/// `M` and `q` (module docs): `k + 1` fields and `k (k + 1)` rates.
pub(crate) fn gains<Md, const N: usize, const S: usize>(
    probe: &mut Probe<'_, Md, N, S>,
    mode: Md::Mode,
    surfaces: &[usize],
    t: f64,
    x: &State<N>,
) -> Result<Gains<N>, Fault>
where
    Md: Model<N, S>,
{
    let k = surfaces.len();
    let (f0, g) = split(probe, mode, surfaces, t, x)?;
    let mut q = DVector::zeros(k);
    rates_into(probe, (mode, surfaces), (t, x, &f0), &mut q)?;
    let mut m = DMatrix::zeros(k, k);
    let mut column = DVector::zeros(k);
    for (c, gc) in g.iter().enumerate() {
        rates_into(probe, (mode, surfaces), (t, x, &(f0 + gc)), &mut column)?;
        column -= &q;
        m.set_column(c, &column);
    }
    Ok(Gains { f0, g, m, q })
}

/// The split `f₀ + Σ σᵢ gᵢ` of `mode`'s field in the signs of `surfaces` at `(t, x)` alone,
/// `(f₀, [gᵢ])`: `k + 1` fields and no rates ([`affine`]; [`gains`] adds the rates).
pub(crate) fn split<Md, const N: usize, const S: usize>(
    probe: &mut Probe<'_, Md, N, S>,
    mode: Md::Mode,
    surfaces: &[usize],
    t: f64,
    x: &State<N>,
) -> Result<(State<N>, Vec<State<N>>), Fault>
where
    Md: Model<N, S>,
{
    let mut s = signs(probe.model, mode, surfaces);
    let f0 = field_with(probe, mode, t, x, &s)?;
    let mut g = Vec::with_capacity(surfaces.len());
    for &i in surfaces {
        s[i] = 1.0;
        g.push(field_with(probe, mode, t, x, &s)? - f0);
        s[i] = 0.0;
    }
    Ok((f0, g))
}

/// The most switches whose pairs [`affine`] checks one by one.
const PAIRWISE: usize = 8;

/// Whether `mode`'s field is affine in the signs of `surfaces` at `(t, x)`, from its split
/// `f₀ + Σ σᵢ gᵢ` there ([`split`], or the one [`gains`] holds), to `10⁻⁹` of the fields' size: `f(σᵢ = −1) = f₀ − gᵢ` for every switch;
/// `f(σᵢ = σⱼ = 1) = f₀ + gᵢ + gⱼ` for every pair of up to [`PAIRWISE`] switches; and
/// `f(σ) = f₀ + Σᵢ σᵢ gᵢ` at four sign patterns of all of them (all positive, alternating,
/// in pairs, Thue–Morse), where a product of signs generically shows. At the entry of a
/// motion only: `k + 4` fields (`k (k + 1)/2 + 4` up to [`PAIRWISE`]).
pub(crate) fn affine<Md, const N: usize, const S: usize>(
    probe: &mut Probe<'_, Md, N, S>,
    mode: Md::Mode,
    (surfaces, f0, g): (&[usize], &State<N>, &[State<N>]),
    t: f64,
    x: &State<N>,
) -> Result<bool, Fault>
where
    Md: Model<N, S>,
{
    let scale = 1.0 + f0.amax() + g.iter().map(|g| g.amax()).fold(0.0, f64::max);
    let close = |a: &State<N>, b: &State<N>| (a - b).amax() <= 1e-9 * scale;
    let mut s = signs(probe.model, mode, surfaces);
    for (c, &i) in surfaces.iter().enumerate() {
        s[i] = -1.0;
        let minus = field_with(probe, mode, t, x, &s)?;
        if !close(&minus, &(*f0 - g[c])) {
            return Ok(false);
        }
        s[i] = 1.0;
        if surfaces.len() <= PAIRWISE {
            for (d, &j) in surfaces.iter().enumerate().skip(c + 1) {
                s[j] = 1.0;
                let both = field_with(probe, mode, t, x, &s)?;
                s[j] = 0.0;
                if !close(&both, &(*f0 + g[c] + g[d])) {
                    return Ok(false);
                }
            }
        }
        s[i] = 0.0;
    }
    let patterns: [fn(usize) -> bool; 4] = [
        |_| true,
        |c| c % 2 == 0,
        |c| c / 2 % 2 == 0,
        |c| c.count_ones() % 2 == 0,
    ];
    for pattern in patterns {
        let mut expected = *f0;
        for (c, &i) in surfaces.iter().enumerate() {
            let sign = if pattern(c) { 1.0 } else { -1.0 };
            s[i] = sign;
            expected += g[c] * sign;
        }
        if !close(&field_with(probe, mode, t, x, &s)?, &expected) {
            return Ok(false);
        }
    }
    Ok(true)
}

/// The signs of `mode` with the held switches `surfaces` at the controls `u`.
fn with_controls<const S: usize>(
    base: &[f64; S],
    surfaces: &[usize],
    u: &DVector<f64>,
) -> [f64; S] {
    let mut s = *base;
    for (&i, &v) in surfaces.iter().zip(u.as_slice()) {
        s[i] = v;
    }
    s
}

/// The rates `dhⱼ/dt` of the held switches `surfaces` along `f`, into `r`.
fn rates_into<Md, const N: usize, const S: usize>(
    probe: &mut Probe<'_, Md, N, S>,
    (mode, surfaces): (Md::Mode, &[usize]),
    (t, x, f): (f64, &State<N>, &State<N>),
    r: &mut DVector<f64>,
) -> Result<(), Fault>
where
    Md: Model<N, S>,
{
    for (rj, &j) in r.as_mut_slice().iter_mut().zip(surfaces) {
        *rj = probe.rate(mode, j, t, x, f)?;
    }
    Ok(())
}

/// `M` of the held switches `held` at `(t, x)` factorised (`k + 1` fields), or `None` where it
/// is singular.
fn fresh_factor<Md, const N: usize, const S: usize>(
    probe: &mut Probe<'_, Md, N, S>,
    held: Held<Md::Mode>,
    t: f64,
    x: &State<N>,
) -> Result<Option<Box<HeldFactor>>, Fault>
where
    Md: Model<N, S>,
{
    let surfaces: Vec<usize> = held.surfaces().collect();
    let g = gains(probe, held.mode, &surfaces, t, x)?;
    Ok(HeldFactor::new(&held, &g.m))
}

/// The factorisation of the held switches' `M` kept in `probe` when it was computed for the
/// same switches (a preconditioner: [`held_point`] checks what it gives), else `M` at
/// `(t, x)` factorised; taken out of `probe`, to be put back.
fn kept_factor<Md, const N: usize, const S: usize>(
    probe: &mut Probe<'_, Md, N, S>,
    held: Held<Md::Mode>,
    t: f64,
    x: &State<N>,
) -> Result<Option<Box<HeldFactor>>, Fault>
where
    Md: Model<N, S>,
{
    match probe.held.take() {
        Some(f) if f.is_for(&held) => Ok(Some(f)),
        _ => fresh_factor(probe, held, t, x),
    }
}

/// The change of `mode`'s field at `(t, x)` from the signs `signs` when those of `surfaces`
/// move by `−step`: `−Σᵢ stepᵢ gᵢ`, by the model's [`Model::field_sign_derivative`], or
/// `None` where it gives none (or one not finite).
fn sign_step<Md, const N: usize, const S: usize>(
    model: &Md,
    mode: Md::Mode,
    (t, x): (f64, &State<N>),
    signs: &[f64; S],
    (surfaces, step): (&[usize], &DVector<f64>),
) -> Option<State<N>>
where
    Md: Model<N, S>,
{
    let mut dsigns = [0.0; S];
    for (&i, &d) in surfaces.iter().zip(step.as_slice()) {
        dsigns[i] = -d;
    }
    model
        .field_sign_derivative(mode, t, x, signs, &dsigns)
        .filter(|dv| all_finite(dv, []))
}

/// The field of `mode` at `(t, x)` moved from the signs `signs` by `−δ` on `surfaces`
/// (`signs` moved with it), from `v` there: `v − Σᵢ δᵢ gᵢ` by [`sign_step`], else the field at
/// the new signs.
fn moved<Md, const N: usize, const S: usize>(
    probe: &mut Probe<'_, Md, N, S>,
    (mode, surfaces): (Md::Mode, &[usize]),
    (t, x): (f64, &State<N>),
    signs: &mut [f64; S],
    (v, delta): (State<N>, &DVector<f64>),
) -> Result<State<N>, Fault>
where
    Md: Model<N, S>,
{
    let change = sign_step(probe.model, mode, (t, x), signs, (surfaces, delta));
    for (&i, &d) in surfaces.iter().zip(delta.as_slice()) {
        signs[i] -= d;
    }
    match change {
        Some(dv) => Ok(v + dv),
        None => field_with(probe, mode, t, x, signs),
    }
}

/// The velocity `v = f(σ_A = u)` of the held switches at `(t, x)` with the equivalent control
/// `u`, from the control left in the factorisation's scratch (the last stage's) as the
/// predictor; `u` is left there. `None` where `u` does not converge (or `M` is singular).
/// `Err` where the fresh factorisation's refinement leaves a residual above `√ε`: the field is
/// not affine in the held signs there.
fn refine<Md, const N: usize, const S: usize>(
    probe: &mut Probe<'_, Md, N, S>,
    held: Held<Md::Mode>,
    (t, x): (f64, &State<N>),
    base: &[f64; S],
    f: &mut HeldFactor,
    fresh: bool,
) -> Result<Option<State<N>>, Fault>
where
    Md: Model<N, S>,
{
    let HeldFactor {
        surfaces,
        m,
        size,
        scratch,
        ..
    } = f;
    let (u, r) = (&mut scratch.u, &mut scratch.r);
    let mut signs = with_controls(base, surfaces, u);
    let mut v = field_with(probe, held.mode, t, x, &signs)?;
    rates_into(probe, (held.mode, surfaces), (t, x, &v), r)?;
    // The terms of the tangency `q + M u`: `q = r − M u` at the predictor.
    let terms = max_abs(r.as_slice()) + *size * (1.0 + max_abs(u.as_slice()));
    for iteration in 0..4 {
        let scale = terms + *size * max_abs(u.as_slice());
        let residual = max_abs(r.as_slice());
        // With `M` exact at the point, the last refinement is as good as rounding lets it; a
        // residual above `√ε` of the terms then is a field not affine in the held signs here
        // (affinity is checked where the motion begins; along it, a model that gives the sign
        // derivative vouches for it, and otherwise each correction evaluates the field).
        if residual <= 256.0 * f64::EPSILON * scale {
            return Ok(Some(v));
        }
        if fresh && iteration == 3 {
            if residual <= f64::EPSILON.sqrt() * scale {
                return Ok(Some(v));
            }
            return Err(Fault::from(intersection_error(
                probe,
                surfaces,
                "no control keeps the state on the held switches: the field is not affine in \
                 their signs here",
                (held, t, x),
            )));
        }
        if iteration == 3 || !m.solve_in_place(r) {
            return Ok(None);
        }
        *u -= &*r;
        v = moved(probe, (held.mode, surfaces), (t, x), &mut signs, (v, r))?;
        rates_into(probe, (held.mode, surfaces), (t, x, &v), r)?;
    }
    Ok(None)
}

/// [`Error::IntersectionSliding`] on `surfaces` for `reason`, sliding on `held` at `(t, x)`.
#[cold]
fn intersection_error<Md, const N: usize, const S: usize>(
    probe: &Probe<'_, Md, N, S>,
    surfaces: &[usize],
    reason: &'static str,
    (held, t, x): (Held<Md::Mode>, f64, &State<N>),
) -> Error
where
    Md: Model<N, S>,
{
    Error::IntersectionSliding {
        surfaces: surfaces
            .iter()
            .map(|&s| crate::error::SurfaceRef::of(probe.model, s))
            .collect(),
        reason,
        at: at(probe.model, t, &Motion::Held(held), x),
    }
}

/// The equivalent control `u` of the held switches at `(t, x)` and the velocity
/// `v = f(σ_A = u)`: on a field affine in the held signs, `f₀ + Σᵢ uᵢ gᵢ`. Returns `v` and the
/// exit value `minᵢ (1 − |uᵢ|)`.
///
/// From the last stage's control `u₀` (zero where the motion begins), `v = f(σ_A = u₀)` and
/// its rates `r = dh_A/dt|v = q + M u₀` (one field and `k` rates); while the residual is above
/// `256 ε` of the terms of `q + M u`, bounded by `‖r₀‖∞ + m (1 + ‖u₀‖∞ + ‖u‖∞)` with `r₀` the
/// first residual and `m` the largest entry of `M`, `u ← u − δ`, `M δ = r`, with `M` from a kept
/// factorisation, `v` moved by `−Σᵢ δᵢ gᵢ` ([`Model::field_sign_derivative`], or the field
/// again where the model does not give it) and its rates taken again (`M` exact: one
/// correction; `M` varying along the motion: a few). Where three corrections do not reach it,
/// `M` is computed afresh at `(t, x)` (`k + 1` fields) and the refinement repeated from
/// `u₀ = 0`; its last iterate is taken when its residual is within `√ε` of those terms (the
/// rates' rounding may exceed the tight bound), and otherwise the field is not affine in the
/// held signs there: an error. Per stage on a constant `M`: one field, one sign derivative,
/// `2k` rates and one solve with `M`'s factors (diagonal: `O(k)`), in the kept
/// factorisation's room (no allocation); one field and `k` rates where `u` has not changed.
pub(crate) fn held_point<Md, const N: usize, const S: usize>(
    probe: &mut Probe<'_, Md, N, S>,
    held: Held<Md::Mode>,
    t: f64,
    x: &State<N>,
) -> Result<(State<N>, f64), Fault>
where
    Md: Model<N, S>,
{
    let base = signs(probe.model, held.mode, &[]);
    let mut kept = kept_factor(probe, held, t, x)?;
    for fresh in [false, true] {
        if fresh {
            kept = fresh_factor(probe, held, t, x)?;
        }
        let Some(f) = kept.as_mut() else {
            break;
        };
        match refine(probe, held, (t, x), &base, f, fresh) {
            Ok(Some(v)) => {
                let exit = f
                    .scratch
                    .u
                    .as_slice()
                    .iter()
                    .map(|u| 1.0 - u.abs())
                    .fold(f64::INFINITY, f64::min);
                probe.held = kept;
                return Ok((v, exit));
            }
            Ok(None) => {}
            Err(e) => {
                probe.held = kept;
                return Err(e);
            }
        }
    }
    let surfaces: Vec<usize> = held.surfaces().collect();
    probe.held = kept;
    Err(Fault::from(intersection_error(
        probe,
        &surfaces,
        "the switches' gains on the intersection are singular: no control keeps the state on \
         all of them",
        (held, t, x),
    )))
}

/// The velocity of sliding on the held switches at `(t, x)` and its exit values: the first is
/// `minᵢ (1 − |uᵢ|)`, the others unused (`+∞`) ([`held_point`]).
#[inline(never)]
pub(crate) fn held_eval<Md, const N: usize, const S: usize>(
    probe: &mut Probe<'_, Md, N, S>,
    held: Held<Md::Mode>,
    t: f64,
    x: &State<N>,
) -> Result<(State<N>, Exits), Fault>
where
    Md: Model<N, S>,
{
    let (v, exit) = held_point(probe, held, t, x)?;
    let mut exits = [f64::INFINITY; 2 * MAX_SURFACES];
    exits[0] = exit;
    Ok((v, exits))
}

/// The Newton step that puts the state back on the held switches at `(t, x)`, where they
/// are `h`: `−Σᵢ cᵢ gᵢ` with `M c = h` (it moves `hⱼ` by `−(M c)ⱼ = −hⱼ`), with the kept
/// factorisation of `M` (or a fresh one): the model's sign derivative in the direction `−c`
/// ([`Model::field_sign_derivative`]), or else `f(σ_A = 0) − f(σ_A = c)` in two field
/// evaluations. `None` where `M` is singular.
#[inline(never)]
pub(crate) fn onto_held<Md, const N: usize, const S: usize>(
    probe: &mut Probe<'_, Md, N, S>,
    held: Held<Md::Mode>,
    t: f64,
    x: &State<N>,
    h: &DVector<f64>,
) -> Result<Option<State<N>>, Fault>
where
    Md: Model<N, S>,
{
    let Some(kept) = kept_factor(probe, held, t, x)? else {
        return Ok(None);
    };
    let c = kept.solve(h);
    let surfaces = probe.held.insert(kept).surfaces.clone();
    let Some(c) = c else {
        return Ok(None);
    };
    let base = signs(probe.model, held.mode, &surfaces);
    if let Some(dx) = sign_step(probe.model, held.mode, (t, x), &base, (&surfaces, &c)) {
        return Ok(Some(dx));
    }
    let f0 = field_with(probe, held.mode, t, x, &base)?;
    let fc = field_with(probe, held.mode, t, x, &with_controls(&base, &surfaces, &c))?;
    Ok(Some(f0 - fc))
}

/// The stages of a step sliding on held switches, each leaving its exit values.
pub(crate) struct HeldStage<'a, 'm, Md, const N: usize, const S: usize>
where
    Md: Model<N, S>,
{
    pub probe: &'a mut Probe<'m, Md, N, S>,
    pub held: Held<Md::Mode>,
}

impl<Md, const N: usize, const S: usize> Rhs<N> for HeldStage<'_, '_, Md, N, S>
where
    Md: Model<N, S>,
{
    type Extra = Exits;

    fn eval(&mut self, t: f64, x: &State<N>) -> Result<(State<N>, Exits), Fault> {
        held_eval(self.probe, self.held, t, x)
    }

    /// `N − k`: the motion keeps the state on `k` surfaces.
    fn degrees_of_freedom(&self) -> usize {
        N.saturating_sub(self.held.count()).max(1)
    }
}

/// Where a switch is in a solution of the box complementarity problem.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(crate) enum Hold {
    /// `u = −1`: on the negative side, moving into it (`w ≤ 0`).
    Negative,
    /// `|u| < 1`: held (`w = 0`).
    Held,
    /// `u = 1`: on the positive side, moving into it (`w ≥ 0`).
    Positive,
}

impl Hold {
    fn bound(self) -> f64 {
        match self {
            Hold::Negative => -1.0,
            Hold::Held => 0.0,
            Hold::Positive => 1.0,
        }
    }
}

/// The controls and rates `(u, w = q + M u)` of the classification `set`, or `None` where the
/// held block of `M` is singular.
fn solve_set(
    m: &DMatrix<f64>,
    q: &DVector<f64>,
    set: &[Hold],
) -> Option<(DVector<f64>, DVector<f64>)> {
    let k = set.len();
    let free: Vec<usize> = (0..k).filter(|&i| set[i] == Hold::Held).collect();
    let mut u = DVector::from_iterator(k, set.iter().map(|h| h.bound()));
    if !free.is_empty() {
        let a = DMatrix::from_fn(free.len(), free.len(), |r, c| m[(free[r], free[c])]);
        let rest = q + m * &u;
        let b = DVector::from_iterator(free.len(), free.iter().map(|&r| -rest[r]));
        let uf = a.lu().solve(&b)?;
        for (&i, v) in free.iter().zip(uf.iter()) {
            u[i] = *v;
        }
    }
    let w = q + m * &u;
    (u.iter().chain(w.iter()).all(|v| v.is_finite())).then_some((u, w))
}

/// Tolerances of a solution's controls and rates: `10⁻⁹` of 1, and of `‖q‖∞ + ‖M‖∞`.
fn tolerances(m: &DMatrix<f64>, q: &DVector<f64>) -> (f64, f64) {
    (1e-9, 1e-9 * (q.amax() + m.amax()).max(f64::MIN_POSITIVE))
}

/// The first switch (least index) at which `set` violates the complementarity conditions,
/// with the classification it moves to (a held switch whose control is at its bound, within
/// the tolerance, belongs on the bound: the motion would begin at its exit).
fn violation(
    set: &[Hold],
    u: &DVector<f64>,
    w: &DVector<f64>,
    tol: (f64, f64),
) -> Option<(usize, Hold)> {
    (0..set.len()).find_map(|i| match set[i] {
        Hold::Held if u[i] <= -1.0 + tol.0 => Some((i, Hold::Negative)),
        Hold::Held if u[i] >= 1.0 - tol.0 => Some((i, Hold::Positive)),
        Hold::Negative if w[i] > tol.1 => Some((i, Hold::Held)),
        Hold::Positive if w[i] < -tol.1 => Some((i, Hold::Held)),
        _ => None,
    })
}

/// The solution of the box complementarity problem `(M, q)` (module docs) reached from the
/// classification `start` by principal pivoting with the least-index rule, or `None` where
/// the search finds no solution within `100 + 10 k²` pivots, comes back to a classification
/// it has visited (a cycle), or meets a singular block.
pub(crate) fn active_set(m: &DMatrix<f64>, q: &DVector<f64>, start: &[Hold]) -> Option<Vec<Hold>> {
    let tol = tolerances(m, q);
    let mut set = start.to_vec();
    let k = set.len();
    let mut visited = std::collections::HashSet::new();
    for _ in 0..100 + 10 * k * k {
        if !visited.insert(set.clone()) {
            // A cycle: the least-index rule only terminates for P-matrices.
            return None;
        }
        let (u, w) = solve_set(m, q, &set)?;
        match violation(&set, &u, &w, tol) {
            None => return Some(set),
            Some((i, next)) => set[i] = next,
        }
    }
    None
}

/// The classifications of the `k ≤ ENUMERATED` switches that solve `(M, q)` (up to two).
fn solutions(m: &DMatrix<f64>, q: &DVector<f64>) -> Vec<Vec<Hold>> {
    let k = q.len();
    let tol = tolerances(m, q);
    let mut found = Vec::new();
    for code in 0..3usize.pow(k as u32) {
        let set: Vec<Hold> = (0..k)
            .map(|i| match code / 3usize.pow(i as u32) % 3 {
                0 => Hold::Negative,
                1 => Hold::Held,
                _ => Hold::Positive,
            })
            .collect();
        if let Some((u, w)) = solve_set(m, q, &set) {
            if violation(&set, &u, &w, tol).is_none() {
                found.push(set);
                if found.len() > 1 {
                    break;
                }
            }
        }
    }
    found
}

/// Whether `−M` is strictly diagonally dominant by rows with a positive diagonal (so a
/// P-matrix: the problem has one solution for every `q`).
fn dominant(m: &DMatrix<f64>) -> bool {
    (0..m.nrows()).all(|r| {
        let off: f64 = (0..m.ncols())
            .filter(|&c| c != r)
            .map(|c| m[(r, c)].abs())
            .sum();
        -m[(r, r)] > off
    })
}

/// The active-set decision on `(M, q)` from `start`: the solution, or why there is not one
/// unique solution. Up to [`ENUMERATED`] switches the solutions are counted unless `−M` is
/// diagonally dominant; beyond, the solution is the one the search reaches.
pub(crate) fn decide(
    m: &DMatrix<f64>,
    q: &DVector<f64>,
    start: &[Hold],
) -> Result<Vec<Hold>, &'static str> {
    if q.len() <= ENUMERATED && !dominant(m) {
        let mut found = solutions(m, q);
        return match found.len() {
            0 => Err(
                "no combination of the switches' sides and sliding is consistent with \
                      their fields",
            ),
            1 => Ok(found.remove(0)),
            _ => Err(
                "Filippov's solution is not unique here: more than one combination of \
                      the switches' sides and sliding is consistent with their fields (the \
                      matrix of their gains is not a P-matrix up to sign)",
            ),
        };
    }
    active_set(m, q, start).ok_or(
        "the active-set search over the switches did not settle (the matrix of their gains is \
         not a P-matrix up to sign)",
    )
}

/// Projects a state sliding on the held switches back onto them by Newton steps along the
/// gains ([`onto_held`]), and says whether it moved; skipped, and a second step not taken,
/// while the correction is below a thousandth of the tolerance (the scaled norm with
/// `(atol, rtol)`). Out of line, off the path of the other motions.
#[inline(never)]
pub(crate) fn project_held<Md, const N: usize, const S: usize>(
    probe: &mut Probe<'_, Md, N, S>,
    held: Held<Md::Mode>,
    t: f64,
    x: &mut State<N>,
    scale: (f64, f64),
) -> Result<bool, Fault>
where
    Md: Model<N, S>,
{
    let motion = Motion::Held(held);
    let surfaces: Vec<usize> = held.surfaces().collect();
    newton_onto(x, scale, |x| {
        let mut h = DVector::zeros(surfaces.len());
        for (hj, &s) in h.iter_mut().zip(&surfaces) {
            *hj = probe.surface(&motion, s, t, x)?;
        }
        if h.iter().all(|&v| v == 0.0) {
            return Ok(None);
        }
        let dx = onto_held(probe, held, t, x, &h)?;
        Ok(dx.filter(|dx| all_finite(dx, [])))
    })
}

#[cfg(test)]
mod tests {
    use super::{active_set, decide, Hold};
    use nalgebra::{DMatrix, DVector};

    #[test]
    fn decoupled_relays_hold_where_their_drive_is_inside_the_box() {
        // hᵢ' = qᵢ − uᵢ: held with u = q where |q| < 1, else on the side q pushes to.
        let m = DMatrix::from_diagonal(&DVector::from_element(3, -1.0));
        let q = DVector::from_vec(vec![0.5, 1.5, -2.0]);
        let set = decide(&m, &q, &[Hold::Held; 3]).unwrap();
        assert_eq!(set, vec![Hold::Held, Hold::Positive, Hold::Negative]);
    }

    #[test]
    fn a_coupled_p_matrix_is_solved_from_any_start() {
        let m = DMatrix::from_row_slice(3, 3, &[-2.0, 0.5, 0.3, 0.4, -1.5, 0.9, -0.2, 0.6, -1.0]);
        let q = DVector::from_vec(vec![0.3, 2.0, -0.1]);
        let reference = decide(&m, &q, &[Hold::Held; 3]).unwrap();
        for start in [[Hold::Negative; 3], [Hold::Positive; 3]] {
            assert_eq!(active_set(&m, &q, &start).unwrap(), reference);
        }
    }

    #[test]
    fn a_repelling_switch_has_two_solutions_and_is_reported() {
        // h' = q + u with |q| < 1: both sides are consistent (and so is u = −q).
        let m = DMatrix::from_element(1, 1, 1.0);
        let q = DVector::from_element(1, 0.25);
        assert!(decide(&m, &q, &[Hold::Held])
            .unwrap_err()
            .contains("not unique"));
    }
}
