//! One step of the run loop: the attempt with the motion's own stages, the step-size control,
//! the acceptance of the step up to its earliest event, and the projection of a sliding state
//! back onto its surfaces.

use super::detect::{Found, StepEnd};
use super::{Engine, Watched};
use crate::error::{Error, Fault};
use crate::eval::Probe;
use crate::geometry::{gradient, onto_guard};
use crate::model::{Model, State};
use crate::motion::MAX_SURFACES;
use crate::motion::{Contact, Intersection, Slide};
use crate::motion::{Exits, Held, Motion};
use crate::options::{Method, SlidingMethod};
use crate::sliding::constrained::contact_velocity;
use crate::sliding::constrained::ConstrainedStage;
use crate::sliding::filippov::FilippovStage;
use crate::sliding::filippov::{filippov_eval, FilippovEnd};
use crate::sliding::held::{onto_held, HeldStage};
use crate::sliding::intersection::onto_surfaces;
use crate::sliding::intersection::{fold_step, IntersectionStage, FOLD_EXIT};
use crate::sliding::StageEnd;
use crate::stepper::control::Controller;
use crate::stepper::scaled_norm;
use crate::stepper::{Attempt, Stepper};
use crate::trajectory::Termination;
use nalgebra::DVector;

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
            let model = self.probe.model;
            let motion = self.motion;
            let fold0 = self.exits[FOLD_EXIT];
            let probe = &mut self.probe;
            self.dense_cache = None;
            // One stepper instance per kind of motion, so that each stage runs the motion's own
            // code (inlined into the stepper) without dispatching on the motion. The last
            // stage's evaluation (Dormand–Prince's last stage, RK4's f₁ are the end point's)
            // comes back with what the end of the step needs of a sliding motion.
            let (x1, end, error) = match motion {
                Motion::Mode(m) => {
                    let mut stage = |tt, xx: &State<N>| probe.field(m, tt, xx);
                    let a = self.stepper.attempt(&mut stage, t, &x, &f, h_try)?;
                    (a.x, a.f.map(|(f, ())| (f, None)), a.error)
                }
                Motion::Filippov(Slide {
                    surface,
                    alpha,
                    beta,
                    alpha_side,
                }) => {
                    let mut stage = FilippovStage {
                        surface,
                        alpha,
                        beta,
                        alpha_side,
                        probe,
                    };
                    let a = self.stepper.attempt(&mut stage, t, &x, &f, h_try)?;
                    let end = match a.f {
                        Some((f, p)) => {
                            if let Some(e) = p.na_error(model, surface, &motion, t + h_try, &a.x) {
                                return Err(Fault::from(e));
                            }
                            Some((f, Some(StageEnd::Filippov(p))))
                        }
                        None => None,
                    };
                    (a.x, end, a.error)
                }
                Motion::Intersection(Intersection {
                    surfaces,
                    count,
                    modes,
                    branch,
                    ..
                }) => {
                    let mut stage = IntersectionStage {
                        surfaces,
                        count,
                        modes,
                        branch: u8::from(branch),
                        probe,
                    };
                    let a = self.stepper.attempt(&mut stage, t, &x, &f, h_try)?;
                    let end = a.f.map(|(f, e)| (f, Some(StageEnd::Intersection(e))));
                    (a.x, end, a.error)
                }
                Motion::Held(held) => {
                    let a = attempt_held(&mut self.stepper, probe, held, (t, &x, &f), h_try)?;
                    let end = a.f.map(|(f, e)| (f, Some(StageEnd::Held(e))));
                    (a.x, end, a.error)
                }
                Motion::Constrained(Contact {
                    surface,
                    mode,
                    direction,
                    order,
                }) => {
                    let mut stage = ConstrainedStage {
                        probe,
                        surface,
                        mode,
                        direction,
                        order,
                    };
                    let a = self.stepper.attempt(&mut stage, t, &x, &f, h_try)?;
                    let end = a.f.map(|(f, e)| (f, Some(StageEnd::Contact(e))));
                    (a.x, end, a.error)
                }
            };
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

    /// [`Self::project`] on held switches: Newton along the gains ([`onto_held`]); out of
    /// line, off the path of the other motions.
    #[inline(never)]
    fn project_held(&mut self, held: Held<Md::Mode>) -> Result<bool, Fault> {
        // Newton along the gains ([`onto_held`]).
        let surfaces: Vec<usize> = held.surfaces().collect();
        let mut moved = false;
        for _ in 0..2 {
            let mut h = DVector::zeros(surfaces.len());
            for (hj, &s) in h.iter_mut().zip(&surfaces) {
                *hj = self.surface_here(s)?;
            }
            if h.iter().all(|&v| v == 0.0) {
                break;
            }
            let Some(dx) = onto_held(&mut self.probe, held, self.t, &self.x, &h)? else {
                break;
            };
            let (atol, rtol) = (self.opt.atol, self.opt.rtol);
            if !dx.iter().all(|v| v.is_finite())
                || scaled_norm(&dx, &self.x, &self.x, atol, rtol, N) <= 1e-3
            {
                break;
            }
            self.x += dx;
            moved = true;
        }
        Ok(moved)
    }

    /// Projects a sliding state back onto its surface and says whether the state moved: for
    /// Filippov sliding Newton steps along `fα − fβ` (`x ← x − h (fα − fβ)/(fαn − fβn)`),
    /// skipped while that correction is below a thousandth of the tolerance (scaled norm; the
    /// state then keeps its velocity, first-same-as-last); on an intersection the orthogonal
    /// Newton step onto all its surfaces ([`onto_surfaces`], skipped likewise); for a contact
    /// a Newton step along the gradient (`x ← x − h ∇h/‖∇h‖²`) and, at second order, one
    /// along the impact direction onto `dh/dt = 0` (`x ← x − d r / D_d r`).
    ///
    /// `known`, when given, is the surface value and the Filippov point already evaluated at the
    /// current state. The Newton step converges quadratically, so a second one is taken only if
    /// the first leaves the correction above that threshold.
    pub(super) fn project(&mut self, known: Option<(f64, FilippovEnd<N>)>) -> Result<bool, Fault> {
        match self.motion {
            Motion::Mode(_) => Ok(false),
            Motion::Filippov(Slide {
                surface,
                alpha,
                beta,
                alpha_side,
            }) => {
                let mut known = known;
                let mut moved = false;
                for _ in 0..2 {
                    let (hv, point) = match known.take() {
                        Some((hv, p)) => (hv, Some(p)),
                        None => (self.surface_here(surface)?, None),
                    };
                    if hv == 0.0 {
                        break;
                    }
                    let p = match point {
                        Some(p) => p,
                        None => {
                            let (t, x, p) = (self.t, self.x, &mut self.probe);
                            filippov_eval(p, surface, alpha, beta, alpha_side, t, &x)?.1
                        }
                    };
                    // dx = c (fα − fβ): its scaled norm against the threshold, squared, as
                    // c² Σ((fα − fβ)ᵢ/scaleᵢ)² ≤ 1e-6 N, so that the divisions by the scales
                    // run beside the one by fαn − fβn and no square root follows them (this runs
                    // after every sliding step).
                    let c = hv / (p.na - p.nb);
                    let (atol, rtol) = (self.opt.atol, self.opt.rtol);
                    let mut sum = 0.0;
                    for (d, x) in p.diff.iter().zip(self.x.iter()) {
                        let r = d / (atol + rtol * x.abs());
                        sum += r * r;
                    }
                    if c * c * sum <= 1e-6 * N as f64 {
                        break;
                    }
                    self.x -= p.diff * c;
                    moved = true;
                }
                Ok(moved)
            }
            Motion::Intersection(Intersection {
                surfaces, count, ..
            }) => {
                let k = usize::from(count);
                let mut moved = false;
                for _ in 0..2 {
                    let mut h = [0.0; MAX_SURFACES];
                    for (hj, &s) in h.iter_mut().zip(&surfaces[..k]) {
                        *hj = self.surface_here(s)?;
                    }
                    if h.iter().all(|&v| v == 0.0) {
                        break;
                    }
                    let mut g = [State::<N>::zeros(); MAX_SURFACES];
                    for (gj, &s) in g.iter_mut().zip(&surfaces[..k]) {
                        *gj = gradient(&mut self.probe, s, self.t, &self.x);
                    }
                    let Some(dx) = onto_surfaces(&g[..k], &h) else {
                        break;
                    };
                    let (atol, rtol) = (self.opt.atol, self.opt.rtol);
                    if scaled_norm(&dx, &self.x, &self.x, atol, rtol, N) <= 1e-3 {
                        break;
                    }
                    self.x += dx;
                    moved = true;
                }
                Ok(moved)
            }
            Motion::Held(held) => self.project_held(held),
            Motion::Constrained(Contact {
                surface,
                mode,
                direction,
                order,
            }) => {
                let hv = self.surface_here(surface)?;
                self.x = onto_guard(&mut self.probe, surface, self.t, &self.x, hv);
                if order == 2 {
                    // Back onto `dh/dt = 0` along the impact direction: `x ← x − d r / D_d r`.
                    let (t, x, p) = (self.t, self.x, &mut self.probe);
                    let f = p.field(mode, t, &x)?;
                    let r = p.rate(mode, surface, t, &x, &f)?;
                    let c = contact_velocity(p, mode, surface, direction, 2, t, &x, &f)?;
                    let dx = c.d * (r / c.along_d);
                    if dx.iter().all(|v| v.is_finite()) {
                        self.x -= dx;
                    }
                }
                Ok(true)
            }
        }
    }
}

/// A step of sliding on held switches: out of line, so that a model without switches (all the
/// others) does not carry its stepper's instance inside the step loop (it cost the contact
/// row of `sliding_ratio` 5–10 %).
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
