//! Contact (constrained sliding) after a jump: when the reset `R` of a guard maps the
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
//! else Richardson-extrapolated central differences of the rate (`τ` of [`rate_step`](crate::geometry::rate_step)). The
//! motion is the same for every restitution `e`: `R` only supplies `d`. It lasts while `f`
//! keeps pressing into the guard (`μ` keeps its sign), which the exit function
//! `direction · r_f` (first order) or `direction · D_f r` (second order) watches: its zero is
//! where the contact force vanishes (lift-off).

use crate::error::{Error, Fault};
use crate::eval::{at, Probe};
use crate::geometry::{impact_direction, onto_guard, rate_change, rate_derivative};
use crate::model::{Direction, Model, State};
use crate::motion::Contact;
use crate::motion::{Exits, Motion, MAX_SURFACES};
use crate::stepper::Rhs;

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

/// The contact velocity `v = f + μ d` of `contact` (module docs), `f` the field of its mode at
/// `(t, x)` ([`ContactPoint`]).
pub(crate) fn contact_velocity<Md, const N: usize, const S: usize>(
    probe: &mut Probe<'_, Md, N, S>,
    contact: Contact<Md::Mode>,
    t: f64,
    x: &State<N>,
    f: &State<N>,
) -> Result<ContactPoint<N>, Fault>
where
    Md: Model<N, S>,
{
    let Contact {
        surface,
        mode,
        direction,
        order,
    } = contact;
    let model = probe.model;
    let no_direction = || no_contact_direction(model, surface, mode, direction, order, t, x);
    let d = impact_direction(probe, mode, surface, direction, order, t, (x, f))?
        .ok_or_else(no_direction)?;
    let (push, along_d) = if order == 2 {
        let push = rate_change(probe, mode, surface, t, x, f)?;
        let along_d = rate_derivative(probe, mode, surface, (t, 0.0), x, (&d, f))?;
        (push, along_d)
    } else {
        let push = probe.rate(mode, surface, t, x, f)?;
        let zero = probe.rate(mode, surface, t, x, &State::zeros())?;
        (push, probe.rate(mode, surface, t, x, &d)? - zero)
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
        Err(Fault::from(no_direction()))
    }
}

/// The error of a contact whose velocity is not finite (or whose impact direction is
/// undefined) at `(t, x)`: off the hot path.
#[cold]
#[inline(never)]
fn no_contact_direction<Md, const N: usize, const S: usize>(
    model: &Md,
    surface: usize,
    mode: Md::Mode,
    direction: Direction,
    order: u8,
    t: f64,
    x: &State<N>,
) -> Error
where
    Md: Model<N, S>,
{
    let motion = Motion::Constrained(Contact {
        surface,
        mode,
        direction,
        order,
    });
    Error::NonFiniteField(at(model, t, &motion, x))
}

/// The exit values `[direction · push, +∞, …]` of a contact whose free field presses into its
/// guard at `push` (`D_f r` or `r_f`).
pub(crate) fn contact_exits(direction: Direction, push: f64) -> Exits {
    let mut e = [f64::INFINITY; 2 * MAX_SURFACES];
    e[0] = direction.sign() * push;
    e
}

/// The velocity of `contact` at `(t, x)`, with its exit values.
#[inline]
pub(crate) fn contact_eval<Md, const N: usize, const S: usize>(
    probe: &mut Probe<'_, Md, N, S>,
    contact: Contact<Md::Mode>,
    t: f64,
    x: &State<N>,
) -> Result<(State<N>, Exits), Fault>
where
    Md: Model<N, S>,
{
    let f = probe.field(contact.mode, t, x)?;
    let c = contact_velocity(probe, contact, t, x, &f)?;
    Ok((c.v, contact_exits(contact.direction, c.push)))
}

/// The stages of a step sliding along a guard after a jump ([`Motion::Constrained`]).
pub(crate) struct ConstrainedStage<'a, 'm, Md, const N: usize, const S: usize>
where
    Md: Model<N, S>,
{
    pub probe: &'a mut Probe<'m, Md, N, S>,
    pub contact: Contact<Md::Mode>,
}

impl<Md, const N: usize, const S: usize> Rhs<N> for ConstrainedStage<'_, '_, Md, N, S>
where
    Md: Model<N, S>,
{
    /// The contact's exit values, for the end of the step.
    type Extra = Exits;

    fn eval(&mut self, t: f64, x: &State<N>) -> Result<(State<N>, Exits), Fault> {
        contact_eval(self.probe, self.contact, t, x)
    }

    /// `N − 1`: the motion keeps the state on the guard.
    fn degrees_of_freedom(&self) -> usize {
        N.saturating_sub(1).max(1)
    }
}

/// Puts a state in `contact` back on its guard: a Newton step along the gradient
/// (`x ← x − h ∇h/‖∇h‖²`) and, at second order, one along the impact direction onto
/// `dh/dt = 0` (`x ← x − d r / D_d r`). Always says the state moved.
pub(crate) fn onto_contact<Md, const N: usize, const S: usize>(
    probe: &mut Probe<'_, Md, N, S>,
    contact: Contact<Md::Mode>,
    t: f64,
    x: &mut State<N>,
) -> Result<bool, Fault>
where
    Md: Model<N, S>,
{
    let Contact {
        surface,
        mode,
        order,
        ..
    } = contact;
    let hv = probe.surface(&Motion::Constrained(contact), surface, t, x)?;
    *x = onto_guard(probe, surface, t, x, hv);
    if order == 2 {
        // Back onto `dh/dt = 0` along the impact direction: `x ← x − d r / D_d r`.
        let f = probe.field(mode, t, x)?;
        let r = probe.rate(mode, surface, t, x, &f)?;
        let c = contact_velocity(probe, contact, t, x, &f)?;
        let dx = c.d * (r / c.along_d);
        if dx.iter().all(|v| v.is_finite()) {
            *x -= dx;
        }
    }
    Ok(true)
}
