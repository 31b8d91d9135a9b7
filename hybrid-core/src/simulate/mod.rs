//! The simulation driver: stepping, event detection and location, transitions, sliding.
//!
//! One loop serves every method. After each accepted step the driver evaluates every
//! switching function at the end of the step and compares its sign with the side the state was
//! on; a watched surface past which the end lies, or which the quartic model of the step
//! (values and rates at the ends, the value at the midpoint) shows dipping past zero inside it
//! (`Engine::interior`, in `events.rs`), is located on the dense output by the root finder (for an
//! adaptive method after retrying the step shortened to end just past the event, where the
//! interpolant is as accurate as the step); a step the quartic does not represent is rejected
//! and halved. The earliest event is taken (ties go to the lowest surface index), the step is
//! cut there, the transition is applied at the first point past the crossing, and the state is
//! *settled*: every surface the state sits on is examined with the new field, which decides
//! between crossing, sliding and a further event at the same instant.

mod events;
mod seed;
mod transitions;

use self::events::Next;
use crate::error::{Error, Failure, SurfaceRef};
use crate::intersection::{fold_step, FOLD_EXIT};
use crate::model::{Direction, Model, State, Watch};
use crate::motion::Motion;
use crate::options::{Method, Options, SlidingMethod};
use crate::sliding::{
    at, exits_at, filippov_stage, intersection_eval, mode_field, motion_eval, motion_velocity,
    non_finite_surface, onto_guard, rate, rate_change, rate_estimate, Exits, FilippovEnd, StageEnd,
};
use crate::stepper::control::{self, Controller};
use crate::stepper::{DormandPrince, Euler, Rhs, Rk4, Stepper};
use crate::trajectory::{Event, Sample, Stats, Termination, Trajectory};

/// Simulates `model` from mode `mode` and state `x0` at `t0` until `t_end`.
///
/// Returns the trajectory, or a [`Failure`]: a typed error naming time, mode and state, with
/// the trajectory up to it. A Zeno accumulation the model does not continue past ends the run
/// early with [`Termination::Zeno`].
pub fn simulate<Md, const N: usize, const S: usize>(
    model: &Md,
    mode: Md::Mode,
    t0: f64,
    x0: State<N>,
    t_end: f64,
    options: &Options,
) -> Result<Trajectory<Md::Mode, N>, Failure<Md::Mode, N>>
where
    Md: Model<N, S>,
{
    if let Err(error) = check_problem(model, mode, t0, x0, t_end, options) {
        let start = Sample {
            t: t0,
            x: x0,
            motion: Motion::Mode(mode),
        };
        let trajectory = Trajectory {
            steps: if options.save_steps {
                vec![start]
            } else {
                Vec::new()
            },
            outputs: Vec::new(),
            events: Vec::new(),
            stats: Stats::default(),
            last: start,
            termination: Termination::Failed,
        };
        return Err(Failure {
            error,
            trajectory: Box::new(trajectory),
        });
    }
    match options.method {
        Method::DormandPrince => {
            let stepper = DormandPrince::new(options.atol, options.rtol);
            Engine::new(model, options, stepper, mode, t0, x0, t_end).run()
        }
        Method::Euler { .. } => {
            Engine::new(model, options, Euler::new(), mode, t0, x0, t_end).run()
        }
        Method::Rk4 { .. } => Engine::new(model, options, Rk4::new(), mode, t0, x0, t_end).run(),
    }
}

/// The checks before a run: the time span, the options, the parameters, the initial state.
fn check_problem<Md, const N: usize, const S: usize>(
    model: &Md,
    mode: Md::Mode,
    t0: f64,
    x0: State<N>,
    t_end: f64,
    options: &Options,
) -> Result<(), Error>
where
    Md: Model<N, S>,
{
    if !(t0.is_finite() && t_end.is_finite() && t_end >= t0) {
        return Err(Error::InvalidTimeSpan { t0, t_end });
    }
    options.validate(t0, t_end)?;
    let mut bad = None;
    model.visit_parameters(&mut |name, value| {
        if !value.is_finite() && bad.is_none() {
            bad = Some(Error::NonFiniteParameter { name, value });
        }
    });
    if let Some(e) = bad {
        return Err(e);
    }
    if !x0.iter().all(|v| v.is_finite()) {
        return Err(Error::NonFiniteInitialState(at(
            model,
            t0,
            &Motion::Mode(mode),
            &x0,
        )));
    }
    for i in 0..S {
        if identically_zero(model, i, t0, &x0) {
            return Err(Error::IdenticallyZeroSurface {
                surface: SurfaceRef::of(model, i),
                at: at(model, t0, &Motion::Mode(mode), &x0),
            });
        }
    }
    Ok(())
}

