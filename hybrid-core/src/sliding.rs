//! Equivalent dynamics of sliding motions and their exit functions.
//!
//! **Filippov sliding** on a region surface `h = 0` between modes α and β: with the normal
//! components `fαn = dh/dt|fα`, `fβn = dh/dt|fβ` (seed eqs. 5–6)
//!
//! ```text
//! v = r fα + (1 − r) fβ,   r = fβn / (fβn − fαn)
//! ```
//!
//! is the convex combination of the two fields that is tangent to the surface. It is defined
//! while both fields push into the surface; `r` reaches 1 where `fαn = 0` (α becomes tangent
//! and the motion continues in α) and 0 where `fβn = 0` (it continues in β).
//!
//! **Contact** (constrained sliding) after a jump: when the reset `R` of a guard maps the
//! state to itself and the mode's field `f` presses into the guard, the state stays on the
//! guard and moves with
//!
//! ```text
//! v = f + μ d,
//! ```
//!
//! `d` the **impact direction**, in which the reset changes the state (for Newton's law
//! `v⁺ = c' − e (v⁻ − c')` on a velocity, along that velocity; found as the largest column
//! of `DR − I`, or declared by [`Model::impact_direction`]), and `μ` the multiplier that keeps the contact: for a
//! first-order contact (the field crosses the guard at a rate) `dh/dt = 0` along `v`,
//! `μ = −r_f / (∇h · d)`; for a second-order one (a position-level contact, `h = dh/dt = 0`)
//! `d²h/dt² = 0` along `v`, `μ = −D_f r / D_d r`, with `r = dh/dt|f` the rate and `D_w` its
//! derivative along `w`: the model's own ([`Model::rate_derivative`], exact from `model!`),
//! else Richardson-extrapolated central differences of the rate (`τ` of [`rate_step`]). The
//! motion is the same for every restitution `e`: `R` only supplies `d`. It lasts while `f`
//! keeps pressing into the guard (`μ` keeps its sign), which the exit function
//! `direction · r_f` (first order) or `direction · D_f r` (second order) watches: its zero is
//! where the contact force vanishes (lift-off).

use crate::error::{At, Error, SurfaceRef};
use crate::intersection::{intersection_point, CORNERS, MAX_SURFACES};
use crate::model::{
    time_scale, Direction, FilippovPoint, Model, State, Transition, EPS_CBRT, EPS_QUARTER,
};

/// Values of the exit functions of a sliding motion (two per surface slid along; `+∞` where
/// unused).
pub(crate) type Exits = [f64; 2 * MAX_SURFACES];
use crate::motion::Motion;
use crate::trajectory::Stats;

/// `At` for an error report, the motion's surfaces named by the model.
pub(crate) fn at<Md, const N: usize, const S: usize>(
    model: &Md,
    t: f64,
    motion: &Motion<Md::Mode>,
    x: &State<N>,
) -> At
where
    Md: Model<N, S>,
{
    At {
        t,
        mode: motion.named(|i| model.surface_name(i)).to_string(),
        state: x.iter().copied().collect(),
    }
}

/// Whether every component of `v` and every one of `extra` is finite, in a form that costs a
/// multiply and an add per component: `Σ 0·vᵢ` is `±0` when all are finite and `NaN` as soon as
/// one is infinite or `NaN` (the check runs at every stage of every step).
#[inline(always)]
pub(crate) fn all_finite<const N: usize, const E: usize>(v: &State<N>, extra: [f64; E]) -> bool {
    let mut zero = 0.0;
    for i in 0..N {
        zero += v[i] * 0.0;
    }
    for e in extra {
        zero += e * 0.0;
    }
    zero == 0.0
}

/// A mode's field, counted and checked for finiteness.
#[inline]
pub(crate) fn mode_field<Md, const N: usize, const S: usize>(
    model: &Md,
    mode: Md::Mode,
    t: f64,
    x: &State<N>,
    stats: &mut Stats,
) -> Result<State<N>, Error>
where
    Md: Model<N, S>,
{
    stats.field_evaluations += 1;
    let f = model.field(mode, t, x);
    if all_finite(&f, []) {
        Ok(f)
    } else {
        Err(Error::NonFiniteField(at(model, t, &Motion::Mode(mode), x)))
    }
}

/// A switching function's rate along `f`, counted and checked.
pub(crate) fn rate<Md, const N: usize, const S: usize>(
    model: &Md,
    mode: Md::Mode,
    i: usize,
    t: f64,
    x: &State<N>,
    f: &State<N>,
    stats: &mut Stats,
) -> Result<f64, Error>
where
    Md: Model<N, S>,
{
    stats.surface_evaluations += 1;
    let r = model.surface_rate(i, t, x, f);
    if r.is_finite() {
        Ok(r)
    } else {
        Err(non_finite_surface(model, i, &Motion::Mode(mode), t, x))
    }
}

