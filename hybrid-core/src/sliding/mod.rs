//! The sliding motions: each motion's velocity, the exit functions that end it, and the
//! stages a step evaluates, for Filippov sliding on one surface ([`filippov`]), on an
//! intersection of surfaces ([`intersection`]), on the intersection of any number of switches
//! ([`held`]), and a contact along a guard after impacts
//! ([`constrained`]). The functions here dispatch on the [`Motion`] to those modules.

pub(crate) mod constrained;
pub(crate) mod filippov;
pub(crate) mod held;
pub(crate) mod intersection;

use self::constrained::{contact_eval, contact_exits};
use self::filippov::{filippov_eval, filippov_exits, FilippovEnd};
use self::held::held_eval;
use self::intersection::intersection_eval;
use crate::error::Fault;
use crate::eval::Probe;
use crate::geometry::rate_change;
use crate::model::{Model, State};
use crate::motion::{Contact, Intersection, Slide};
use crate::motion::{Exits, Motion, MAX_SURFACES};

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
        Motion::Filippov(Slide {
            surface,
            alpha,
            beta,
            alpha_side,
        }) => {
            let (v, end) = filippov_eval(probe, surface, alpha, beta, alpha_side, t, x)?;
            Ok((v, Some(StageEnd::Filippov(end))))
        }
        Motion::Intersection(Intersection {
            surfaces,
            count,
            modes,
            branch,
            ..
        }) => {
            let (v, exits) =
                intersection_eval(probe, &surfaces, count, &modes, u8::from(branch), t, x)?;
            Ok((v, Some(StageEnd::Intersection(exits))))
        }
        Motion::Held(held) => {
            let (v, exits) = held_eval(probe, held, t, x)?;
            Ok((v, Some(StageEnd::Held(exits))))
        }
        Motion::Constrained(Contact {
            surface,
            mode,
            direction,
            order,
        }) => {
            let (v, exits) = contact_eval(probe, surface, mode, direction, order, t, x)?;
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
        Motion::Intersection(Intersection {
            surfaces,
            count,
            modes,
            branch,
            ..
        }) => Ok(intersection_eval(probe, &surfaces, count, &modes, u8::from(branch), t, x)?.1),
        Motion::Held(held) => Ok(held_eval(probe, held, t, x)?.1),
        Motion::Filippov(Slide {
            surface,
            alpha,
            beta,
            alpha_side,
        }) => {
            let (_, end) = filippov_eval(probe, surface, alpha, beta, alpha_side, t, x)?;
            Ok(filippov_exits(alpha_side, &end))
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
