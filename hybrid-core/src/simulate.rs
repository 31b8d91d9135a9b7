//! The simulation driver: stepping, event detection and location, transitions, sliding.
//!
//! One loop serves every method. After each accepted step the driver evaluates every
//! switching function at the end of the step and compares its sign with the side the state was
//! on; a watched surface whose sign changed, or whose rates at the two ends say it was
//! approached and left again (a double crossing, searched on the dense output), is located on
//! the dense output by the root finder. The earliest event is taken (ties go to the lowest
//! surface index), the step is cut there, the transition is applied at the first point past
//! the crossing, and the state is *settled*: every surface the state sits on is examined with
//! the new field, which decides between crossing, sliding and a further event at the same
//! instant.

use crate::error::Error;
use crate::model::{Direction, Model, State, Transition, Watch};
use crate::options::{Method, Options, SlidingMethod};
use crate::root::narrow;
use crate::sliding::{
    at, curvature, direction_of, exit_values, exits_at, filippov_point, flow, gradient, mode_field,
    motion_eval, motion_velocity, probe_step, rate, rate_estimate, reset, FilippovPoint,
};
use crate::stepper::{scaled_norm, DormandPrince, Euler, Rk4, Stepper};
use crate::trajectory::{Event, EventKind, Motion, Sample, Stats, Termination, Trajectory};

/// Simulates `model` from mode `mode` and state `x0` at `t0` until `t_end`.
///
/// Returns the trajectory, or a typed error naming time, mode and state. A Zeno accumulation
/// the model does not continue past ends the run early with [`Termination::Zeno`].
pub fn simulate<Md, const N: usize, const S: usize>(
    model: &Md,
    mode: Md::Mode,
    t0: f64,
    x0: State<N>,
    t_end: f64,
    options: &Options,
) -> Result<Trajectory<Md::Mode, N>, Error>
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
            t0,
            &Motion::Mode(mode),
            &x0,
        )));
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
        Err(Error::NonFiniteSurface {
            surface: i,
            at: at(t, motion, x),
        })
    }
}

/// PI step-size controller (Hairer & Wanner, `dopri5`): `h_new = h · fac`,
/// `fac = 0.9 err^{−α} err_prev^{β}`, `α = 1/q − 0.75 β`, `β = 0.04`, `q` the order used for
/// control, `fac` limited to `[0.2, 10]` and to `≤ 1` right after a rejection.
struct Controller {
    alpha: f64,
    beta: f64,
    err_prev: f64,
    rejected: bool,
}

impl Controller {
    fn new(order: u32) -> Self {
        let beta = 0.04;
        Controller {
            alpha: 1.0 / f64::from(order) - 0.75 * beta,
            beta,
            err_prev: 1e-4,
            rejected: false,
        }
    }

    /// Factor for the next step after an accepted step with error `err ≤ 1`.
    fn accept(&mut self, err: f64) -> f64 {
        let err = err.max(1e-10);
        let mut fac = 0.9 * err.powf(-self.alpha) * self.err_prev.powf(self.beta);
        fac = fac.clamp(0.2, 10.0);
        if self.rejected {
            fac = fac.min(1.0);
        }
        self.err_prev = err.max(1e-4);
        self.rejected = false;
        fac
    }

    /// Factor for the retry after a rejected step with error `err > 1`.
    fn reject(&mut self, err: f64) -> f64 {
        self.rejected = true;
        if err.is_finite() {
            (0.9 * err.powf(-self.alpha)).clamp(0.2, 1.0)
        } else {
            0.2
        }
    }
}

