//! Sliding on the intersection of any number of switches: which switches hold at an instant
//! where one is reached or left (the active-set decision of [`crate::sliding::held`]), and
//! the events it logs.

use super::Engine;
use crate::error::{Error, Fault};
use crate::event::EventKind;
use crate::model::Side;
use crate::model::{Direction, Model, Transition, Watch};
use crate::motion::{Held, Motion, MAX_HELD};
use crate::sliding::held::{affine, decide, gains, held_point, split, Hold};
use crate::stepper::Stepper;

/// How near its bound a control `uᵢ` must be at a located exit for switch `i` to be left there
/// (the located point is just past the exit; a second control within this of its bound leaves
/// at the same instant).
const EXIT_BAND: f64 = 1e-9;

impl<'a, Md, St, const N: usize, const S: usize> Engine<'a, Md, St, N, S>
where
    Md: Model<N, S>,
    St: Stepper<N>,
{
    /// The switches a crossing of switch `i` decides on: those the motion slides on, `i`, and
    /// every other switch the state is on too (within `surface_tol`) that the mode watches
    /// both ways. `None` when `i`, or a surface the motion slides on, is not a switch.
    pub(super) fn switch_candidates(&mut self, i: usize) -> Result<Option<Vec<usize>>, Fault> {
        let m = self.motion.base_mode();
        let model = self.probe.model;
        if model.switch_side(m, i).is_none() {
            return Ok(None);
        }
        let mut set = Vec::new();
        for s in 0..S {
            let on = if self.motion.slides_on(s) {
                if model.switch_side(m, s).is_none() {
                    return Ok(None);
                }
                true
            } else {
                s == i
                    || (model.switch_side(m, s).is_some()
                        && model.watch(m, s) == Watch::Either
                        && self.surface_here(s)?.abs() <= self.opt.surface_tol)
            };
            if on {
                set.push(s);
            }
        }
        Ok(Some(set))
    }

    /// Whether the current mode's field is affine in the signs of all its switches at the
    /// current point ([`affine`]): the condition for the equivalent control to decide between
    /// two or three of them, so that a switch reached later cannot break it. `false` also
    /// where the model does not evaluate its fields with given signs.
    pub(super) fn affine_in_signs(&mut self) -> Result<bool, Fault> {
        let (m, t, x) = (self.motion.base_mode(), self.t, self.x);
        let model = self.probe.model;
        let all: Vec<usize> = (0..S)
            .filter(|&s| model.switch_side(m, s).is_some())
            .collect();
        let check = split(&mut self.probe, m, &all, t, &x)
            .and_then(|(f0, g)| affine(&mut self.probe, m, (&all, &f0, &g), t, &x));
        match check {
            Err(f) if matches!(f.error(), Error::IntersectionSliding { .. }) => Ok(false),
            check => check,
        }
    }

    /// Sliding on the switches of `held`, the state reaches region surface `i` moving in `d`,
    /// across which is mode `next`. Where the same switches hold in `next` (their controls
    /// inside the box) and its held motion moves on in `d`, the motion becomes that one,
    /// logged as a crossing of `i`; where they hold but that motion presses back into `i`,
    /// the state would slide on `i` and the switches at once, which the engine does not
    /// represent: [`crate::Error::IntersectionSliding`]. Returns whether it crossed (`false`:
    /// the switches do not all hold in `next`, to be let go and decided again there).
    pub(super) fn held_crosses(
        &mut self,
        held: Held<Md::Mode>,
        next: Md::Mode,
        i: usize,
        d: Direction,
    ) -> Result<bool, Fault> {
        if next == held.mode() {
            self.sides[i] = d.sign() as i8;
            return Ok(true);
        }
        let model = self.probe.model;
        // The held switches are on their positive sides in a held motion's mode.
        if held
            .surfaces()
            .any(|s| model.switch_side(next, s) != Some(Side::Positive))
        {
            return Ok(false);
        }
        let beyond = Held::new(next, held.surfaces());
        let (t, x) = (self.t, self.x);
        // A factorisation kept from `held.mode` is another mode's: start afresh, and leave
        // none of `next`'s behind where the motion does not become it.
        self.probe.held = None;
        let (v, exit) = match held_point(&mut self.probe, beyond, t, &x) {
            Ok(point) => point,
            Err(f) if matches!(f.error(), Error::IntersectionSliding { .. }) => {
                self.probe.held = None;
                return Ok(false);
            }
            Err(f) => return Err(f),
        };
        // Tangent beyond it (a rate of zero) counts as going on, as for a region switch.
        let across = self.probe.rate(next, i, t, &x, &v)? * d.sign() >= 0.0;
        if exit <= 0.0 || !across {
            self.probe.held = None;
            if exit > 0.0 {
                let reason = "sliding on switches reaches a region surface between declared \
                              modes, and the held motion beyond it presses back into it";
                return Err(self.on_held_and_region(held, i, reason));
            }
            return Ok(false);
        }
        let before = self.motion;
        self.motion = Motion::Held(beyond);
        self.sides[i] = d.sign() as i8;
        self.log(i, EventKind::Crossing, before)?;
        Ok(true)
    }

    /// [`Error::IntersectionSliding`] for `reason` on the switches of `held` and region
    /// surface `i` together.
    #[cold]
    pub(super) fn on_held_and_region(
        &self,
        held: Held<Md::Mode>,
        i: usize,
        reason: &'static str,
    ) -> Fault {
        let mut surfaces: Vec<usize> = held.surfaces().chain([i]).collect();
        surfaces.sort_unstable();
        Fault::from(self.intersection_sliding(&surfaces, reason))
    }

    /// `m` with switch `i` on `side`: by the crossing of `i` towards that side, which the
    /// contract of [`Model::switch_side`] makes the switch to that mode.
    fn with_switch_side(&self, m: Md::Mode, i: usize, side: Side) -> Result<Md::Mode, Fault> {
        let model = self.probe.model;
        if model.switch_side(m, i) == Some(side) {
            return Ok(m);
        }
        let d = match side {
            Side::Positive => Direction::Rising,
            Side::Negative => Direction::Falling,
        };
        match model.transition(m, i, d, self.t, &self.x) {
            Transition::Switch(n) if model.switch_side(n, i) == Some(side) => Ok(n),
            _ => {
                let reason = "crossing a switch does not switch to the mode with its side \
                              flipped (the contract of `Model::switch_side`)";
                Err(Fault::from(self.intersection_sliding(&[i], reason)))
            }
        }
    }

    /// Decides which of the switches `candidates` hold at the current point, after the
    /// switches `leaving` have been left to their sides, and moves on with the motion that
    /// follows: sliding on the held ones ([`Motion::Held`]) or the mode with every side set.
    /// `cause` is the switch whose crossing (or exit) asked. Logs one event per switch whose
    /// motion changed, at the same instant: slides that ended, then crossings, then slides
    /// that began (each in surface order); the first names the motion before, every one the
    /// motion after, and only the first counts towards `max_events_per_instant`.
    pub(super) fn decide_switches(
        &mut self,
        candidates: &[usize],
        leaving: &[(usize, Side)],
        cause: usize,
    ) -> Result<(), Fault> {
        let before = self.motion;
        // The motion changes: a kept factorisation of another point's gains would only be a
        // worse preconditioner (and the projection uses it unchecked).
        self.probe.held = None;
        let mut all: Vec<usize> = candidates
            .iter()
            .copied()
            .chain(leaving.iter().map(|l| l.0))
            .collect();
        all.sort_unstable();
        let old: Vec<(usize, i8)> = all.iter().map(|&s| (s, self.sides[s])).collect();
        if all.iter().any(|&s| s >= MAX_HELD) {
            let reason = "a switch of index MAX_HELD or beyond is reached";
            return Err(Fault::from(self.intersection_sliding(&all, reason)));
        }
        let mut mode = before.base_mode();
        for &(i, side) in leaving {
            mode = self.with_switch_side(mode, i, side)?;
            self.sides[i] = side.as_i8();
        }
        let (t, x) = (self.t, self.x);
        let set = if candidates.is_empty() {
            Vec::new()
        } else {
            let g = gains(&mut self.probe, mode, candidates, t, &x)?;
            if !affine(&mut self.probe, mode, (candidates, &g.f0, &g.g), t, &x)? {
                let reason = "the fields are not affine in the signs of the switches reached, \
                              and the engine decides between many switches only for fields \
                              that are";
                return Err(Fault::from(self.intersection_sliding(candidates, reason)));
            }
            // The search starts from the motion before: the switches slid on held, the one
            // reached held, the others on their sides.
            let start: Vec<Hold> = candidates
                .iter()
                .map(|&s| match self.sides[s] {
                    _ if before.slides_on(s) || s == cause => Hold::Held,
                    v if v < 0 => Hold::Negative,
                    v if v > 0 => Hold::Positive,
                    _ => Hold::Held,
                })
                .collect();
            match decide(&g.m, &g.q, &start) {
                Ok(set) => set,
                Err(reason) => {
                    return Err(Fault::from(self.intersection_sliding(candidates, reason)))
                }
            }
        };
        let mut held = Vec::new();
        for (&s, h) in candidates.iter().zip(&set) {
            match h {
                Hold::Held => {
                    // A held switch's side means nothing; the mode keeps it positive.
                    mode = self.with_switch_side(mode, s, Side::Positive)?;
                    held.push(s);
                    if self.sides[s] == 0 {
                        self.sides[s] = 1;
                    }
                }
                Hold::Negative | Hold::Positive => {
                    let side = if *h == Hold::Negative {
                        Side::Negative
                    } else {
                        Side::Positive
                    };
                    mode = self.with_switch_side(mode, s, side)?;
                    self.sides[s] = side.as_i8();
                }
            }
        }
        self.motion = if held.is_empty() {
            Motion::Mode(mode)
        } else {
            Motion::Held(Held::new(mode, held))
        };
        let _ = self.project(None)?;
        self.log_changes(before, &old, false)
    }

    /// Ends sliding on held switches at a located exit: every switch whose control is at its
    /// bound (within [`EXIT_BAND`]; at least the one nearest to it) is left to the side of its
    /// sign, and the others are decided again ([`Self::decide_switches`]).
    pub(super) fn leave_switches(&mut self, held: Held<Md::Mode>) -> Result<(), Fault> {
        let surfaces: Vec<usize> = held.surfaces().collect();
        let (t, x) = (self.t, self.x);
        let g = gains(&mut self.probe, held.mode(), &surfaces, t, &x)?;
        let Some(u) = g.control() else {
            let reason = "the switches' gains on the intersection are singular: no control \
                          keeps the state on all of them";
            return Err(Fault::from(self.intersection_sliding(&surfaces, reason)));
        };
        let nearest = u
            .iter()
            .map(|u| 1.0 - u.abs())
            .fold(f64::INFINITY, f64::min);
        let mut leaving = Vec::new();
        let mut staying = Vec::new();
        for (&s, &ui) in surfaces.iter().zip(u.iter()) {
            if 1.0 - ui.abs() <= nearest.max(0.0) + EXIT_BAND {
                let side = if ui > 0.0 {
                    Side::Positive
                } else {
                    Side::Negative
                };
                leaving.push((s, side));
            } else {
                staying.push(s);
            }
        }
        let cause = leaving[0].0;
        self.decide_switches(&staying, &leaving, cause)
    }
}