/// Both fields and normal components for Filippov sliding on `surface` ([`Model::filippov_point`]),
/// counted as two field and two rate evaluations. Finiteness is checked by the caller on the
/// velocity and the normal components, which every non-finite input reaches.
#[inline]
pub(crate) fn filippov_point<Md, const N: usize, const S: usize>(
    model: &Md,
    surface: usize,
    alpha: Md::Mode,
    beta: Md::Mode,
    t: f64,
    x: &State<N>,
    stats: &mut Stats,
) -> FilippovPoint<N>
where
    Md: Model<N, S>,
{
    stats.field_evaluations += 2;
    stats.surface_evaluations += 2;
    model.filippov_point(surface, alpha, beta, t, x)
}

/// The Filippov point on `surface` between `alpha` and `beta` at `(t, x)` where sliding is not
/// yet established (its velocity may be undefined), with the fields and normal components
/// checked for finiteness; a non-finite field names its mode.
pub(crate) fn filippov_point_checked<Md, const N: usize, const S: usize>(
    model: &Md,
    surface: usize,
    alpha: Md::Mode,
    beta: Md::Mode,
    t: f64,
    x: &State<N>,
    stats: &mut Stats,
) -> Result<FilippovPoint<N>, Error>
where
    Md: Model<N, S>,
{
    let p = filippov_point(model, surface, alpha, beta, t, x, stats);
    for (f, n, mode) in [(&p.fa, p.na, alpha), (&p.fb, p.nb, beta)] {
        if !f.iter().all(|c| c.is_finite()) {
            return Err(Error::NonFiniteField(at(model, t, &Motion::Mode(mode), x)));
        }
        if !n.is_finite() {
            return Err(non_finite_surface(
                model,
                surface,
                &Motion::Mode(mode),
                t,
                x,
            ));
        }
    }
    Ok(p)
}

/// What the driver keeps of the last evaluation of a sliding velocity in a step, so that the
/// exit values (and, for one surface, the projection) at the end of the step need no new one.
#[derive(Clone, Copy, Debug)]
pub(crate) enum StageEnd<const N: usize> {
    /// Filippov sliding on one surface.
    Filippov(FilippovEnd<N>),
    /// Sliding on an intersection: its exit values.
    Intersection(Exits),
    /// A contact: its exit values.
    Contact(Exits),
}

/// What the driver keeps of a Filippov point: the normal components (the exit values) and the
/// difference of the fields `fα − fβ` (the direction of the projection), without the fields.
#[derive(Clone, Copy, Debug)]
pub(crate) struct FilippovEnd<const N: usize> {
    pub diff: State<N>,
    pub na: f64,
    pub nb: f64,
}

/// The velocity `v = fβ + (fα − fβ) r` of sliding on `surface` between `alpha` and `beta` at
/// `(t, x)` as a stage of a step evaluates it, with what the driver keeps of the point: `v` and
/// `fβn` checked for finiteness (a non-finite field makes `v` non-finite), `fαn` left to
/// [`FilippovEnd::na_error`] where the end of the step reads it — the stages before the last
/// need neither it nor `fα − fβ`, and then the compiler does not compute them there.
/// `alpha_side` names the motion in an error.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(crate) fn filippov_stage<Md, const N: usize, const S: usize>(
    model: &Md,
    surface: usize,
    alpha: Md::Mode,
    beta: Md::Mode,
    alpha_side: i8,
    t: f64,
    x: &State<N>,
    stats: &mut Stats,
) -> Result<(State<N>, FilippovEnd<N>), Error>
where
    Md: Model<N, S>,
{
    stats.field_evaluations += 2;
    stats.surface_evaluations += 2;
    let p = model.filippov_velocity(surface, alpha, beta, t, x);
    let v = p.velocity;
    if all_finite(&v, [p.nb]) {
        let end = FilippovEnd {
            diff: p.diff,
            na: p.na,
            nb: p.nb,
        };
        Ok((v, end))
    } else {
        Err(filippov_error(
            model, surface, alpha, beta, alpha_side, t, x, stats,
        ))
    }
}