/// A function watched for sign changes over a step.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Watched {
    /// Switching function `i`.
    Surface(usize),
    /// Exit function `k` (0 or 1) of the sliding motion.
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
    exits: [f64; 2],
    stats: Stats,
    steps: Vec<Sample<Md::Mode, N>>,
    outputs: Vec<Sample<Md::Mode, N>>,
    next_output: usize,
    events: Vec<Event<Md::Mode, N>>,
    instant: f64,
    events_at_instant: usize,
    /// Per surface: time of the last jump, the interval before it, and how many intervals in a
    /// row have shrunk.
    zeno: [(f64, f64, u32); S],
    termination: Termination<Md::Mode, N>,
    /// The last dense-output point of the current step, `(θ, x)`.
    dense_cache: Option<(f64, State<N>)>,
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
            exits: [f64::INFINITY; 2],
            stats: Stats::default(),
            steps: Vec::new(),
            outputs: Vec::new(),
            next_output: 0,
            events: Vec::new(),
            instant: f64::NAN,
            events_at_instant: 0,
            zeno: [(f64::NAN, f64::NAN, 0); S],
            termination: Termination::Completed,
            dense_cache: None,
        }
    }

    fn here(&self) -> crate::error::At {
        at(self.t, &self.motion, &self.x)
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
        match self.motion {
            Motion::Mode(_) => None,
            Motion::Filippov { surface, .. } | Motion::Constrained { surface, .. } => Some(surface),
        }
    }

    /// Whether surface `i` is watched for crossings in the current motion.
    fn watch(&self, i: usize) -> Watch {
        if self.sliding_surface() == Some(i) {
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
    /// [`rate_estimate`]), 2 when the rate vanishes and the curvature `d²h/dt²` does not
    /// (`|d²h/dt²| > 1e-6 (1 + ‖f‖∞)²`, above the accuracy of the second difference) — or
    /// `None` when the field is flat to second order.
    fn contact(&mut self, mode: Md::Mode, i: usize) -> Result<Option<(Direction, u8)>, Error> {
        let f = mode_field(self.model, mode, self.t, &self.x, &mut self.stats)?;
        let (r, err) = rate_estimate(self.model, i, self.t, &self.x, &f, &mut self.stats);
        if r.abs() > 4.0 * err {
            return Ok(Direction::of_rate(r).map(|d| (d, 1)));
        }
        let c = curvature(self.model, mode, i, self.t, &self.x, &mut self.stats)?;
        if c.abs() <= 1e-6 * (1.0 + f.amax()).powi(2) {
            Ok(None)
        } else {
            Ok(Direction::of_rate(c).map(|d| (d, 2)))
        }
    }

    fn run(mut self) -> Result<Trajectory<Md::Mode, N>, Error> {
        self.settle()?;
        self.refresh()?;
        self.record_step();
        let (t0, x0) = (self.t, self.x);
        self.emit_outputs(t0, |_, _| x0);
        let mut controller = Controller::new(self.stepper.order());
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
            let mut h_try = h.min(self.opt.h_max).min(remaining);
            if remaining - h_try <= self.time_tol(self.t_end) {
                h_try = remaining;
            }
            let h_min = self.opt.h_min_relative * self.t.abs().max(1.0);
            if h_try < h_min && h_try < remaining {
                return Err(Error::StepSizeUnderflow {
                    h: h_try,
                    at: self.here(),
                });
            }
            let (t, x, f) = (self.t, self.x, self.f);
            let model = self.model;
            let motion = self.motion;
            let stats = &mut self.stats;
            // The Filippov point of the last evaluation: for methods that evaluate the field at
            // the end of the step (Dormand–Prince's last stage, RK4's f₁) it is the end point's.
            let mut last = None;
            self.dense_cache = None;
            let attempt = self.stepper.attempt(
                &mut |tt, xx: &State<N>| {
                    let (v, point) = motion_eval(model, motion, tt, xx, stats)?;
                    last = point;
                    Ok(v)
                },
                t,
                &x,
                &f,
                h_try,
            )?;
            if self.stepper.adaptive() {
                if attempt.error.is_nan() || attempt.error > 1.0 {
                    self.stats.steps_rejected += 1;
                    h = h_try * controller.reject(attempt.error);
                    if h < h_min {
                        return Err(Error::StepSizeUnderflow { h, at: self.here() });
                    }
                    continue;
                }
                h = h_try * controller.accept(attempt.error);
            }
            let t1 = if h_try == remaining {
                self.t_end
            } else {
                t + h_try
            };
            let end = attempt.f.map(|f| (f, last));
            self.advance(t1, h_try, attempt.x, end)?;
        }
        let last = Sample {
            t: self.t,
            x: self.x,
            motion: self.motion,
        };
        if self.opt.save_steps && self.steps.last() != Some(&last) {
            self.steps.push(last);
        }
        self.stats.events = self.events.len();
        Ok(Trajectory {
            steps: self.steps,
            outputs: self.outputs,
            events: self.events,
            stats: self.stats,
            last,
            termination: self.termination,
        })
    }

    /// Hairer's starting step: `h₀ = 0.01 ‖x‖/‖f‖`, refined by an explicit Euler probe so that
    /// `h^{p+1} max(‖f‖, ‖f'‖) ≈ 0.01`.
    fn initial_step(&mut self) -> Result<f64, Error> {
        let (atol, rtol) = (self.opt.atol, self.opt.rtol);
        let zero = State::<N>::zeros();
        let d0 = scaled_norm(&self.x, &self.x, &zero, atol, rtol);
        let d1 = scaled_norm(&self.f, &self.x, &zero, atol, rtol);
        let mut h0 = if d0 < 1e-5 || d1 < 1e-5 {
            1e-6
        } else {
            0.01 * d0 / d1
        };
        h0 = h0
            .min(self.opt.h_max)
            .min((self.t_end - self.t).max(1e-300));
        let x1 = self.x + self.f * h0;
        let f1 = motion_velocity(self.model, self.motion, self.t + h0, &x1, &mut self.stats)?;
        let d2 = scaled_norm(&(f1 - self.f), &self.x, &zero, atol, rtol) / h0;
        let order = f64::from(self.stepper.order());
        let h1 = if d1.max(d2) <= 1e-15 {
            (h0 * 1e-3).max(1e-6)
        } else {
            (0.01 / d1.max(d2)).powf(1.0 / order)
        };
        Ok((100.0 * h0).min(h1).min(self.opt.h_max))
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

    /// Value of a watched function on the dense output at `θ` of a step from `t` of size `h`.
    fn watched_at(&mut self, w: Watched, t: f64, h: f64, theta: f64) -> Result<f64, Error> {
        // Several watched functions are often evaluated at the same θ of a step: interpolate
        // once.
        let x = match self.dense_cache {
            Some((th, x)) if th == theta => x,
            _ => {
                let x = self.stepper.interpolate(theta);
                self.dense_cache = Some((theta, x));
                x
            }
        };
        let tt = t + theta * h;
        match w {
            Watched::Surface(i) => self.surface(i, tt, &x),
            Watched::Exit(k) => {
                Ok(exit_values(self.model, self.motion, tt, &x, &mut self.stats)?[k])
            }
        }
    }

    /// Looks for the earliest sign change of `w` in the step `[t, t+h]`, given its values `g0`,
    /// `g1` at the ends, the sign `side` it should have before a crossing, and whether the rates
    /// at the ends suggest an excursion to the surface and back. Returns `θ` of the first point
    /// past the crossing.
    #[allow(clippy::too_many_arguments)]
    fn locate(
        &mut self,
        w: Watched,
        h: f64,
        theta0: f64,
        g0: f64,
        g1: f64,
        side: f64,
        excursion: bool,
    ) -> Result<Option<f64>, Error> {
        let t = self.t;
        let crossed = g1 * side <= 0.0;
        if !crossed && !excursion {
            return Ok(None);
        }
        let (mut a, mut ga, mut b, mut gb) = (theta0, g0, 1.0, g1);
        if g0 * side <= 0.0 || !crossed {
            // The step starts on the surface (on the wrong side by rounding) or its ends agree:
            // find the first point on `side` — at the start, or by halving towards the start
            // from the first sample — then the first sample past it.
            let k = self.opt.double_crossing_samples;
            let first = theta0 + (1.0 - theta0) / k as f64;
            let mut start = (g0 * side > 0.0).then_some((theta0, g0));
            let mut theta = first;
            while start.is_none() && (theta - theta0) * h > self.time_tol(t) {
                let g = self.watched_at(w, t, h, theta)?;
                if g * side > 0.0 {
                    start = Some((theta, g));
                }
                theta = theta0 + 0.5 * (theta - theta0);
            }
            let Some((mut pa, mut pg)) = start else {
                // The excursion to `side` is shorter than the event tolerance, but the end is
                // past the surface: the crossing happens at the start.
                return Ok(crossed.then_some(theta0));
            };
            let mut found = None;
            for j in 1..=k {
                let theta = j as f64 / k as f64;
                if theta <= pa {
                    continue;
                }
                let g = if j == k {
                    g1
                } else {
                    self.watched_at(w, t, h, theta)?
                };
                if g * side > 0.0 {
                    (pa, pg) = (theta, g);
                } else {
                    found = Some((pa, pg, theta, g));
                    break;
                }
            }
            match found {
                Some(br) => (a, ga, b, gb) = br,
                None => return Ok(None),
            }
        }
        let tol = self.time_tol(t + h) / h;
        let root_finder = self.opt.root_finder;
        let bracket = narrow(
            |theta| self.watched_at(w, t, h, theta),
            a,
            ga,
            b,
            gb,
            tol,
            root_finder,
        )?;
        Ok(Some(bracket.right))
    }

    /// Handles an accepted step from `t` to `t1` with end state `x1`: finds the earliest event,
    /// cuts the step there and applies it, or moves to the end of the step.
    fn advance(
        &mut self,
        t1: f64,
        h: f64,
        x1: State<N>,
        end: Option<(State<N>, Option<FilippovPoint<N>>)>,
    ) -> Result<(), Error> {
        let (f1, point) = match end {
            Some(e) => e,
            None => motion_eval(self.model, self.motion, t1, &x1, &mut self.stats)?,
        };
        let mut h1 = [0.0; S];
        let mut r1 = [0.0; S];
        for i in 0..S {
            h1[i] = self.surface(i, t1, &x1)?;
            if self.watch(i) != Watch::Ignore {
                r1[i] = rate(
                    self.model,
                    self.motion.base_mode(),
                    i,
                    t1,
                    &x1,
                    &f1,
                    &mut self.stats,
                )?;
            }
        }
        let e1 = exits_at(
            self.model,
            self.motion,
            t1,
            &x1,
            point.as_ref(),
            &mut self.stats,
        )?;

        // The earliest event in the step: (θ, watched function, direction of crossing).
        let mut earliest: Option<(f64, Watched, Direction)> = None;
        // The plain sign change with the earliest secant estimate goes first, so that the
        // others are mostly dismissed by one evaluation at its crossing (below).
        let first = (0..S)
            .filter(|&i| {
                let side = f64::from(self.sides[i]);
                self.watch(i) != Watch::Ignore && self.hs[i] * side > 0.0 && h1[i] * side <= 0.0
            })
            .map(|i| (self.hs[i] / (self.hs[i] - h1[i]), i))
            .min_by(|a, b| a.0.total_cmp(&b.0))
            .map(|(_, i)| i);
        let candidates = first
            .map(Watched::Surface)
            .into_iter()
            .chain((0..S).filter(|&i| Some(i) != first).map(Watched::Surface))
            .chain((0..2).map(Watched::Exit));
        for w in candidates {
            let (g0, g1, side, excursion, dir) = match w {
                Watched::Surface(i) => {
                    let watch = self.watch(i);
                    if watch == Watch::Ignore {
                        continue;
                    }
                    let side = f64::from(self.sides[i]);
                    let dir = if side > 0.0 {
                        Direction::Falling
                    } else {
                        Direction::Rising
                    };
                    let excursion = self.rates[i] * side < 0.0 && r1[i] * side > 0.0;
                    if !watch.admits(dir) {
                        // Only the return crossing of an excursion can be an event: locate
                        // the unwatched crossing first, then the watched one after it.
                        if !(excursion && self.opt.locate_events) {
                            continue;
                        }
                        let Some(theta1) = self.locate(w, h, 0.0, self.hs[i], h1[i], side, true)?
                        else {
                            continue;
                        };
                        let g = self.watched_at(w, self.t, h, theta1)?;
                        if let Some(theta) = self.locate(w, h, theta1, g, h1[i], -side, false)? {
                            if earliest.is_none_or(|(best, _, _)| theta < best) {
                                earliest = Some((theta, w, dir.reverse()));
                            }
                        }
                        continue;
                    }
                    (self.hs[i], h1[i], side, excursion, dir)
                }
                Watched::Exit(k) => {
                    if !self.motion.is_sliding() || !e1[k].is_finite() {
                        continue;
                    }
                    (self.exits[k], e1[k], 1.0, false, Direction::Falling)
                }
            };
            let plain = g0 * side > 0.0 && g1 * side <= 0.0;
            let theta = match (self.opt.locate_events, plain, earliest) {
                (false, ..) => (g1 * side <= 0.0).then_some(1.0),
                (true, true, Some((best, _, _))) => {
                    // Only a crossing before the earliest one found so far matters: the sign
                    // at that point decides whether there is one.
                    let g = self.watched_at(w, self.t, h, best)?;
                    if g * side > 0.0 {
                        None
                    } else {
                        let tol = self.time_tol(self.t + h) / h;
                        let (t0, finder) = (self.t, self.opt.root_finder);
                        let bracket = narrow(
                            |theta| self.watched_at(w, t0, h, theta),
                            0.0,
                            g0,
                            best,
                            g,
                            tol,
                            finder,
                        )?;
                        Some(bracket.right)
                    }
                }
                (true, ..) => self.locate(w, h, 0.0, g0, g1, side, excursion)?,
            };
            if let Some(theta) = theta {
                if earliest.is_none_or(|(best, _, _)| theta < best) {
                    earliest = Some((theta, w, dir));
                }
            }
        }

        match earliest {
            None => {
                let t0 = self.t;
                self.emit_outputs(t1, |st, to| st.interpolate((to - t0) / h));
                self.stats.steps_accepted += 1;
                if self.motion.is_sliding() {
                    self.stats.sliding_time += t1 - self.t;
                }
                self.t = t1;
                self.x = x1;
                if self.project(point)? {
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
                self.stats.steps_accepted += 1;
                if self.motion.is_sliding() {
                    self.stats.sliding_time += te - self.t;
                }
                self.t = te;
                self.x = xe;
                // The other surfaces keep their sides: one crossed at this very instant is
                // found on the surface, and fired, by `settle`.
                self.record_step();
                match w {
                    Watched::Surface(i) => self.cross(i, dir)?,
                    Watched::Exit(k) => self.end_sliding(k)?,
                }
                self.settle()?;
                self.refresh()?;
                self.record_step();
            }
        }
        Ok(())
    }

    /// Projects a sliding state back onto its surface and says whether the state moved: for
    /// Filippov sliding Newton steps along `fα − fβ` (`x ← x − h (fα − fβ)/(fαn − fβn)`),
    /// skipped while that correction is below a thousandth of the tolerance (scaled norm; the
    /// state then keeps its velocity, first-same-as-last); for constrained sliding a Newton
    /// step along the gradient (`x ← x − h ∇h/‖∇h‖²`) followed by the reset (`x ← R(t, x)`),
    /// which puts the state back on the constraint the reset enforces.
    ///
    /// `point`, when given, is the Filippov point already evaluated at the current state. The
    /// Newton step converges quadratically, so a second one is taken only if the first leaves
    /// the correction above that threshold.
    fn project(&mut self, point: Option<FilippovPoint<N>>) -> Result<bool, Error> {
        match self.motion {
            Motion::Mode(_) => Ok(false),
            Motion::Filippov {
                surface,
                alpha,
                beta,
                ..
            } => {
                let mut point = point;
                let mut moved = false;
                for _ in 0..2 {
                    let hv = self.surface_here(surface)?;
                    if hv == 0.0 {
                        break;
                    }
                    let p = match point.take() {
                        Some(p) => p,
                        None => filippov_point(
                            self.model,
                            surface,
                            alpha,
                            beta,
                            self.t,
                            &self.x,
                            &mut self.stats,
                        )?,
                    };
                    let dx = (p.fa - p.fb) * (hv / (p.na - p.nb));
                    let (atol, rtol) = (self.opt.atol, self.opt.rtol);
                    if scaled_norm(&dx, &self.x, &self.x, atol, rtol) <= 1e-3 {
                        break;
                    }
                    self.x -= dx;
                    moved = true;
                }
                Ok(moved)
            }
            Motion::Constrained {
                surface,
                mode,
                direction,
                ..
            } => {
                let hv = self.surface_here(surface)?;
                if hv != 0.0 {
                    let g = gradient(self.model, surface, self.t, &self.x, &mut self.stats);
                    let g2 = g.norm_squared();
                    if g2 > 0.0 && g2.is_finite() {
                        self.x -= g * (hv / g2);
                    }
                }
                self.x = reset(
                    self.model,
                    mode,
                    surface,
                    direction_of(direction),
                    self.t,
                    &self.x,
                )?;
                Ok(true)
            }
        }
    }

    /// Ends the sliding motion because exit function `k` reached zero, from the state
    /// projected onto the sliding surface.
    fn end_sliding(&mut self, k: usize) -> Result<(), Error> {
        let _ = self.project(None)?;
        let before = self.motion;
        let (surface, mode, side) = match before {
            Motion::Mode(_) => return Ok(()),
            Motion::Filippov {
                surface,
                alpha,
                beta,
                alpha_side,
            } => {
                if k == 0 {
                    (surface, alpha, alpha_side)
                } else {
                    (surface, beta, -alpha_side)
                }
            }
            Motion::Constrained {
                surface,
                mode,
                direction,
                ..
            } => (surface, mode, -direction),
        };
        self.motion = Motion::Mode(mode);
        self.sides[surface] = side;
        self.log(surface, EventKind::SlidingEnd, before)
    }

    /// A crossing of surface `i` in direction `d` at the current point.
    fn cross(&mut self, i: usize, d: Direction) -> Result<(), Error> {
        let m = self.motion.base_mode();
        let transition = self.model.transition(m, i, d, self.t, &self.x);
        if let Transition::None = transition {
            self.sides[i] = d.sign() as i8;
            return Ok(());
        }
        if self.motion.is_sliding() {
            if let Transition::Jump { mode, state } = transition {
                if mode == m && self.is_fixed_point(&state) {
                    // A jump that changes nothing while sliding: not an event.
                    self.sides[i] = d.sign() as i8;
                    return Ok(());
                }
            }
            let before = self.motion;
            self.motion = Motion::Mode(m);
            let surface = self.sliding_surface_of(before);
            self.log(surface, EventKind::SlidingEnd, before)?;
        }
        match transition {
            Transition::None => Ok(()),
            Transition::Switch(beta) => self.region(i, d, m, beta),
            Transition::Jump { mode, state } => self.jump(i, d, m, mode, state),
        }
    }

    fn sliding_surface_of(&self, motion: Motion<Md::Mode>) -> usize {
        match motion {
            Motion::Mode(_) => 0,
            Motion::Filippov { surface, .. } | Motion::Constrained { surface, .. } => surface,
        }
    }

    /// Whether a reset to `state` leaves the current state unchanged within a hundredth of the
    /// integration tolerance (scaled norm `≤ 0.01`, the norm of the error control): such a jump
    /// changes nothing the integration could resolve.
    fn is_fixed_point(&self, state: &State<N>) -> bool {
        scaled_norm(
            &(state - self.x),
            &self.x,
            state,
            self.opt.atol,
            self.opt.rtol,
        ) <= 0.01
    }

    /// Region switch from `alpha` to `beta` across surface `i`, reached moving in `d`:
    /// crossing if `beta`'s field carries on in `d`, Filippov sliding if it pushes back.
    fn region(
        &mut self,
        i: usize,
        d: Direction,
        alpha: Md::Mode,
        beta: Md::Mode,
    ) -> Result<(), Error> {
        let before = self.motion;
        self.sides[i] = d.sign() as i8;
        if alpha == beta {
            return Ok(());
        }
        if self.opt.sliding != SlidingMethod::Off {
            let p = filippov_point(self.model, i, alpha, beta, self.t, &self.x, &mut self.stats)?;
            let s = d.sign();
            let beta_pushes_back = self
                .contact(beta, i)?
                .is_some_and(|(dir, _)| dir.sign() * s < 0.0);
            let alpha_pushes_on = p.na * s > 0.0;
            if beta_pushes_back && alpha_pushes_on {
                self.motion = Motion::Filippov {
                    surface: i,
                    alpha,
                    beta,
                    alpha_side: -s as i8,
                };
                let _ = self.project(None)?;
                return self.log(i, EventKind::SlidingStart, before);
            }
            if beta_pushes_back {
                // Both fields point away from the surface into their own regions: repelling.
                // The state is on the surface; by convention the mode on the positive side
                // (h > 0) is taken.
                let positive = if s > 0.0 { beta } else { alpha };
                self.motion = Motion::Mode(positive);
                self.sides[i] = 1;
                return self.log(i, EventKind::Repelling, before);
            }
        }
        self.motion = Motion::Mode(beta);
        self.log(i, EventKind::Crossing, before)
    }

    /// On region surface `i`, mode `m` moves into its own region (direction `d`, no
    /// transition that way) while the mode across the surface moves away into its region too:
    /// a repelling surface. Logs it and takes the mode on the positive side (`h > 0`).
    fn repels(&mut self, i: usize, d: Direction, m: Md::Mode) -> Result<bool, Error> {
        if !matches!(
            self.model.transition(m, i, d, self.t, &self.x),
            Transition::None
        ) {
            return Ok(false);
        }
        let beta = match self.model.transition(m, i, d.reverse(), self.t, &self.x) {
            Transition::Switch(beta) if beta != m => beta,
            _ => return Ok(false),
        };
        if self.contact(beta, i)?.map(|(dir, _)| dir) != Some(d.reverse()) {
            return Ok(false);
        }
        let before = self.motion;
        let positive = if d == Direction::Rising { m } else { beta };
        self.motion = Motion::Mode(positive);
        self.sides[i] = 1;
        self.log(i, EventKind::Repelling, before)?;
        Ok(true)
    }

    /// Guarded jump on surface `i` from mode `m` to `mode` with reset state `state`.
    fn jump(
        &mut self,
        i: usize,
        d: Direction,
        m: Md::Mode,
        mode: Md::Mode,
        state: State<N>,
    ) -> Result<(), Error> {
        if !state.iter().all(|v| v.is_finite()) {
            return Err(Error::NonFiniteReset {
                surface: i,
                at: self.here(),
            });
        }
        let before = self.motion;
        if self.opt.sliding != SlidingMethod::Off && mode == m && self.is_fixed_point(&state) {
            // The reset would change nothing and the field presses on into the guard: the
            // chain of jumps is a sliding motion along the guard.
            let pressing = self.contact(m, i)?.filter(|&(dir, _)| dir == d);
            let chain = match pressing {
                Some((_, order)) => self.chains(m, i, d, order)?.then_some(order),
                None => None,
            };
            if let Some(order) = chain {
                self.motion = Motion::Constrained {
                    surface: i,
                    mode: m,
                    direction: d.sign() as i8,
                    order,
                };
                self.sides[i] = -d.sign() as i8;
                self.x = state;
                return self.log(i, EventKind::SlidingStart, before);
            }
        }
        if !self.is_fixed_point(&state) {
            // The reset moved the state: which side of the guard it is on now is for `settle`
            // to decide with the new field.
            self.sides[i] = 0;
        } else {
            self.sides[i] = d.sign() as i8;
        }
        self.x = state;
        self.motion = Motion::Mode(mode);
        self.log(i, EventKind::Jump, before)?;
        self.check_zeno(i, mode)
    }

    /// Whether flowing with `mode` and resetting, over and over, holds the state on guard `i`:
    /// the flow leaves the surface at contact order `order` (`h ∝ δ` for order 1, `h ∝ δ²` with
    /// `dh/dt ∝ δ` for order 2) and the reset undoes that departure — it brings `h` back for
    /// order 1, or cancels `dh/dt` for order 2 — to at most half, at the probe step `δ` after
    /// which the reset is applied. A reset that leaves the departure alone (an identity, for instance)
    /// lets the state pass through the guard instead.
    fn chains(&mut self, mode: Md::Mode, i: usize, d: Direction, order: u8) -> Result<bool, Error> {
        let (t, x) = (self.t, self.x);
        let f = mode_field(self.model, mode, t, &x, &mut self.stats)?;
        let delta = probe_step(&x, &f);
        let tf = t + delta;
        let xf = flow(self.model, mode, t, &x, &f, delta, &mut self.stats)?;
        let xr = match self.model.transition(mode, i, d, tf, &xf) {
            Transition::Jump { mode: m2, state } if m2 == mode => state,
            _ => return Ok(false),
        };
        if order == 1 {
            let free = self.surface(i, tf, &xf)?;
            let reset = self.surface(i, tf, &xr)?;
            Ok(reset.abs() <= 0.5 * free.abs())
        } else {
            let ff = mode_field(self.model, mode, tf, &xf, &mut self.stats)?;
            let fr = mode_field(self.model, mode, tf, &xr, &mut self.stats)?;
            let free = rate(self.model, mode, i, tf, &xf, &ff, &mut self.stats)?;
            let reset = rate(self.model, mode, i, tf, &xr, &fr, &mut self.stats)?;
            Ok(reset.abs() <= 0.5 * free.abs())
        }
    }

    /// Zeno detection: the intervals between jumps on surface `i` shrink (three in a row) and
    /// fall below `zeno_interval · max(1, |t|)`. The accumulation time of the geometric series
    /// with ratio `q = Δₖ/Δₖ₋₁` is `t + Δₖ q/(1 − q)`.
    fn check_zeno(&mut self, i: usize, mode: Md::Mode) -> Result<(), Error> {
        let (last_t, last_dt, shrinking) = self.zeno[i];
        let dt = self.t - last_t;
        let shrinking = if dt < last_dt { shrinking + 1 } else { 0 };
        self.zeno[i] = (self.t, dt, shrinking);
        if !(shrinking >= 3 && dt < self.opt.zeno_interval * self.t.abs().max(1.0)) {
            return Ok(());
        }
        let q = dt / last_dt;
        let tz = self.t + dt * q / (1.0 - q);
        let before = self.motion;
        match self.model.at_zeno(mode, i, tz, &self.x) {
            Some((m2, x2)) => {
                if !x2.iter().all(|v| v.is_finite()) {
                    return Err(Error::NonFiniteReset {
                        surface: i,
                        at: self.here(),
                    });
                }
                self.t = tz.min(self.t_end);
                self.x = x2;
                self.motion = Motion::Mode(m2);
                self.sides[i] = 0;
                self.zeno[i] = (f64::NAN, f64::NAN, 0);
                self.log(i, EventKind::Zeno, before)
            }
            None => {
                self.termination = Termination::Zeno {
                    time: tz,
                    surface: i,
                    mode,
                    x: self.x,
                };
                self.log(i, EventKind::Zeno, before)
            }
        }
    }

    /// Appends an event to the log, enforcing the event limits.
    fn log(
        &mut self,
        surface: usize,
        kind: EventKind,
        before: Motion<Md::Mode>,
    ) -> Result<(), Error> {
        if self.motion != before || kind == EventKind::Jump {
            self.stats.mode_switches += 1;
        }
        self.events.push(Event {
            t: self.t,
            surface,
            kind,
            before,
            after: self.motion,
            x: self.x,
        });
        if self.events.len() > self.opt.max_events {
            return Err(Error::EventLimit {
                limit: self.opt.max_events,
                at: self.here(),
            });
        }
        if (self.t - self.instant).abs() <= self.time_tol(self.t) {
            self.events_at_instant += 1;
            if self.events_at_instant > self.opt.max_events_per_instant {
                return Err(Error::EventLimit {
                    limit: self.opt.max_events_per_instant,
                    at: self.here(),
                });
            }
        } else {
            self.instant = self.t;
            self.events_at_instant = 1;
        }
        Ok(())
    }

    /// Examines every surface the state sits on (after an event and at the start) and decides,
    /// with the current field, which side it is on or which event happens at once.
    ///
    /// A surface counts as "on" when `|h| ≤ surface_tol + 4 |dh/dt| event_tol max(1,|t|)`.
    /// If the field is tangent to it, the side is the one before a watched crossing; if the
    /// field crosses it in a watched direction, that crossing happens now; otherwise the side
    /// is the one the field moves to.
    fn settle(&mut self) -> Result<(), Error> {
        let mut i = 0;
        let mut guard = 0;
        // The velocity at the current point, evaluated once per pass over the surfaces.
        let mut velocity: Option<State<N>> = None;
        while i < S && self.termination == Termination::Completed {
            let hv = self.surface_here(i)?;
            if self.sliding_surface() == Some(i) {
                i += 1;
                continue;
            }
            let m = self.motion.base_mode();
            let f = match velocity {
                Some(f) => f,
                None => {
                    let f = if self.motion.is_sliding() {
                        motion_velocity(self.model, self.motion, self.t, &self.x, &mut self.stats)?
                    } else {
                        mode_field(self.model, m, self.t, &self.x, &mut self.stats)?
                    };
                    *velocity.insert(f)
                }
            };
            let r = rate(self.model, m, i, self.t, &self.x, &f, &mut self.stats)?;
            let on = hv.abs() <= self.opt.surface_tol + 4.0 * r.abs() * self.time_tol(self.t);
            let watch = self.watch(i);
            if !on || watch == Watch::Ignore || self.motion.is_sliding() {
                if hv != 0.0 {
                    self.sides[i] = if hv > 0.0 { 1 } else { -1 };
                } else if self.sides[i] == 0 {
                    self.sides[i] = 1;
                }
                i += 1;
                continue;
            }
            let pre_crossing_side = match watch {
                Watch::Rising => -1,
                Watch::Falling => 1,
                _ if hv < 0.0 => -1,
                _ => 1,
            };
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
                        None => pre_crossing_side,
                    }
                };
                i += 1;
                continue;
            }
            // The direction the field moves h in: by its rate, or at a tangency by its
            // curvature (a contact of second order).
            let Some((d, _)) = self.contact(m, i)? else {
                self.sides[i] = pre_crossing_side;
                i += 1;
                continue;
            };
            if !watch.admits(d) || self.sides[i] == d.sign() as i8 {
                // Not an event, or the state has already passed the surface in `d`.
                self.sides[i] = d.sign() as i8;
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
                return Err(Error::EventLimit {
                    limit: self.opt.max_events_per_instant,
                    at: self.here(),
                });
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

    /// One step of the seed's Algorithm 1 along the sliding surface: forward-Euler predictions
    /// with both fields and `halvings` bisections of the segment between them for the surface;
    /// sliding ends when the predictions no longer straddle the surface, in favour of the mode
    /// whose prediction stays on its own side. After a jump (constrained sliding) the step is a
    /// forward-Euler step followed by the reset, for as long as the field presses into the
    /// guard.
    fn seed_step(&mut self, step: f64, halvings: u32) -> Result<(), Error> {
        let dt = step.min(self.t_end - self.t);
        let t1 = self.t + dt;
        let x0 = self.x;
        let next = match self.motion {
            Motion::Mode(_) => return Ok(()),
            Motion::Filippov {
                surface,
                alpha,
                beta,
                alpha_side,
            } => {
                let s = f64::from(alpha_side);
                let fa = mode_field(self.model, alpha, self.t, &x0, &mut self.stats)?;
                let fb = mode_field(self.model, beta, self.t, &x0, &mut self.stats)?;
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
            Motion::Constrained {
                surface,
                mode,
                direction,
                ..
            } => {
                // Flow-then-reset (the seed's step "inferring jumps"), while the field still
                // presses into the guard (the exit function of the engine, exact for contacts
                // of any order where a one-step prediction is not).
                let pressing =
                    exit_values(self.model, self.motion, self.t, &x0, &mut self.stats)?[0];
                if pressing > 0.0 {
                    let f = mode_field(self.model, mode, self.t, &x0, &mut self.stats)?;
                    let p = x0 + f * dt;
                    Ok(reset(
                        self.model,
                        mode,
                        surface,
                        direction_of(direction),
                        t1,
                        &p,
                    )?)
                } else {
                    Err(0)
                }
            }
        };
        match next {
            Ok(x1) => {
                let t0 = self.t;
                self.emit_outputs(t1, |_, to| x0 + (x1 - x0) * ((to - t0) / dt));
                self.stats.steps_accepted += 1;
                self.stats.sliding_time += dt;
                self.t = t1;
                self.x = x1;
                self.record_step();
                self.refresh()
            }
            Err(k) => {
                self.end_sliding(k)?;
                self.settle()?;
                self.refresh()
            }
        }
    }

    /// Samples the requested output times in `(t, t_new]` (or `[t, t_new]` at the start).
    fn emit_outputs(&mut self, t_new: f64, state_at: impl Fn(&St, f64) -> State<N>) {
        while let Some(&to) = self.opt.output_times.get(self.next_output) {
            if to > t_new {
                break;
            }
            self.outputs.push(Sample {
                t: to,
                x: state_at(&self.stepper, to),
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
