//! The seed paper's Algorithm 1 as a sliding stepper.

use super::Engine;
use crate::error::Fault;
use crate::model::Model;
use crate::motion::Motion;
use crate::motion::{Contact, Intersection, Slide};
use crate::sliding::exit_values;
use crate::stepper::Stepper;

impl<'a, Md, St, const N: usize, const S: usize> Engine<'a, Md, St, N, S>
where
    Md: Model<N, S>,
    St: Stepper<N>,
{
    /// One step of the seed's Algorithm 1 along the sliding surface: forward-Euler predictions
    /// with both fields and `halvings` bisections of the segment between them for the surface;
    /// sliding ends when the predictions no longer straddle the surface, in favour of the mode
    /// whose prediction stays on its own side. After a jump (constrained sliding) the step is a
    /// forward-Euler step followed by the reset, for as long as the field presses into the
    /// guard.
    pub(super) fn seed_step(&mut self, step: f64, halvings: u32) -> Result<(), Fault> {
        let dt = step.min(self.t_end - self.t);
        let t1 = self.t + dt;
        let x0 = self.x;
        let next = match self.motion {
            Motion::Mode(_) => return Ok(()),
            Motion::Filippov(Slide {
                surface,
                alpha,
                beta,
                alpha_side,
            }) => {
                let s = alpha_side.sign();
                let fa = self.probe.field(alpha, self.t, &x0)?;
                let fb = self.probe.field(beta, self.t, &x0)?;
                let (pa, pb) = (x0 + fa * dt, x0 + fb * dt);
                let ha = self.surface(surface, t1, &pa)?;
                let hb = self.surface(surface, t1, &pb)?;
                if ha * s > 0.0 {
                    Err(0)
                } else if hb * s < 0.0 {
                    Err(1)
                } else {
                    // Bisect the segment [pa, pb]: h(pa) is on β's side, h(pb) on α's.
                    let (mut lo, mut hi) = (0.0, 1.0);
                    for _ in 0..halvings {
                        let mid = 0.5 * (lo + hi);
                        let hm = self.surface(surface, t1, &(pa + (pb - pa) * mid))?;
                        if hm * s > 0.0 {
                            hi = mid;
                        } else {
                            lo = mid;
                        }
                    }
                    Ok(pa + (pb - pa) * (0.5 * (lo + hi)))
                }
            }
            Motion::Intersection(Intersection {
                surfaces, count, ..
            }) => {
                // Not entered with this method (see `Engine::cross`).
                let reason = "the seed's algorithm slides on one surface at a time";
                return Err(Fault::from(
                    self.intersection_sliding(&surfaces[..usize::from(count)], reason),
                ));
            }
            Motion::Held(held) => {
                // Not entered with this method (see `Engine::cross`).
                let reason = "the seed's algorithm slides on one surface at a time";
                let surfaces: Vec<usize> = held.surfaces().collect();
                return Err(Fault::from(self.intersection_sliding(&surfaces, reason)));
            }
            Motion::Constrained(Contact {
                surface,
                mode,
                direction,
                ..
            }) => {
                // Flow-then-reset (the seed's step "inferring jumps"), while the field still
                // presses into the guard (the exit function of the engine, exact for contacts
                // of any order where a one-step prediction is not).
                let pressing = exit_values(&mut self.probe, self.motion, self.t, &x0)?[0];
                if pressing > 0.0 {
                    let f = self.probe.field(mode, self.t, &x0)?;
                    let p = x0 + f * dt;
                    Ok(self.probe.reset(mode, surface, direction, t1, &p)?)
                } else {
                    Err(0)
                }
            }
        };
        match next {
            Ok(x1) => {
                let t0 = self.t;
                self.emit_outputs(t1, |_, to| x0 + (x1 - x0) * ((to - t0) / dt));
                self.probe.stats.steps_accepted += 1;
                self.probe.stats.sliding_time += dt;
                self.t = t1;
                self.x = x1;
                self.record_step();
                // The algorithm has no dense output to locate crossings of other surfaces in a
                // sliding step: they take effect at its end.
                if self.cross_unlocated()? {
                    self.settle()?;
                }
                self.refresh()
            }
            Err(k) => {
                let _ = self.project(None)?;
                self.end_sliding(k)?;
                self.settle()?;
                self.refresh()
            }
        }
    }
}