/// [`filippov_stage`] with `fαn` checked too: the velocity and the point at `(t, x)`.
#[allow(clippy::too_many_arguments)]
pub(crate) fn filippov_eval<Md, const N: usize, const S: usize>(
    model: &Md,
    surface: usize,
    alpha: Md::Mode,
    beta: Md::Mode,
    alpha_side: i8,
    t: f64,
    x: &State<N>,
    stats: &mut Stats,
) -> Result<(State<N>, FilippovEnd<N>), Error>
where
    Md: Model<N, S>,
{
    let (v, end) = filippov_stage(model, surface, alpha, beta, alpha_side, t, x, stats)?;
    let motion = Motion::Filippov {
        surface,
        alpha,
        beta,
        alpha_side,
    };
    match end.na_error(model, surface, &motion, t, x) {
        None => Ok((v, end)),
        Some(e) => Err(e),
    }
}

impl<const N: usize> FilippovEnd<N> {
    /// The error of a non-finite `fαn` (which [`filippov_stage`] leaves to the end of the
    /// step) on `surface`, naming `motion` at `(t, x)`; `None` when `fαn` is finite. An
    /// `Option` rather than a `Result` carrying the point: the caller branches on it without
    /// the point making a round trip through memory behind the error's size.
    #[inline]
    pub(crate) fn na_error<Md, const S: usize>(
        &self,
        model: &Md,
        surface: usize,
        motion: &Motion<Md::Mode>,
        t: f64,
        x: &State<N>,
    ) -> Option<Error>
    where
        Md: Model<N, S>,
    {
        if self.na.is_finite() {
            None
        } else {
            Some(non_finite_surface(model, surface, motion, t, x))
        }
    }
}

/// The error of a non-finite value or rate of `surface` (cold: out of the step loop).
#[cold]
#[inline(never)]
pub(crate) fn non_finite_surface<Md, const N: usize, const S: usize>(
    model: &Md,
    surface: usize,
    motion: &Motion<Md::Mode>,
    t: f64,
    x: &State<N>,
) -> Error
where
    Md: Model<N, S>,
{
    Error::NonFiniteSurface {
        surface: SurfaceRef::of(model, surface),
        at: at(model, t, motion, x),
    }
}

/// The velocity of sliding on the intersection of `surfaces[..count]` at `(t, x)`, checked for
/// finiteness, with its exit values (one solution for the weights, on `branch`, serves both).
#[allow(clippy::too_many_arguments)]
pub(crate) fn intersection_eval<Md, const N: usize, const S: usize>(
    model: &Md,
    surfaces: &[usize; MAX_SURFACES],
    count: u8,
    modes: &[Md::Mode; CORNERS],
    branch: u8,
    t: f64,
    x: &State<N>,
    stats: &mut Stats,
) -> Result<(State<N>, Exits), Error>
where
    Md: Model<N, S>,
{
    let (v, e) = intersection_point(model, surfaces, count, modes, t, x, stats)?.solve(branch);
    if v.iter().all(|c| c.is_finite()) {
        Ok((v, e))
    } else {
        let motion = Motion::Intersection {
            surfaces: *surfaces,
            count,
            modes: *modes,
            entered: 0,
            branch,
        };
        Err(Error::NonFiniteField(at(model, t, &motion, x)))
    }
}

/// The error of a non-finite Filippov velocity (cold: out of the stage loop): at a two-fold,
/// where `fβn − fαn` vanishes with both, [`Error::TwoFold`]; otherwise a non-finite field.
#[cold]
#[inline(never)]
#[allow(clippy::too_many_arguments)]
fn filippov_error<Md, const N: usize, const S: usize>(
    model: &Md,
    surface: usize,
    alpha: Md::Mode,
    beta: Md::Mode,
    alpha_side: i8,
    t: f64,
    x: &State<N>,
    stats: &mut Stats,
) -> Error
where
    Md: Model<N, S>,
{
    let motion = Motion::Filippov {
        surface,
        alpha,
        beta,
        alpha_side,
    };
    let here = at(model, t, &motion, x);
    match two_fold(model, surface, alpha, beta, t, x, TWO_FOLD, stats) {
        Ok(true) => Error::TwoFold {
            surface: SurfaceRef::of(model, surface),
            at: here,
        },
        // A non-finite field or normal component: the velocity's own error.
        Ok(false) | Err(_) => Error::NonFiniteField(here),
    }
}

/// The least relative size [`two_fold`] takes a normal component for (`10⁻⁶`).
pub(crate) const TWO_FOLD: f64 = 1e-6;

