//! The sliding motions: each motion's velocity, the exit functions that end it, and the
//! stages a step evaluates, for Filippov sliding on one surface ([`filippov`]), on an
//! intersection of surfaces ([`intersection`]), on the intersection of any number of switches
//! ([`held`]), and a contact along a guard after impacts
//! ([`constrained`]). The functions here dispatch on the [`Motion`] to those modules: the
//! velocity ([`motion_eval`]), the exit functions ([`exit_values`]) and the projection back
//! onto the surfaces ([`project`]) and a step's attempt ([`attempt`]), whose stages are each
//! module's `Rhs`, one stepper instance per kind of motion.

pub(crate) mod constrained;
pub(crate) mod filippov;
pub(crate) mod held;
pub(crate) mod intersection;

use self::constrained::{contact_eval, contact_exits, onto_contact, ConstrainedStage};
use self::filippov::{filippov_eval, filippov_exits, onto_slide, FilippovEnd, FilippovStage};
use self::held::{held_eval, project_held, HeldStage};
use self::intersection::{intersection_eval, onto_intersection, IntersectionStage};
use crate::error::Fault;
use crate::eval::Probe;
use crate::geometry::rate_change;
use crate::model::{Model, State};
use crate::motion::{Contact, Held, Intersection, Slide};
use crate::motion::{Exits, Motion, MAX_SURFACES};
use crate::stepper::{Attempt, Stepper};

/// What the driver keeps of the last evaluation of a sliding velocity in a step, so that the
/// exit values (and, for one surface, the projection) at the end of the step need no new one.
#[derive(Clone, Copy, Debug)]
pub(crate) enum StageEnd<const N: usize> {
    /// Filippov sliding on one surface.
    Filippov(FilippovEnd<N>),
    /// Sliding on an intersection: its exit values.
    Intersection(Exits),
    /// Sliding on held switches: its exit values.
    Held(Exits),
    /// A contact: its exit values.
    Contact(Exits),
}

/// The velocity of any motion at `(t, x)`, with the Filippov point it was built from (for
/// Filippov sliding), so that exit values and projection can reuse it.
pub(crate) fn motion_eval<Md, const N: usize, const S: usize>(
    probe: &mut Probe<'_, Md, N, S>,
    motion: Motion<Md::Mode>,
    t: f64,
    x: &State<N>,
) -> Result<(State<N>, Option<StageEnd<N>>), Fault>
where
    Md: Model<N, S>,
{
    match motion {
        Motion::Mode(m) => Ok((probe.field(m, t, x)?, None)),
        Motion::Filippov(slide) => {
            let (v, end) = filippov_eval(probe, slide, t, x)?;
            Ok((v, Some(StageEnd::Filippov(end))))
        }
        Motion::Intersection(on) => {
            let (v, exits) = intersection_eval(probe, &on, t, x)?;
            Ok((v, Some(StageEnd::Intersection(exits))))
        }
        Motion::Held(held) => {
            let (v, exits) = held_eval(probe, held, t, x)?;
            Ok((v, Some(StageEnd::Held(exits))))
        }
        Motion::Constrained(contact) => {
            let (v, exits) = contact_eval(probe, contact, t, x)?;
            Ok((v, Some(StageEnd::Contact(exits))))
        }
    }
}

/// The velocity of any motion at `(t, x)`.
pub(crate) fn motion_velocity<Md, const N: usize, const S: usize>(
    probe: &mut Probe<'_, Md, N, S>,
    motion: Motion<Md::Mode>,
    t: f64,
    x: &State<N>,
) -> Result<State<N>, Fault>
where
    Md: Model<N, S>,
{
    Ok(motion_eval(probe, motion, t, x)?.0)
}

/// Exit values of `motion` from `point`, the end of a stage evaluated for that motion, when it
/// holds them (Filippov sliding, an intersection, a contact). Plain values rather than a
/// `Result`: on the step loop's path they stay in registers.
#[inline]
pub(crate) fn known_exits<M, const N: usize>(
    motion: Motion<M>,
    point: Option<&StageEnd<N>>,
) -> Option<Exits> {
    match (motion, point) {
        (Motion::Filippov(Slide { alpha_side, .. }), Some(StageEnd::Filippov(p))) => {
            Some(filippov_exits(alpha_side, p))
        }
        (Motion::Intersection(Intersection { .. }), Some(StageEnd::Intersection(e)))
        | (Motion::Held(_), Some(StageEnd::Held(e)))
        | (Motion::Constrained(Contact { .. }), Some(StageEnd::Contact(e))) => Some(*e),
        _ => None,
    }
}

/// Exit values of `motion` at `(t, x)`, from `point` when it was evaluated there.
pub(crate) fn exits_at<Md, const N: usize, const S: usize>(
    probe: &mut Probe<'_, Md, N, S>,
    motion: Motion<Md::Mode>,
    t: f64,
    x: &State<N>,
    point: Option<&StageEnd<N>>,
) -> Result<Exits, Fault>
where
    Md: Model<N, S>,
{
    match known_exits(motion, point) {
        Some(e) => Ok(e),
        None => exit_values(probe, motion, t, x),
    }
}

