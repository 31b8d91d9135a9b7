//! Settling the state on the surfaces it starts (or lands) on: which side each is on, and the
//! motion the fields there give.

use super::log::CHAIN_WINDOW;
use super::regions::on_surface;
use super::Engine;
use crate::error::Fault;
use crate::model::{Model, State, Watch};
use crate::options::SlidingMethod;
use crate::sliding::motion_velocity;
use crate::stepper::Stepper;
use crate::trajectory::Termination;

impl<'a, Md, St, const N: usize, const S: usize> Engine<'a, Md, St, N, S>
where
    Md: Model<N, S>,
    St: Stepper<N>,
{
    /// Examines every surface the state sits on (after an event and at the start) and decides,
    /// with the current field, which side it is on or which event happens at once.
    ///
    /// A surface counts as "on" when the field would reach it within the event tolerance
    /// ([`on_surface`]).
    /// If the field is tangent to it, the side is the one before a watched crossing; if the
    /// field crosses it in a watched direction, that crossing happens now; otherwise the side
    /// is the one the field moves to. A sliding motion keeps the side of each surface it does
    /// not slide on while the state is within `surface_tol` of it (or in its zero band): there
    /// the sign of `h` is rounding or the projection's residue, and the side is the one the
    /// transition into the motion chose.
    pub(super) fn settle(&mut self) -> Result<(), Fault> {
        let first_event = self.events.len();
        let mut i = 0;
        let mut guard = 0;
        // The velocity at the current point, evaluated once per pass over the surfaces.
        let mut velocity: Option<State<N>> = None;
        while i < S && self.termination == Termination::Completed {
            let hv = self.surface_here(i)?;
            if self.motion.slides_on(i) {
                i += 1;
                continue;
            }
            let m = self.motion.base_mode();
            let f = match velocity {
                Some(f) => f,
                None => {
                    let f = if self.motion.is_sliding() {
                        motion_velocity(&mut self.probe, self.motion, self.t, &self.x)?
                    } else {
                        self.probe.field(m, self.t, &self.x)?
                    };
                    *velocity.insert(f)
                }
            };
            let r = self.probe.rate(m, i, self.t, &self.x, &f)?;
            let on = on_surface(hv, r, self.tol.on_surface(self.t), &self.x);
            let watch = self.watch(i);
            if !on || watch == Watch::Ignore || self.motion.is_sliding() {
                if self.motion.is_sliding()
                    && self.sides[i] != 0
                    && (on || hv.abs() <= self.opt.surface_tol)
                {
                    // On the surface the sign of `h` is rounding (or the projection's residue
                    // at a corner); the side is the one the transition chose.
                } else if !self.motion.is_sliding()
                    && self.sides[i] != 0
                    && hv * f64::from(self.sides[i]) < 0.0
                    && hv.abs() <= self.opt.surface_tol
                    && self.side_of_mode(m, i) == Some(self.sides[i])
                {
                    // A mode just entered (a corner left, a slide ended) within `surface_tol`
                    // of a region surface, behind it by the projection's residue: the side is
                    // the mode's own, which the transition chose. The first step finds the
                    // state moving into it, or a crossing at its start.
                } else if hv != 0.0 {
                    self.sides[i] = if hv > 0.0 { 1 } else { -1 };
                } else if self.sides[i] == 0 {
                    self.sides[i] = 1;
                }
                i += 1;
                continue;
            }
            if self.opt.sliding == SlidingMethod::Off {
                // The naive simulation decides at the end of the next step; exactly on the
                // surface, the state is before the crossing the field is heading for.
                self.sides[i] = if hv != 0.0 {
                    hv.signum() as i8
                } else {
                    match self.contact(m, i)? {
                        // Already past the surface in `d` (the crossing just handled), or not.
                        Some((d, _)) if self.sides[i] == d.sign() as i8 => self.sides[i],
                        Some((d, _)) => -d.sign() as i8,
                        None => self.tangent_side(m, i, watch, hv),
                    }
                };
                i += 1;
                continue;
            }
            // The direction the field moves h in: by its rate, or at a tangency by its
            // curvature (a contact of second order).
            let Some((d, order)) = self.contact(m, i)? else {
                self.sides[i] = self.tangent_side(m, i, watch, hv);
                i += 1;
                continue;
            };
            if !watch.admits(d) || self.sides[i] == d.sign() as i8 {
                // Not an event, or the state has already passed the surface in `d`.
                self.sides[i] = d.sign() as i8;
                if order == 1 && watch.admits(d.reverse()) {
                    self.bound_bounce(m, i, r)?;
                }
                i += 1;
                continue;
            }
            let before = (self.motion, self.x, self.events.len());
            self.sides[i] = -d.sign() as i8;
            if !self.repels(i, d, m)? {
                self.cross(i, d)?;
            }
            guard += 1;
            if guard > self.opt.max_events_per_instant {
                let n = self.events.len() - first_event;
                let n = if n == 0 { CHAIN_WINDOW } else { n };
                return Err(Fault::from(
                    self.event_limit(self.opt.max_events_per_instant, n),
                ));
            }
            // Anything changed: examine every surface again from the start.
            i = if (self.motion, self.x, self.events.len()) != before {
                velocity = None;
                0
            } else {
                i + 1
            };
        }
        Ok(())
    }
}