/// Whether `(t, x)` is a two-fold of `surface` between `alpha` and `beta`: both normal
/// components vanish, `|∇h · f| ≤ rel ‖∇h‖ ‖f‖` (∞-norms, `∇h` by central differences) for
/// both fields.
#[allow(clippy::too_many_arguments)]
pub(crate) fn two_fold<Md, const N: usize, const S: usize>(
    model: &Md,
    surface: usize,
    alpha: Md::Mode,
    beta: Md::Mode,
    t: f64,
    x: &State<N>,
    rel: f64,
    stats: &mut Stats,
) -> Result<bool, Error>
where
    Md: Model<N, S>,
{
    let p = filippov_point_checked(model, surface, alpha, beta, t, x, stats)?;
    let g = gradient(model, surface, t, x, stats).amax();
    let tangent = |n: f64, f: &State<N>| n.abs() <= rel * g * f.amax();
    Ok(tangent(p.na, &p.fa) && tangent(p.nb, &p.fb))
}

/// The reset of the jump of `mode` on `surface` in `direction`, at `(t, x)`.
pub(crate) fn reset<Md, const N: usize, const S: usize>(
    model: &Md,
    mode: Md::Mode,
    surface: usize,
    direction: Direction,
    t: f64,
    x: &State<N>,
) -> Result<State<N>, Error>
where
    Md: Model<N, S>,
{
    let motion = Motion::Constrained {
        surface,
        mode,
        direction: direction.sign() as i8,
        order: 0,
    };
    match model.transition(mode, surface, direction, t, x) {
        Transition::Jump { state, .. } if state.iter().all(|v| v.is_finite()) => Ok(state),
        Transition::Jump { .. } => Err(Error::NonFiniteReset {
            surface: SurfaceRef::of(model, surface),
            at: at(model, t, &motion, x),
        }),
        _ => Err(Error::ResetUndefined {
            surface: SurfaceRef::of(model, surface),
            at: at(model, t, &motion, x),
        }),
    }
}

/// The time step `τ = ε^{1/4} min(1, (1+‖x‖∞)/(1+‖f‖∞))` of the differences of a rate along
/// a field `f` at `x`: a time of the field's own scale, at most `ε^{1/4}` (so that a geometry
/// offset far from the origin does not stretch it). With an exact rate its rounding is
/// `ε |r| / τ`; with the default difference quotient of `h` it is `ε |h| / (τ δ)`, below the
/// `10⁻⁶` that decisions at a surface allow.
pub(crate) fn rate_step<const N: usize>(x: &State<N>, f: &State<N>) -> f64 {
    EPS_QUARTER * time_scale(x, f)
}

/// The derivative `D_w r` of the rate `r = dh_i/dt|f_mode` along `w` (with `∂/∂t` weighted by
/// `dt`, 1 for a flow, 0 for a direction in the state): `(r(t + τ dt, x + τ w) − r(t − τ dt,
/// x − τ w)) / 2τ`.
#[allow(clippy::too_many_arguments)]
fn rate_along<Md, const N: usize, const S: usize>(
    model: &Md,
    mode: Md::Mode,
    i: usize,
    (t, dt): (f64, f64),
    x: &State<N>,
    w: &State<N>,
    tau: f64,
    stats: &mut Stats,
) -> Result<f64, Error>
where
    Md: Model<N, S>,
{
    let mut r = [0.0; 2];
    for (ri, s) in r.iter_mut().zip([tau, -tau]) {
        let (tt, xx) = (t + s * dt, x + w * s);
        let f = mode_field(model, mode, tt, &xx, stats)?;
        *ri = rate(model, mode, i, tt, &xx, &f, stats)?;
    }
    Ok((r[0] - r[1]) / (2.0 * tau))
}

/// The model's own derivative of the rate along `(dt, w)` ([`Model::rate_derivative`]),
/// counted as one field evaluation, or `None` where it has none (or it is not finite: the
/// difference then decides, and reports a non-finite rate itself).
#[allow(clippy::too_many_arguments)]
pub(crate) fn exact_rate_derivative<Md, const N: usize, const S: usize>(
    model: &Md,
    mode: Md::Mode,
    i: usize,
    (t, dt): (f64, f64),
    x: &State<N>,
    w: &State<N>,
    stats: &mut Stats,
) -> Option<f64>
where
    Md: Model<N, S>,
{
    let d = model.rate_derivative(mode, i, t, x, dt, w)?;
    stats.field_evaluations += 1;
    d.is_finite().then_some(d)
}