/// Exit functions of a sliding motion: each stays positive while the motion lasts (unused
/// ones are `+∞`). Filippov: `[−s fαn, s fβn]` (α, β press into the surface), `s` the sign of
/// `h` on α's side. On an intersection: `[λ₀, 1 − λ₀, λ₁, 1 − λ₁]` (see [`intersection`]).
/// On held switches: `[minᵢ (1 − |uᵢ|)]` (see [`held`]).
/// Constrained: `[d · dh/dt|f]` for a first-order contact, `[d · d²h/dt²|f]` for a
/// second-order one ([`rate_change`]; the field presses into the guard in its direction `d`).
pub(crate) fn exit_values<Md, const N: usize, const S: usize>(
    probe: &mut Probe<'_, Md, N, S>,
    motion: Motion<Md::Mode>,
    t: f64,
    x: &State<N>,
) -> Result<Exits, Fault>
where
    Md: Model<N, S>,
{
    match motion {
        Motion::Mode(_) => Ok([f64::INFINITY; 2 * MAX_SURFACES]),
        Motion::Intersection(on) => Ok(intersection_eval(probe, &on, t, x)?.1),
        Motion::Held(held) => Ok(held_eval(probe, held, t, x)?.1),
        Motion::Filippov(slide) => {
            let (_, end) = filippov_eval(probe, slide, t, x)?;
            Ok(filippov_exits(slide.alpha_side, &end))
        }
        Motion::Constrained(Contact {
            surface,
            mode,
            direction,
            order,
        }) => {
            let f = probe.field(mode, t, x)?;
            let r = if order == 2 {
                rate_change(probe, mode, surface, t, x, &f)?
            } else {
                probe.rate(mode, surface, t, x, &f)?
            };
            Ok(contact_exits(direction, r))
        }
    }
}

/// Projects a state of `motion` at time `t` back onto the surfaces it moves on, and says
/// whether it moved: Filippov sliding by Newton along `fα − fβ` ([`onto_slide`], with
/// `known`, the surface value and Filippov point already evaluated at `x`, when given), an
/// intersection by the orthogonal Newton step ([`onto_intersection`]), held switches along
/// their gains ([`project_held`]), a contact onto its guard ([`onto_contact`]). `scale` is
/// `(atol, rtol)`, the tolerance against which a correction is too small to take.
#[inline(always)]
pub(crate) fn project<Md, const N: usize, const S: usize>(
    probe: &mut Probe<'_, Md, N, S>,
    motion: Motion<Md::Mode>,
    t: f64,
    x: &mut State<N>,
    scale: (f64, f64),
    known: Option<(f64, FilippovEnd<N>)>,
) -> Result<bool, Fault>
where
    Md: Model<N, S>,
{
    match motion {
        Motion::Mode(_) => Ok(false),
        Motion::Filippov(slide) => onto_slide(probe, slide, t, x, scale, known),
        Motion::Intersection(on) => onto_intersection(probe, on, t, x, scale),
        Motion::Held(held) => project_held(probe, held, t, x, scale),
        Motion::Constrained(contact) => onto_contact(probe, contact, t, x),
    }
}

/// What a step's attempt returns: the end state, the last stage's velocity (the end point's,
/// for Dormand–Prince and RK4) with what the end of the step needs of a sliding motion, and
/// the error estimate.
pub(crate) type Attempted<const N: usize> =
    (State<N>, Option<(State<N>, Option<StageEnd<N>>)>, f64);

/// A step of `motion` from `(t, x)`, velocity `f` there, of size `h`. One stepper instance per
/// kind of motion, so that each stage runs the motion's own code (inlined into the stepper)
/// without dispatching on the motion at every stage.
#[inline(always)]
pub(crate) fn attempt<Md, St, const N: usize, const S: usize>(
    stepper: &mut St,
    probe: &mut Probe<'_, Md, N, S>,
    motion: Motion<Md::Mode>,
    (t, x, f): (f64, &State<N>, &State<N>),
    h: f64,
) -> Result<Attempted<N>, Fault>
where
    Md: Model<N, S>,
    St: Stepper<N>,
{
    let model = probe.model;
    Ok(match motion {
        Motion::Mode(m) => {
            let mut stage = |tt, xx: &State<N>| probe.field(m, tt, xx);
            let a = stepper.attempt(&mut stage, t, x, f, h)?;
            (a.x, a.f.map(|(f, ())| (f, None)), a.error)
        }
        Motion::Filippov(slide) => {
            let mut stage = FilippovStage { slide, probe };
            let a = stepper.attempt(&mut stage, t, x, f, h)?;
            let end = match a.f {
                Some((f, p)) => {
                    if let Some(e) = p.na_error(model, slide.surface, &motion, t + h, &a.x) {
                        return Err(Fault::from(e));
                    }
                    Some((f, Some(StageEnd::Filippov(p))))
                }
                None => None,
            };
            (a.x, end, a.error)
        }
        Motion::Intersection(on) => {
            let mut stage = IntersectionStage { probe, on };
            let a = stepper.attempt(&mut stage, t, x, f, h)?;
            let end = a.f.map(|(f, e)| (f, Some(StageEnd::Intersection(e))));
            (a.x, end, a.error)
        }
        Motion::Held(held) => {
            let a = attempt_held(stepper, probe, held, (t, x, f), h)?;
            let end = a.f.map(|(f, e)| (f, Some(StageEnd::Held(e))));
            (a.x, end, a.error)
        }
        Motion::Constrained(contact) => {
            let mut stage = ConstrainedStage { probe, contact };
            let a = stepper.attempt(&mut stage, t, x, f, h)?;
            let end = a.f.map(|(f, e)| (f, Some(StageEnd::Contact(e))));
            (a.x, end, a.error)
        }
    })
}

/// A step of sliding on held switches: out of line, so that a model without switches (all the
/// others) does not carry its stepper's instance inside the step loop.
#[inline(never)]
fn attempt_held<Md, St, const N: usize, const S: usize>(
    stepper: &mut St,
    probe: &mut Probe<'_, Md, N, S>,
    held: Held<Md::Mode>,
    (t, x, f): (f64, &State<N>, &State<N>),
    h: f64,
) -> Result<Attempt<N, Exits>, Fault>
where
    Md: Model<N, S>,
    St: Stepper<N>,
{
    stepper.attempt(&mut HeldStage { probe, held }, t, x, f, h)
}