/// Whether switching function `i` is zero around the initial point: exactly zero at
/// `(t0, x0)`, at the probes `x0 ± δₖ eₖ` in every state component
/// (`δₖ = 10⁻³ (1 + |x0ₖ|)(1 + 0.618 k)`, steps of unequal size) and `t0 ± δt`
/// (`δt = 10⁻³ (1 + |t0|)`) in time, and at the two joint probes `(t0 + δt, x0 ± Σₖ sₖ δₖ eₖ)`
/// with the signs `sₖ` of the Thue–Morse sequence, which functions zero on every axis
/// (`x t`, `x₁ (x₀ − x₂)`, `x₀ x₃ − x₁ x₂`) are not (`2N + 5` evaluations, only where
/// `h_i(t0, x0) = 0` exactly). Such a function separates nothing there: no region is on either
/// side of it and no crossing of it can be located.
fn identically_zero<Md, const N: usize, const S: usize>(
    model: &Md,
    i: usize,
    t0: f64,
    x0: &State<N>,
) -> bool
where
    Md: Model<N, S>,
{
    if model.surface(i, t0, x0) != 0.0 {
        return false;
    }
    let dt = 1e-3 * (1.0 + t0.abs());
    if model.surface(i, t0 + dt, x0) != 0.0 || model.surface(i, t0 - dt, x0) != 0.0 {
        return false;
    }
    let delta = |k: usize| 1e-3 * (1.0 + x0[k].abs()) * (1.0 + 0.618 * k as f64);
    let axes = (0..N).all(|k| {
        [delta(k), -delta(k)].iter().all(|&d| {
            let mut x = *x0;
            x[k] += d;
            model.surface(i, t0, &x) == 0.0
        })
    });
    // Thue–Morse signs: +1 where k has an even number of set bits.
    let sign = |k: usize| {
        if k.count_ones().is_multiple_of(2) {
            1.0
        } else {
            -1.0
        }
    };
    axes && [1.0, -1.0].iter().all(|&direction: &f64| {
        let mut x = *x0;
        for k in 0..N {
            x[k] += direction * sign(k) * delta(k);
        }
        model.surface(i, t0 + dt, &x) == 0.0
    })
}

/// `h_i(t, x)`, counted and checked for finiteness (the error names `motion`).
fn checked_surface<Md, const N: usize, const S: usize>(
    model: &Md,
    motion: &Motion<Md::Mode>,
    stats: &mut Stats,
    i: usize,
    t: f64,
    x: &State<N>,
) -> Result<f64, Error>
where
    Md: Model<N, S>,
{
    stats.surface_evaluations += 1;
    let h = model.surface(i, t, x);
    if h.is_finite() {
        Ok(h)
    } else {
        Err(non_finite_surface(model, i, motion, t, x))
    }
}

/// The stages of a Filippov sliding step: [`filippov_stage`] inlined into every stage of the
/// stepper, with what it keeps of the Filippov point ([`FilippovEnd`]) as the stage's extra
/// value.
struct FilippovStage<'a, Md, const N: usize, const S: usize>
where
    Md: Model<N, S>,
{
    model: &'a Md,
    surface: usize,
    alpha: Md::Mode,
    beta: Md::Mode,
    alpha_side: i8,
    stats: &'a mut Stats,
}

impl<Md, const N: usize, const S: usize> Rhs<N> for FilippovStage<'_, Md, N, S>
where
    Md: Model<N, S>,
{
    type Extra = FilippovEnd<N>;

    #[inline(always)]
    fn eval(&mut self, t: f64, x: &State<N>) -> Result<(State<N>, FilippovEnd<N>), Error> {
        filippov_stage(
            self.model,
            self.surface,
            self.alpha,
            self.beta,
            self.alpha_side,
            t,
            x,
            self.stats,
        )
    }

    /// `N − 1`: the motion keeps the state on the surface.
    fn degrees_of_freedom(&self) -> usize {
        N.saturating_sub(1).max(1)
    }
}