/// The derivative `D_w r` of the rate `r = dh_i/dt|f_mode` along `(dt, w)`: the model's own
/// ([`Model::rate_derivative`]), else Richardson's extrapolation of central differences of the
/// rate, `(4 D_τ − D_{2τ})/3` (truncation `O(τ⁴)`; `τ` of [`rate_step`], taken at the field
/// `f`).
#[allow(clippy::too_many_arguments)]
fn rate_derivative<Md, const N: usize, const S: usize>(
    model: &Md,
    mode: Md::Mode,
    i: usize,
    (t, dt): (f64, f64),
    x: &State<N>,
    (w, f): (&State<N>, &State<N>),
    stats: &mut Stats,
) -> Result<f64, Error>
where
    Md: Model<N, S>,
{
    if let Some(d) = exact_rate_derivative(model, mode, i, (t, dt), x, w, stats) {
        return Ok(d);
    }
    let tau = rate_step(x, f);
    let near = rate_along(model, mode, i, (t, dt), x, w, tau, stats)?;
    let far = rate_along(model, mode, i, (t, dt), x, w, 2.0 * tau, stats)?;
    let c = (4.0 * near - far) / 3.0;
    if c.is_finite() {
        Ok(c)
    } else {
        Err(non_finite_surface(model, i, &Motion::Mode(mode), t, x))
    }
}

/// `d²h_i/dt²` along the flow of `mode` at `(t, x)` (`f` its field there): the derivative of
/// the rate along the flow, `D_f r` ([`rate_derivative`]). Decides contacts of second order,
/// and is the exit function of one: its sign changes where the contact force vanishes
/// (lift-off).
pub(crate) fn rate_change<Md, const N: usize, const S: usize>(
    model: &Md,
    mode: Md::Mode,
    i: usize,
    t: f64,
    x: &State<N>,
    f: &State<N>,
    stats: &mut Stats,
) -> Result<f64, Error>
where
    Md: Model<N, S>,
{
    rate_derivative(model, mode, i, (t, 1.0), x, (f, f), stats)
}

/// The impact direction `d` of the jump of `mode` on guard `surface` in `direction` at
/// `(t, x)` (`f` the field there), for a contact of order `order` (max-norm 1): the model's own
/// ([`Model::impact_direction`]), else, among the columns of `DR − I` (the change the reset
/// `R` makes per unit change of one state, `[R(x + εeⱼ) − x − εeⱼ − (R(x) − x)] / ε`,
/// `ε = ε^{1/3}(1 + |xⱼ|)`), the one that moves the contact's constraint most: `h` for a
/// first-order contact, its rate for a second-order one (a reset that also puts a position
/// back on the guard has a column for that position, which does not act on the rate). An
/// impact law acts on the states it resets whatever the approach; a probe along the flow
/// would see no change where the contact force vanishes. `None` where the reset changes
/// nothing that moves the constraint.
#[allow(clippy::too_many_arguments)]
pub(crate) fn impact_direction<Md, const N: usize, const S: usize>(
    model: &Md,
    mode: Md::Mode,
    surface: usize,
    direction: Direction,
    order: u8,
    t: f64,
    (x, f): (&State<N>, &State<N>),
    stats: &mut Stats,
) -> Result<Option<State<N>>, Error>
where
    Md: Model<N, S>,
{
    let unit = |d: State<N>| {
        let n = d.amax();
        (n > 0.0 && n.is_finite()).then(|| d / n)
    };
    if let Some(d) = model.impact_direction(mode, surface, direction, t, x) {
        return Ok(unit(d));
    }
    let r0 = rate(model, mode, surface, t, x, f, stats)?;
    let h_t = rate(model, mode, surface, t, x, &State::zeros(), stats)?;
    let tau = rate_step(x, f);
    let base = reset(model, mode, surface, direction, t, x)? - x;
    let mut best: Option<(f64, State<N>)> = None;
    for j in 0..N {
        // A one-sided difference, to the other side where the reset is undefined on the first
        // (a guard `v ≤ c'` fails at `v + ε`).
        let column = |eps: f64| {
            let mut xj = *x;
            xj[j] += eps;
            Ok::<_, Error>((reset(model, mode, surface, direction, t, &xj)? - xj - base) / eps)
        };
        let eps = EPS_CBRT * (1.0 + x[j].abs());
        let col = match column(eps) {
            Err(Error::ResetUndefined { .. }) => column(-eps)?,
            other => other?,
        };
        let Some(col) = unit(col) else {
            continue;
        };
        let acts = if order == 2 {
            if let Some(d) = exact_rate_derivative(model, mode, surface, (t, 0.0), x, &col, stats) {
                d
            } else {
                let xc = x + col * tau;
                let fc = mode_field(model, mode, t, &xc, stats)?;
                (rate(model, mode, surface, t, &xc, &fc, stats)? - r0) / tau
            }
        } else {
            rate(model, mode, surface, t, x, &col, stats)? - h_t
        };
        if acts.is_finite() && best.is_none_or(|(a, _)| acts.abs() > a) {
            best = Some((acts.abs(), col));
        }
    }
    Ok(best.filter(|&(a, _)| a > 0.0).map(|(_, d)| d))
}

