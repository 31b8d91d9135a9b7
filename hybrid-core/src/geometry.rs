//! Local geometry of the flow at a surface, by the model's own derivatives where it has them
//! and by differences otherwise: rates and their derivatives along the flow (the curvature
//! `d²h/dt²`), gradients, a short flow, the projection onto a guard, and the impact direction
//! of a reset.

use crate::error::{Error, Fault};
use crate::eval::{non_finite_surface, Probe};
use crate::model::{time_scale, Direction, Model, State, EPS_CBRT, EPS_QUARTER};
use crate::motion::Motion;
use crate::stepper::scaled_norm;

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
fn rate_along<Md, const N: usize, const S: usize>(
    probe: &mut Probe<'_, Md, N, S>,
    mode: Md::Mode,
    i: usize,
    (t, dt): (f64, f64),
    x: &State<N>,
    w: &State<N>,
    tau: f64,
) -> Result<f64, Fault>
where
    Md: Model<N, S>,
{
    let mut r = [0.0; 2];
    for (ri, s) in r.iter_mut().zip([tau, -tau]) {
        let (tt, xx) = (t + s * dt, x + w * s);
        let f = probe.field(mode, tt, &xx)?;
        *ri = probe.rate(mode, i, tt, &xx, &f)?;
    }
    Ok((r[0] - r[1]) / (2.0 * tau))
}

/// The model's own derivative of the rate along `(dt, w)` ([`Model::rate_derivative`]),
/// counted as one field evaluation, or `None` where it has none (or it is not finite: the
/// difference then decides, and reports a non-finite rate itself).
pub(crate) fn exact_rate_derivative<Md, const N: usize, const S: usize>(
    probe: &mut Probe<'_, Md, N, S>,
    mode: Md::Mode,
    i: usize,
    (t, dt): (f64, f64),
    x: &State<N>,
    w: &State<N>,
) -> Option<f64>
where
    Md: Model<N, S>,
{
    let d = probe.model.rate_derivative(mode, i, t, x, dt, w)?;
    probe.stats.field_evaluations += 1;
    d.is_finite().then_some(d)
}

/// The derivative `D_w r` of the rate `r = dh_i/dt|f_mode` along `(dt, w)`: the model's own
/// ([`Model::rate_derivative`]), else Richardson's extrapolation of central differences of the
/// rate, `(4 D_τ − D_{2τ})/3` (truncation `O(τ⁴)`; `τ` of [`rate_step`], taken at the field
/// `f`).
pub(crate) fn rate_derivative<Md, const N: usize, const S: usize>(
    probe: &mut Probe<'_, Md, N, S>,
    mode: Md::Mode,
    i: usize,
    (t, dt): (f64, f64),
    x: &State<N>,
    (w, f): (&State<N>, &State<N>),
) -> Result<f64, Fault>
where
    Md: Model<N, S>,
{
    if let Some(d) = exact_rate_derivative(probe, mode, i, (t, dt), x, w) {
        return Ok(d);
    }
    let tau = rate_step(x, f);
    let near = rate_along(probe, mode, i, (t, dt), x, w, tau)?;
    let far = rate_along(probe, mode, i, (t, dt), x, w, 2.0 * tau)?;
    let c = (4.0 * near - far) / 3.0;
    if c.is_finite() {
        Ok(c)
    } else {
        Err(Fault::from(non_finite_surface(
            probe.model,
            i,
            &Motion::Mode(mode),
            t,
            x,
        )))
    }
}