/// The stages of a step sliding on an intersection, each leaving its exit values.
struct IntersectionStage<'a, Md, const N: usize, const S: usize>
where
    Md: Model<N, S>,
{
    model: &'a Md,
    surfaces: [usize; crate::intersection::MAX_SURFACES],
    count: u8,
    modes: [Md::Mode; crate::intersection::CORNERS],
    branch: u8,
    stats: &'a mut Stats,
}

impl<Md, const N: usize, const S: usize> Rhs<N> for IntersectionStage<'_, Md, N, S>
where
    Md: Model<N, S>,
{
    type Extra = Exits;

    fn eval(&mut self, t: f64, x: &State<N>) -> Result<(State<N>, Exits), Error> {
        let (model, stats) = (self.model, &mut *self.stats);
        let (surfaces, modes) = (&self.surfaces, &self.modes);
        intersection_eval(model, surfaces, self.count, modes, self.branch, t, x, stats)
    }

    /// `N − count`: the motion keeps the state on `count` surfaces.
    fn degrees_of_freedom(&self) -> usize {
        N.saturating_sub(usize::from(self.count)).max(1)
    }
}

/// The stages of a step sliding along a guard after a jump ([`Motion::Constrained`]).
struct ConstrainedStage<'a, Md, const N: usize, const S: usize>
where
    Md: Model<N, S>,
{
    model: &'a Md,
    motion: Motion<Md::Mode>,
    stats: &'a mut Stats,
}

impl<Md, const N: usize, const S: usize> Rhs<N> for ConstrainedStage<'_, Md, N, S>
where
    Md: Model<N, S>,
{
    /// The contact's exit values, for the end of the step.
    type Extra = Option<StageEnd<N>>;

    fn eval(&mut self, t: f64, x: &State<N>) -> Result<(State<N>, Self::Extra), Error> {
        motion_eval(self.model, self.motion, t, x, self.stats)
    }

    /// `N − 1`: the motion keeps the state on the guard.
    fn degrees_of_freedom(&self) -> usize {
        N.saturating_sub(1).max(1)
    }
}

/// The jumps on one guard so far, for Zeno detection ([`Engine::check_zeno`]).
#[derive(Clone, Copy, Debug)]
struct Bounces {
    /// Time of the last jump.
    t: f64,
    /// Interval before it.
    dt: f64,
    /// How many intervals in a row have shrunk.
    shrinking: u32,
    /// The rate `dh/dt` after the last jump (the rebound), for the ratio of two rebounds.
    rebound: f64,
}

impl Default for Bounces {
    fn default() -> Self {
        Bounces {
            t: f64::NAN,
            dt: f64::NAN,
            shrinking: 0,
            rebound: f64::NAN,
        }
    }
}

/// A function watched for sign changes over a step.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Watched {
    /// Switching function `i`.
    Surface(usize),
    /// Exit function `k` of the sliding motion (two per surface slid along).
    Exit(usize),
}

struct Engine<'a, Md, St, const N: usize, const S: usize>
where
    Md: Model<N, S>,
{
    model: &'a Md,
    opt: &'a Options,
    stepper: St,
    t_end: f64,
    t: f64,
    x: State<N>,
    /// Velocity of the motion at `(t, x)`.
    f: State<N>,
    motion: Motion<Md::Mode>,
    /// Side (`±1`) of each surface the state is on.
    sides: [i8; S],
    /// Switching-function values at `(t, x)`.
    hs: [f64; S],
    /// Rates of watched switching functions at `(t, x)` (0 for unwatched ones).
    rates: [f64; S],
    /// Exit-function values of the sliding motion at `(t, x)`.
    exits: Exits,
    stats: Stats,
    steps: Vec<Sample<Md::Mode, N>>,
    outputs: Vec<Sample<Md::Mode, N>>,
    next_output: usize,
    events: Vec<Event<Md::Mode, N>>,
    instant: f64,
    events_at_instant: usize,
    /// Per surface: the jumps so far (last time, interval, shrinking count, rebound rate).
    zeno: [Bounces; S],
    termination: Termination<Md::Mode, N>,
    /// The last dense-output point of the current step, `(θ, x)`.
    dense_cache: Option<(f64, State<N>)>,
    /// Whether the current step is the retry of a step cut short at an event.
    retrying: bool,
    /// The longest next step: the flight of a bounce that begins on a watched surface
    /// ([`Engine::settle`]), whose return the step must not skip; `+∞` otherwise.
    bounce: f64,
}