/// A contact's velocity at a point, with what its projection and exit need.
#[derive(Clone, Copy, Debug)]
pub(crate) struct ContactPoint<const N: usize> {
    /// The contact velocity `v = f + μ d`.
    pub v: State<N>,
    /// The impact direction `d`.
    pub d: State<N>,
    /// What `μ` acts on: `D_d r` (second order) or `∇h · d` (first order).
    pub along_d: f64,
    /// How the free field presses into the guard: `D_f r` (second order) or `r_f` (first).
    pub push: f64,
}

/// The contact velocity `v = f + μ d` of a constrained motion of contact order `order` on
/// guard `surface` (module docs), `f` the field of `mode` at `(t, x)` ([`ContactPoint`]).
#[allow(clippy::too_many_arguments)]
pub(crate) fn contact_velocity<Md, const N: usize, const S: usize>(
    model: &Md,
    mode: Md::Mode,
    surface: usize,
    direction: Direction,
    order: u8,
    t: f64,
    x: &State<N>,
    f: &State<N>,
    stats: &mut Stats,
) -> Result<ContactPoint<N>, Error>
where
    Md: Model<N, S>,
{
    let motion = Motion::Constrained {
        surface,
        mode,
        direction: direction.sign() as i8,
        order,
    };
    let no_direction = || Error::NonFiniteField(at(model, t, &motion, x));
    let d = impact_direction(model, mode, surface, direction, order, t, (x, f), stats)?
        .ok_or_else(no_direction)?;
    let (push, along_d) = if order == 2 {
        let push = rate_change(model, mode, surface, t, x, f, stats)?;
        let along_d = rate_derivative(model, mode, surface, (t, 0.0), x, (&d, f), stats)?;
        (push, along_d)
    } else {
        let push = rate(model, mode, surface, t, x, f, stats)?;
        let zero = rate(model, mode, surface, t, x, &State::zeros(), stats)?;
        (push, rate(model, mode, surface, t, x, &d, stats)? - zero)
    };
    let v = f - d * (push / along_d);
    if v.iter().all(|c| c.is_finite()) {
        Ok(ContactPoint {
            v,
            d,
            along_d,
            push,
        })
    } else {
        Err(no_direction())
    }
}

/// The velocity of any motion at `(t, x)`, with the Filippov point it was built from (for
/// Filippov sliding), so that exit values and projection can reuse it.
pub(crate) fn motion_eval<Md, const N: usize, const S: usize>(
    model: &Md,
    motion: Motion<Md::Mode>,
    t: f64,
    x: &State<N>,
    stats: &mut Stats,
) -> Result<(State<N>, Option<StageEnd<N>>), Error>
where
    Md: Model<N, S>,
{
    match motion {
        Motion::Mode(m) => Ok((mode_field(model, m, t, x, stats)?, None)),
        Motion::Filippov {
            surface,
            alpha,
            beta,
            alpha_side,
        } => {
            let (v, end) = filippov_eval(model, surface, alpha, beta, alpha_side, t, x, stats)?;
            Ok((v, Some(StageEnd::Filippov(end))))
        }
        Motion::Intersection {
            surfaces,
            count,
            modes,
            branch,
            ..
        } => {
            let (v, exits) =
                intersection_eval(model, &surfaces, count, &modes, branch, t, x, stats)?;
            Ok((v, Some(StageEnd::Intersection(exits))))
        }
        Motion::Constrained {
            surface,
            mode,
            direction,
            order,
        } => {
            let f = mode_field(model, mode, t, x, stats)?;
            let d = direction_of(direction);
            let c = contact_velocity(model, mode, surface, d, order, t, x, &f, stats)?;
            Ok((
                c.v,
                Some(StageEnd::Contact(contact_exits(direction, c.push))),
            ))
        }
    }
}

/// The velocity of any motion at `(t, x)`.
pub(crate) fn motion_velocity<Md, const N: usize, const S: usize>(
    model: &Md,
    motion: Motion<Md::Mode>,
    t: f64,
    x: &State<N>,
    stats: &mut Stats,
) -> Result<State<N>, Error>
where
    Md: Model<N, S>,
{
    Ok(motion_eval(model, motion, t, x, stats)?.0)
}

/// The exit values `[direction · push, +∞, …]` of a contact whose free field presses into its
/// guard at `push` (`D_f r` or `r_f`).
fn contact_exits(direction: i8, push: f64) -> Exits {
    let mut e = [f64::INFINITY; 2 * MAX_SURFACES];
    e[0] = f64::from(direction) * push;
    e
}