/// `d²h_i/dt²` along the flow of `mode` at `(t, x)` (`f` its field there): the derivative of
/// the rate along the flow, `D_f r` ([`rate_derivative`]). Decides contacts of second order,
/// and is the exit function of one: its sign changes where the contact force vanishes
/// (lift-off).
pub(crate) fn rate_change<Md, const N: usize, const S: usize>(
    probe: &mut Probe<'_, Md, N, S>,
    mode: Md::Mode,
    i: usize,
    t: f64,
    x: &State<N>,
    f: &State<N>,
) -> Result<f64, Fault>
where
    Md: Model<N, S>,
{
    rate_derivative(probe, mode, i, (t, 1.0), x, (f, f))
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
#[inline]
pub(crate) fn impact_direction<Md, const N: usize, const S: usize>(
    probe: &mut Probe<'_, Md, N, S>,
    mode: Md::Mode,
    surface: usize,
    direction: Direction,
    order: u8,
    t: f64,
    (x, f): (&State<N>, &State<N>),
) -> Result<Option<State<N>>, Fault>
where
    Md: Model<N, S>,
{
    let unit = |d: State<N>| {
        let n = d.amax();
        (n > 0.0 && n.is_finite()).then(|| d / n)
    };
    if let Some(d) = probe.model.impact_direction(mode, surface, direction, t, x) {
        return Ok(unit(d));
    }
    let r0 = probe.rate(mode, surface, t, x, f)?;
    let h_t = probe.rate(mode, surface, t, x, &State::zeros())?;
    let tau = rate_step(x, f);
    let base = probe.reset(mode, surface, direction, t, x)? - x;
    let mut best: Option<(f64, State<N>)> = None;
    for j in 0..N {
        // A one-sided difference, to the other side where the reset is undefined on the first
        // (a guard `v ≤ c'` fails at `v + ε`).
        let column = |eps: f64| {
            let mut xj = *x;
            xj[j] += eps;
            Ok::<_, Fault>((probe.reset(mode, surface, direction, t, &xj)? - xj - base) / eps)
        };
        let eps = EPS_CBRT * (1.0 + x[j].abs());
        let col = match column(eps) {
            Err(f) if matches!(f.error(), Error::ResetUndefined { .. }) => column(-eps)?,
            other => other?,
        };
        let Some(col) = unit(col) else {
            continue;
        };
        let acts = if order == 2 {
            if let Some(d) = exact_rate_derivative(probe, mode, surface, (t, 0.0), x, &col) {
                d
            } else {
                let xc = x + col * tau;
                let fc = probe.field(mode, t, &xc)?;
                (probe.rate(mode, surface, t, &xc, &fc)? - r0) / tau
            }
        } else {
            probe.rate(mode, surface, t, x, &col)? - h_t
        };
        if acts.is_finite() && best.is_none_or(|(a, _)| acts.abs() > a) {
            best = Some((acts.abs(), col));
        }
    }
    Ok(best.filter(|&(a, _)| a > 0.0).map(|(_, d)| d))
}

/// Second derivative of `h_i` along the flow of `mode`: `d²h/dt²` at `(t, x)`
/// ([`rate_change`]).
pub(crate) fn curvature<Md, const N: usize, const S: usize>(
    probe: &mut Probe<'_, Md, N, S>,
    mode: Md::Mode,
    i: usize,
    t: f64,
    x: &State<N>,
) -> Result<f64, Fault>
where
    Md: Model<N, S>,
{
    let f = probe.field(mode, t, x)?;
    rate_change(probe, mode, i, t, x, &f)
}

/// The probe step `δ = ε^{1/4}(1+‖x‖∞)/(1+‖f‖∞)` of the second-order tests at a surface.
pub(crate) fn probe_step<const N: usize>(x: &State<N>, f: &State<N>) -> f64 {
    EPS_QUARTER * (1.0 + x.amax()) / (1.0 + f.amax())
}

/// The flow of `mode` from `(t, x)` over `tau` (either sign) by one classic RK4 step, `f` the
/// field at `(t, x)`; local error `O(τ⁵)`.
pub(crate) fn flow<Md, const N: usize, const S: usize>(
    probe: &mut Probe<'_, Md, N, S>,
    mode: Md::Mode,
    t: f64,
    x: &State<N>,
    f: &State<N>,
    tau: f64,
) -> Result<State<N>, Fault>
where
    Md: Model<N, S>,
{
    let k1 = *f;
    let k2 = probe.field(mode, t + 0.5 * tau, &(x + k1 * (0.5 * tau)))?;
    let k3 = probe.field(mode, t + 0.5 * tau, &(x + k2 * (0.5 * tau)))?;
    let k4 = probe.field(mode, t + tau, &(x + k3 * tau))?;
    Ok(x + (k1 + (k2 + k3) * 2.0 + k4) * (tau / 6.0))
}

/// Gradient `∇ₓh_i(t, x)` by central differences, step `ε^{1/3}(1 + |xⱼ|)` per component.
pub(crate) fn gradient<Md, const N: usize, const S: usize>(
    probe: &mut Probe<'_, Md, N, S>,
    i: usize,
    t: f64,
    x: &State<N>,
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
        g[j] = (probe.model.surface(i, t, &xp) - probe.model.surface(i, t, &xm)) / (2.0 * d);
    }
    probe.stats.surface_evaluations += 2 * N;
    g
}

/// `x` put back on guard `i` (value `hv` there) by one Newton step along its gradient,
/// `x − ∇h · h/‖∇h‖²`; `x` itself where `h` is already zero (or not finite) or the gradient
/// degenerate.
pub(crate) fn onto_guard<Md, const N: usize, const S: usize>(
    probe: &mut Probe<'_, Md, N, S>,
    i: usize,
    t: f64,
    x: &State<N>,
    hv: f64,
) -> State<N>
where
    Md: Model<N, S>,
{
    if hv == 0.0 || !hv.is_finite() {
        return *x;
    }
    let g = gradient(probe, i, t, x);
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
#[inline]
pub(crate) fn rate_estimate<Md, const N: usize, const S: usize>(
    probe: &mut Probe<'_, Md, N, S>,
    i: usize,
    t: f64,
    x: &State<N>,
    f: &State<N>,
) -> (f64, f64)
where
    Md: Model<N, S>,
{
    let delta = EPS_CBRT * (1.0 + x.amax()) / (1.0 + f.amax());
    let h = |d: f64| probe.model.surface(i, t + d, &(x + f * d));
    let (p1, m1, p2, m2) = (h(delta), h(-delta), h(2.0 * delta), h(-2.0 * delta));
    probe.stats.surface_evaluations += 4;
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

/// Up to two Newton steps `x ← x + dx` onto a motion's surfaces, `step` giving `dx` at `x`
/// (`None`: on them already, or no step); a step whose correction is at most a thousandth of
/// the tolerance (the scaled norm with `(atol, rtol)`) is not taken, and ends the iteration.
/// Says whether `x` moved.
pub(crate) fn newton_onto<const N: usize>(
    x: &mut State<N>,
    (atol, rtol): (f64, f64),
    mut step: impl FnMut(&State<N>) -> Result<Option<State<N>>, Fault>,
) -> Result<bool, Fault> {
    let mut moved = false;
    for _ in 0..2 {
        let Some(dx) = step(x)? else {
            break;
        };
        if scaled_norm(&dx, x, x, atol, rtol, N) <= 1e-3 {
            break;
        }
        *x += dx;
        moved = true;
    }
    Ok(moved)
}
