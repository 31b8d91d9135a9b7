//! One step of the run loop: the attempt with the motion's own stages
//! ([`crate::sliding::attempt`]), the step-size control, and the acceptance of the step up to
//! its earliest event.

use super::detect::{Found, StepEnd};
use super::{Engine, Watched};
use crate::error::{Error, Fault};
use crate::model::{Model, State};
use crate::motion::{Intersection, Motion};
use crate::options::{Method, SlidingMethod};
use crate::sliding::intersection::{fold_step, FOLD_EXIT};
use crate::sliding::{attempt, StageEnd};
use crate::stepper::control::Controller;
use crate::stepper::Stepper;
use crate::trajectory::Termination;

/// A step with an event is retried ending this fraction of the step past the event.
const RETRY_MARGIN: f64 = 1e-3;

/// What the driver does with a step once its events have been looked at.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Next {
    /// The step was taken (up to its earliest event, which was applied).
    Done,
    /// Retry the step with this fraction of its size, which ends just past its earliest event.
    Retry(f64),
    /// Reject the step: a watched function is not resolved by it ([`Found::Unresolved`]).
    Shrink,
}

impl<'a, Md, St, const N: usize, const S: usize> Engine<'a, Md, St, N, S>
where
    Md: Model<N, S>,
    St: Stepper<N>,
{
    /// The stepping loop of [`Self::run`], inlined into it so that the engine stays a local
    /// value the optimiser can keep in registers.
    #[inline(always)]
    pub(super) fn steps_to_end(&mut self) -> Result<(), Fault> {
        self.settle()?;
        self.refresh()?;
        self.record_step();
        let (t0, x0) = (self.t, self.x);
        self.emit_outputs(t0, |_, _| x0);
        let mut controller = Controller::new(self.stepper.order());
        let mut resume_h: Option<f64> = None;
        let mut h = match self.opt.method {
            Method::DormandPrince => match self.opt.h_init {
                Some(h) => h,
                None => self.initial_step()?,
            },
            Method::Euler { step } | Method::Rk4 { step } => step,
        };
        while self.t < self.t_end && self.termination == Termination::Completed {
            if self.probe.stats.steps_accepted >= self.opt.max_steps {
                return Err(Fault::from(Error::StepLimit {
                    limit: self.opt.max_steps,
                    at: self.here(),
                }));
            }
            if let (true, SlidingMethod::SeedBisection { step, halvings }) =
                (self.motion.is_sliding(), self.opt.sliding)
            {
                self.seed_step(step, halvings)?;
                continue;
            }
            let remaining = self.t_end - self.t;
            let mut h_try = h.min(self.opt.h_max).min(remaining).min(self.bounce);
            if remaining - h_try <= self.tol.end_snap(self.t_end) {
                h_try = remaining;
            }
            let h_min = self.opt.smallest_step(self.t);
            if h_try < h_min && h_try < remaining {
                return Err(Fault::from(Error::StepSizeUnderflow {
                    h: h_try,
                    at: self.here(),
                }));
            }
            let (t, x, f) = (self.t, self.x, self.f);
            let motion = self.motion;
            let fold0 = self.exits[FOLD_EXIT];
            let (x1, end, error) = attempt(
                &mut self.stepper,
                &mut self.probe,
                motion,
                (t, &x, &f),
                h_try,
            )?;
            if self.stepper.adaptive() {
                if error.is_nan() || error > 1.0 {
                    self.probe.stats.steps_rejected += 1;
                    h = h_try * controller.reject(error);
                    if h < h_min {
                        return Err(Fault::from(Error::StepSizeUnderflow { h, at: self.here() }));
                    }
                    continue;
                }
                h = h_try * controller.accept(error);
            }
            let t1 = if h_try == remaining {
                self.t_end
            } else {
                t + h_try
            };
            self.bounce = f64::INFINITY;
            match self.advance(t1, h_try, x1, end)? {
                Next::Done => {}
                Next::Retry(fraction) => {
                    // Retry shortened to just past the event; the proposal for the step after
                    // it is the one this (full) step earned.
                    self.retrying = true;
                    resume_h = Some(h);
                    h = h_try * fraction;
                    continue;
                }
                Next::Shrink => {
                    // A watched function is not resolved by the step: halve it.
                    self.probe.stats.steps_rejected += 1;
                    h = 0.5 * h_try;
                    controller.reject(f64::INFINITY);
                    continue;
                }
            }
            self.retrying = false;
            if let Some(resume) = resume_h.take() {
                h = resume;
            }
            if let Motion::Intersection(Intersection { count: 2, .. }) = motion {
                h = self.towards_fold(h, motion, t, fold0);
            }
        }
        Ok(())
    }

    /// The step proposal `h` after a step from `t` on a two-surface intersection `before`
    /// (scaled discriminant `d0` at its start), bounded by [`fold_step`] while the motion goes
    /// on: towards a fold of the weights, steps stay where the velocity is smooth.
    #[inline(never)]
    fn towards_fold(&self, h: f64, before: Motion<Md::Mode>, t: f64, d0: f64) -> f64 {
        let floor = self.tol.fold_floor(self.t);
        let (d1, dt) = (self.exits[FOLD_EXIT], self.t - t);
        match fold_step(d0, d1, dt, floor) {
            Some(limit) if before == self.motion => h.min(limit),
            _ => h,
        }
    }

    /// Handles an accepted step from `t` to `t1` with end state `x1`: finds the earliest event,
    /// cuts the step there and applies it, or moves to the end of the step.
    fn advance(
        &mut self,
        t1: f64,
        h: f64,
        x1: State<N>,
        end: Option<(State<N>, Option<StageEnd<N>>)>,
    ) -> Result<Next, Fault> {
        let (end, earliest) = match self.search(t1, h, &x1, end)? {
            Found::Unresolved => return Ok(Next::Shrink),
            Found::Searched { end, earliest } => (end, earliest),
        };
        let StepEnd {
            f1,
            point,
            h1,
            r1,
            e1,
        } = end;
        // An event inside an adaptive step is located on the dense output, which is a
        // 4th-order interpolant whose error peaks mid-step. Retry the step once, shortened to
        // end just past the event, where the interpolant meets the 5th-order solution: the
        // event is then located (and the state there taken) to the accuracy of the step.
        if let Some((theta, _, _)) = earliest {
            if !self.retrying
                && self.stepper.adaptive()
                && theta < 1.0 - 2.0 * RETRY_MARGIN
                && theta * h > self.tol.retry(self.t)
            {
                return Ok(Next::Retry(theta + RETRY_MARGIN));
            }
        }
        match earliest {
            None => {
                let t0 = self.t;
                self.emit_outputs(t1, |st, to| st.interpolate((to - t0) / h));
                self.probe.stats.steps_accepted += 1;
                if self.motion.is_sliding() {
                    self.probe.stats.sliding_time += t1 - self.t;
                }
                self.t = t1;
                self.x = x1;
                let known = match (point, self.sliding_surface()) {
                    (Some(StageEnd::Filippov(p)), Some(i)) => Some((h1[i], p)),
                    _ => None,
                };
                if self.project(known)? {
                    self.refresh()?;
                } else {
                    self.f = f1;
                    self.hs = h1;
                    self.rates = r1;
                    self.exits = e1;
                    for (side, &hv) in self.sides.iter_mut().zip(&h1) {
                        if hv != 0.0 {
                            *side = if hv > 0.0 { 1 } else { -1 };
                        }
                    }
                }
                self.record_step();
            }
            Some((theta, w, dir)) => {
                let te = if theta >= 1.0 { t1 } else { self.t + theta * h };
                let xe = if theta >= 1.0 {
                    x1
                } else {
                    self.stepper.interpolate(theta)
                };
                let t0 = self.t;
                self.emit_outputs(te, |st, to| st.interpolate((to - t0) / h));
                self.probe.stats.steps_accepted += 1;
                if self.motion.is_sliding() {
                    self.probe.stats.sliding_time += te - self.t;
                }
                self.t = te;
                self.x = xe;
                // The dense output at the event is as far off a sliding surface as the step
                // end would be: the recorded point is projected like every step end.
                let _ = self.project(None)?;
                // The other surfaces keep their sides: one crossed at this very instant is
                // found on the surface, and fired, by `settle`.
                self.record_step();
                match w {
                    Watched::Surface(i) => self.cross(i, dir)?,
                    Watched::Exit(k) => self.end_sliding(k)?,
                }
                if !self.opt.locate_events {
                    // The naive simulation applies every crossing of the step at its end (with
                    // located events the others come at their own times).
                    self.cross_unlocated()?;
                }
                self.settle()?;
                self.refresh()?;
                self.record_step();
            }
        }
        Ok(Next::Done)
    }
}