/// The exit values `[−s fαn, s fβn, +∞, +∞]` of Filippov sliding from an evaluated point.
fn filippov_exits<const N: usize>(alpha_side: i8, p: &FilippovEnd<N>) -> Exits {
    let s = f64::from(alpha_side);
    let mut e = [f64::INFINITY; 2 * MAX_SURFACES];
    (e[0], e[1]) = (-s * p.na, s * p.nb);
    e
}

/// Exit values of `motion` from `point`, the end of a stage evaluated for that motion, when it
/// holds them (Filippov sliding, an intersection). Plain values rather than a `Result`: on the
/// step loop's path they do not make a round trip through memory behind the error's size.
#[inline]
pub(crate) fn known_exits<M, const N: usize>(
    motion: Motion<M>,
    point: Option<&StageEnd<N>>,
) -> Option<Exits> {
    match (motion, point) {
        (Motion::Filippov { alpha_side, .. }, Some(StageEnd::Filippov(p))) => {
            Some(filippov_exits(alpha_side, p))
        }
        (Motion::Intersection { .. }, Some(StageEnd::Intersection(e)))
        | (Motion::Constrained { .. }, Some(StageEnd::Contact(e))) => Some(*e),
        _ => None,
    }
}

/// Exit values of `motion` at `(t, x)`, from `point` when it was evaluated there.
pub(crate) fn exits_at<Md, const N: usize, const S: usize>(
    model: &Md,
    motion: Motion<Md::Mode>,
    t: f64,
    x: &State<N>,
    point: Option<&StageEnd<N>>,
    stats: &mut Stats,
) -> Result<Exits, Error>
where
    Md: Model<N, S>,
{
    match known_exits(motion, point) {
        Some(e) => Ok(e),
        None => exit_values(model, motion, t, x, stats),
    }
}

/// `+1 → Rising`, otherwise `Falling`.
pub(crate) fn direction_of(sign: i8) -> Direction {
    if sign > 0 {
        Direction::Rising
    } else {
        Direction::Falling
    }
}

/// Exit functions of a sliding motion: each stays positive while the motion lasts (unused
/// ones are `+∞`). Filippov: `[−s fαn, s fβn]` (α, β press into the surface), `s` the sign of
/// `h` on α's side. On an intersection: `[λ₀, 1 − λ₀, λ₁, 1 − λ₁]` (see [`crate::intersection`]).
/// Constrained: `[d · dh/dt|f]` for a first-order contact, `[d · d²h/dt²|f]` for a
/// second-order one ([`rate_change`]; the field presses into the guard in its direction `d`).
pub(crate) fn exit_values<Md, const N: usize, const S: usize>(
    model: &Md,
    motion: Motion<Md::Mode>,
    t: f64,
    x: &State<N>,
    stats: &mut Stats,
) -> Result<Exits, Error>
where
    Md: Model<N, S>,
{
    match motion {
        Motion::Mode(_) => Ok([f64::INFINITY; 2 * MAX_SURFACES]),
        Motion::Intersection {
            surfaces,
            count,
            modes,
            branch,
            ..
        } => Ok(intersection_eval(model, &surfaces, count, &modes, branch, t, x, stats)?.1),
        Motion::Filippov {
            surface,
            alpha,
            beta,
            alpha_side,
        } => {
            let (_, end) = filippov_eval(model, surface, alpha, beta, alpha_side, t, x, stats)?;
            Ok(filippov_exits(alpha_side, &end))
        }
        Motion::Constrained {
            surface,
            mode,
            direction,
            order,
        } => {
            let f = mode_field(model, mode, t, x, stats)?;
            let r = if order == 2 {
                rate_change(model, mode, surface, t, x, &f, stats)?
            } else {
                rate(model, mode, surface, t, x, &f, stats)?
            };
            Ok(contact_exits(direction, r))
        }
    }
}

/// Second derivative of `h_i` along the flow of `mode`: `d²h/dt²` at `(t, x)`
/// ([`rate_change`]).
pub(crate) fn curvature<Md, const N: usize, const S: usize>(
    model: &Md,
    mode: Md::Mode,
    i: usize,
    t: f64,
    x: &State<N>,
    stats: &mut Stats,
) -> Result<f64, Error>
where
    Md: Model<N, S>,
{
    let f = mode_field(model, mode, t, x, stats)?;
    rate_change(model, mode, i, t, x, &f, stats)
}