impl<'a, Md, St, const N: usize, const S: usize> Engine<'a, Md, St, N, S>
where
    Md: Model<N, S>,
    St: Stepper<N>,
{
    fn new(
        model: &'a Md,
        opt: &'a Options,
        stepper: St,
        mode: Md::Mode,
        t0: f64,
        x0: State<N>,
        t_end: f64,
    ) -> Self {
        Engine {
            model,
            opt,
            stepper,
            t_end,
            t: t0,
            x: x0,
            f: State::zeros(),
            motion: Motion::Mode(mode),
            sides: [0; S],
            hs: [0.0; S],
            rates: [0.0; S],
            exits: [f64::INFINITY; 2 * crate::intersection::MAX_SURFACES],
            stats: Stats::default(),
            steps: Vec::new(),
            outputs: Vec::new(),
            next_output: 0,
            events: Vec::new(),
            instant: f64::NAN,
            events_at_instant: 0,
            zeno: [Bounces::default(); S],
            termination: Termination::Completed,
            dense_cache: None,
            retrying: false,
            bounce: f64::INFINITY,
        }
    }

    fn here(&self) -> crate::error::At {
        at(self.model, self.t, &self.motion, &self.x)
    }

    /// Switching function `i` at the current point.
    fn surface_here(&mut self, i: usize) -> Result<f64, Error> {
        checked_surface(
            self.model,
            &self.motion,
            &mut self.stats,
            i,
            self.t,
            &self.x,
        )
    }

    /// Switching function `i` at `(t, x)`, counted and checked.
    fn surface(&mut self, i: usize, t: f64, x: &State<N>) -> Result<f64, Error> {
        checked_surface(self.model, &self.motion, &mut self.stats, i, t, x)
    }

    /// The surface a sliding motion slides along.
    fn sliding_surface(&self) -> Option<usize> {
        self.motion.sliding_surface()
    }

    /// Whether surface `i` is watched for crossings in the current motion.
    fn watch(&self, i: usize) -> Watch {
        if self.motion.slides_on(i) {
            Watch::Ignore
        } else {
            self.model.watch(self.motion.base_mode(), i)
        }
    }

    fn time_tol(&self, t: f64) -> f64 {
        self.opt.event_tol * t.abs().max(1.0)
    }

    /// How the field of `mode` moves `h_i` at the current point: the direction and the order of
    /// contact — 1 when the rate `dh/dt` is nonzero beyond its error estimate (see
    /// [`rate_estimate`]) and beyond what it changes by over the event tolerance `τ` along the
    /// flow (`|r| > |r(t + τ) − r(t)|`: otherwise the rate vanishes within the tolerance to
    /// which events are located, as it does at a located tangential exit from sliding, where
    /// its sign is rounding); 2 when the rate vanishes so and the curvature `d²h/dt²` does not
    /// (`|d²h/dt²| > 1e-6 (1 + ‖f‖∞)²`, above the accuracy of its difference) — or
    /// `None` when the field is flat to second order.
    fn contact(&mut self, mode: Md::Mode, i: usize) -> Result<Option<(Direction, u8)>, Error> {
        let f = mode_field(self.model, mode, self.t, &self.x, &mut self.stats)?;
        let (r, err) = rate_estimate(self.model, i, self.t, &self.x, &f, &mut self.stats);
        if r.abs() > 4.0 * err {
            let tau = self.time_tol(self.t);
            let (t1, x1) = (self.t + tau, self.x + f * tau);
            let f1 = mode_field(self.model, mode, t1, &x1, &mut self.stats)?;
            let r0 = rate(self.model, mode, i, self.t, &self.x, &f, &mut self.stats)?;
            let r1 = rate(self.model, mode, i, t1, &x1, &f1, &mut self.stats)?;
            if r.abs() > (r1 - r0).abs() {
                return Ok(Direction::of_rate(r).map(|d| (d, 1)));
            }
        }
        let c = rate_change(self.model, mode, i, self.t, &self.x, &f, &mut self.stats)?;
        if c.abs() <= 1e-6 * (1.0 + f.amax()).powi(2) {
            Ok(None)
        } else {
            Ok(Direction::of_rate(c).map(|d| (d, 2)))
        }
    }

    /// Runs to the end of the span (or to a Zeno termination) and returns the trajectory, or the
    /// error with the trajectory up to it.
    fn run(mut self) -> Result<Trajectory<Md::Mode, N>, Failure<Md::Mode, N>> {
        match self.steps_to_end() {
            Ok(()) => Ok(self.into_trajectory()),
            Err(error) => {
                self.termination = Termination::Failed;
                Err(Failure {
                    error,
                    trajectory: Box::new(self.into_trajectory()),
                })
            }
        }
    }

    /// The stepping loop of [`Self::run`], inlined into it so that the engine stays a local
    /// value the optimiser can keep in registers.
    #[inline(always)]
    fn steps_to_end(&mut self) -> Result<(), Error> {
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
            if self.stats.steps_accepted >= self.opt.max_steps {
                return Err(Error::StepLimit {
                    limit: self.opt.max_steps,
                    at: self.here(),
                });
            }
            if let (true, SlidingMethod::SeedBisection { step, halvings }) =
                (self.motion.is_sliding(), self.opt.sliding)
            {
                self.seed_step(step, halvings)?;
                continue;
            }
            let remaining = self.t_end - self.t;
            let mut h_try = h.min(self.opt.h_max).min(remaining).min(self.bounce);
            if remaining - h_try <= self.time_tol(self.t_end) {
                h_try = remaining;
            }
            let h_min = self.opt.smallest_step(self.t);
            if h_try < h_min && h_try < remaining {
                return Err(Error::StepSizeUnderflow {
                    h: h_try,
                    at: self.here(),
                });
            }
            let (t, x, f) = (self.t, self.x, self.f);
            let model = self.model;
            let motion = self.motion;
            let fold0 = self.exits[FOLD_EXIT];
            let stats = &mut self.stats;
            self.dense_cache = None;
            // One stepper instance per kind of motion, so that each stage runs the motion's own
            // code (inlined into the stepper) without dispatching on the motion. The last
            // stage's evaluation (Dormand–Prince's last stage, RK4's f₁ are the end point's)
            // comes back with what the end of the step needs of a sliding motion.
            let (x1, end, error) = match motion {
                Motion::Mode(m) => {
                    let mut stage = |tt, xx: &State<N>| mode_field(model, m, tt, xx, stats);
                    let a = self.stepper.attempt(&mut stage, t, &x, &f, h_try)?;
                    (a.x, a.f.map(|(f, ())| (f, None)), a.error)
                }
                Motion::Filippov {
                    surface,
                    alpha,
                    beta,
                    alpha_side,
                } => {
                    let mut stage = FilippovStage {
                        model,
                        surface,
                        alpha,
                        beta,
                        alpha_side,
                        stats,
                    };
                    let a = self.stepper.attempt(&mut stage, t, &x, &f, h_try)?;
                    let end = match a.f {
                        Some((f, p)) => {
                            if let Some(e) = p.na_error(model, surface, &motion, t + h_try, &a.x) {
                                return Err(e);
                            }
                            Some((f, Some(StageEnd::Filippov(p))))
                        }
                        None => None,
                    };
                    (a.x, end, a.error)
                }
                Motion::Intersection {
                    surfaces,
                    count,
                    modes,
                    branch,
                    ..
                } => {
                    let mut stage = IntersectionStage {
                        model,
                        surfaces,
                        count,
                        modes,
                        branch,
                        stats,
                    };
                    let a = self.stepper.attempt(&mut stage, t, &x, &f, h_try)?;
                    let end = a.f.map(|(f, e)| (f, Some(StageEnd::Intersection(e))));
                    (a.x, end, a.error)
                }
                Motion::Constrained { .. } => {
                    let mut stage = ConstrainedStage {
                        model,
                        motion,
                        stats,
                    };
                    let a = self.stepper.attempt(&mut stage, t, &x, &f, h_try)?;
                    (a.x, a.f, a.error)
                }
            };
            if self.stepper.adaptive() {
                if error.is_nan() || error > 1.0 {
                    self.stats.steps_rejected += 1;
                    h = h_try * controller.reject(error);
                    if h < h_min {
                        return Err(Error::StepSizeUnderflow { h, at: self.here() });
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
                    self.stats.steps_rejected += 1;
                    h = 0.5 * h_try;
                    controller.reject(f64::INFINITY);
                    continue;
                }
            }
            self.retrying = false;
            if let Some(resume) = resume_h.take() {
                h = resume;
            }
            if let Motion::Intersection { count: 2, .. } = motion {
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
        let floor = 1e3 * self.time_tol(self.t);
        let (d1, dt) = (self.exits[FOLD_EXIT], self.t - t);
        match fold_step(d0, d1, dt, floor) {
            Some(limit) if before == self.motion => h.min(limit),
            _ => h,
        }
    }

    /// The trajectory so far, ending at the current point.
    fn into_trajectory(mut self) -> Trajectory<Md::Mode, N> {
        let last = Sample {
            t: self.t,
            x: self.x,
            motion: self.motion,
        };
        if self.opt.save_steps && self.steps.last() != Some(&last) {
            self.steps.push(last);
        }
        self.stats.events = self.events.len();
        Trajectory {
            steps: self.steps,
            outputs: self.outputs,
            events: self.events,
            stats: self.stats,
            last,
            termination: self.termination,
        }
    }

    /// Hairer's starting step for the current motion ([`control::initial_step`]).
    fn initial_step(&mut self) -> Result<f64, Error> {
        let (model, motion) = (self.model, self.motion);
        let stats = &mut self.stats;
        control::initial_step(
            (self.t, &self.x, &self.f),
            self.t_end,
            self.opt,
            self.stepper.order(),
            motion.degrees_of_freedom(N),
            |t, x| motion_velocity(model, motion, t, x, stats),
        )
    }

    /// Recomputes the velocity, switching functions, rates and exit values at `(t, x)`.
    fn refresh(&mut self) -> Result<(), Error> {
        let (f, point) = motion_eval(self.model, self.motion, self.t, &self.x, &mut self.stats)?;
        self.f = f;
        let (t, x) = (self.t, self.x);
        for i in 0..S {
            self.hs[i] = self.surface(i, t, &x)?;
            self.rates[i] = if self.watch(i) == Watch::Ignore {
                0.0
            } else {
                rate(
                    self.model,
                    self.motion.base_mode(),
                    i,
                    t,
                    &x,
                    &f,
                    &mut self.stats,
                )?
            };
        }
        self.exits = exits_at(
            self.model,
            self.motion,
            t,
            &x,
            point.as_ref(),
            &mut self.stats,
        )?;
        Ok(())
    }

    /// Samples the requested output times in `(t, t_new]` (or `[t, t_new]` at the start).
    /// Records the output samples up to `t_new` from the dense output `state_at`; in a contact
    /// each is put back on the guard by a Newton step along its gradient, as the step ends are
    /// (the dense output is off it by the interpolation's error).
    fn emit_outputs(&mut self, t_new: f64, state_at: impl Fn(&St, f64) -> State<N>) {
        while let Some(&to) = self.opt.output_times.get(self.next_output) {
            if to > t_new {
                break;
            }
            let mut x = state_at(&self.stepper, to);
            if let Motion::Constrained { surface, .. } = self.motion {
                let hv = self.model.surface(surface, to, &x);
                x = onto_guard(self.model, surface, to, &x, hv, &mut self.stats);
            }
            self.outputs.push(Sample {
                t: to,
                x,
                motion: self.motion,
            });
            self.next_output += 1;
        }
    }

    fn record_step(&mut self) {
        if self.opt.save_steps {
            self.steps.push(Sample {
                t: self.t,
                x: self.x,
                motion: self.motion,
            });
        }
    }
}