/// The probe step `δ = ε^{1/4}(1+‖x‖∞)/(1+‖f‖∞)` of the second-order tests at a surface.
pub(crate) fn probe_step<const N: usize>(x: &State<N>, f: &State<N>) -> f64 {
    EPS_QUARTER * (1.0 + x.amax()) / (1.0 + f.amax())
}

/// The flow of `mode` from `(t, x)` over `tau` (either sign) by one classic RK4 step, `f` the
/// field at `(t, x)`; local error `O(τ⁵)`.
pub(crate) fn flow<Md, const N: usize, const S: usize>(
    model: &Md,
    mode: Md::Mode,
    t: f64,
    x: &State<N>,
    f: &State<N>,
    tau: f64,
    stats: &mut Stats,
) -> Result<State<N>, Error>
where
    Md: Model<N, S>,
{
    let k1 = *f;
    let k2 = mode_field(model, mode, t + 0.5 * tau, &(x + k1 * (0.5 * tau)), stats)?;
    let k3 = mode_field(model, mode, t + 0.5 * tau, &(x + k2 * (0.5 * tau)), stats)?;
    let k4 = mode_field(model, mode, t + tau, &(x + k3 * tau), stats)?;
    Ok(x + (k1 + (k2 + k3) * 2.0 + k4) * (tau / 6.0))
}

/// Gradient `∇ₓh_i(t, x)` by central differences, step `ε^{1/3}(1 + |xⱼ|)` per component.
pub(crate) fn gradient<Md, const N: usize, const S: usize>(
    model: &Md,
    i: usize,
    t: f64,
    x: &State<N>,
    stats: &mut Stats,
) -> State<N>
where
    Md: Model<N, S>,
{
    let mut g = State::<N>::zeros();
    for j in 0..N {
        let d = EPS_CBRT * (1.0 + x[j].abs());
        let (mut xp, mut xm) = (*x, *x);
        xp[j] += d;
        xm[j] -= d;
        g[j] = (model.surface(i, t, &xp) - model.surface(i, t, &xm)) / (2.0 * d);
    }
    stats.surface_evaluations += 2 * N;
    g
}

/// `x` put back on guard `i` (value `hv` there) by one Newton step along its gradient,
/// `x − ∇h · h/‖∇h‖²`; `x` itself where `h` is already zero (or not finite) or the gradient
/// degenerate.
pub(crate) fn onto_guard<Md, const N: usize, const S: usize>(
    model: &Md,
    i: usize,
    t: f64,
    x: &State<N>,
    hv: f64,
    stats: &mut Stats,
) -> State<N>
where
    Md: Model<N, S>,
{
    if hv == 0.0 || !hv.is_finite() {
        return *x;
    }
    let g = gradient(model, i, t, x, stats);
    let g2 = g.norm_squared();
    if g2 > 0.0 && g2.is_finite() {
        x - g * (hv / g2)
    } else {
        *x
    }
}

/// Rate of `h_i` along `f` with an error estimate, for decisions at a surface: central
/// differences with steps `δ` and `2δ`, `δ = ε^{1/3} (1+‖x‖∞)/(1+‖f‖∞)` (not capped like
/// [`crate::rate_by_difference`]'s: a longer step only makes the estimate more cautious); the
/// estimate is `|r_δ − r_2δ|` (four times the `O(δ²)` truncation error of `r_δ`) plus the
/// rounding `4ε max(|h|, 1 + ‖x‖∞)/δ` (the terms of `h` are of the state's size where `h` is
/// small). Evaluates `h` directly, so it is meaningful whatever `surface_rate` does.
pub(crate) fn rate_estimate<Md, const N: usize, const S: usize>(
    model: &Md,
    i: usize,
    t: f64,
    x: &State<N>,
    f: &State<N>,
    stats: &mut Stats,
) -> (f64, f64)
where
    Md: Model<N, S>,
{
    let delta = EPS_CBRT * (1.0 + x.amax()) / (1.0 + f.amax());
    let h = |d: f64| model.surface(i, t + d, &(x + f * d));
    let (p1, m1, p2, m2) = (h(delta), h(-delta), h(2.0 * delta), h(-2.0 * delta));
    stats.surface_evaluations += 4;
    let r1 = (p1 - m1) / (2.0 * delta);
    let r2 = (p2 - m2) / (4.0 * delta);
    // The values' rounding is that of the terms they are differences of, of the state's size
    // (`y − c(t)` near contact is small; `y` and `c` are not).
    let scale = p1
        .abs()
        .max(m1.abs())
        .max(p2.abs())
        .max(m2.abs())
        .max(1.0 + x.amax());
    (r1, (r1 - r2).abs() + 4.0 * f64::EPSILON * scale / delta)
}
