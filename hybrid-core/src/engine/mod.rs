//! The simulation driver: stepping, event detection and location, transitions, sliding.
//!
//! One loop serves every method. After each accepted step the driver evaluates every
//! switching function at the end of the step and compares its sign with the side the state was
//! on; a watched surface past which the end lies, or which the quartic model of the step
//! (values and rates at the ends, the value at the midpoint) shows dipping past zero inside it
//! (`Search::interior`, in [`detect`]), is located on the dense output by the root finder (for
//! an adaptive method after retrying the step shortened to end just past the event, where the
//! interpolant is as accurate as the step); a step the quartic does not represent is rejected
//! and halved. The earliest event is taken (ties go to the lowest surface index), the step is
//! cut there, the transition is applied at the first point past the crossing, and the state is
//! *settled*: every surface the state sits on is examined with the new field, which decides
//! between crossing, sliding and a further event at the same instant.
//!
//! Finding an event and applying it are separate. [`detect`] is the search over one step: a
//! `Search` reads the run's state at the start of the step and returns what it found,
//! changing nothing of the run. The [`Engine`] is the run's state (this file: its fields and
//! the evaluations at the current point), and applies what was found. Its methods live in
//! one file per job, each calling only the files below it:
//!
//! ```text
//! run         the entry point: checks, the engine for the method, the trajectory
//! step        the run loop, a step's attempt and its acceptance
//! seed        the seed paper's bisection
//! settle      the motion on the surfaces the state sits on
//! transition  what a crossing does
//! jump, slide guarded resets and Zeno (zeno); entering and leaving sliding motions, and
//!             the decision on many switches at once (switches)
//! regions     questions about the model around the point (contact, mode across, sides)
//! log         the event log and its limits, which every effect ends in
//! ```
//!
//! The motions themselves (velocity, stages, exits, projection) are in [`crate::sliding`];
//! the tolerances, one per job, in [`tolerance`].

mod detect;
mod jump;
mod log;
mod regions;
mod run;
mod seed;
mod settle;
mod slide;
mod step;
mod switches;
mod tolerance;
mod transition;
mod zeno;

pub use self::run::simulate;

use self::tolerance::Tolerances;
use self::zeno::Bounces;
use crate::error::Fault;
use crate::eval::{at, Probe};
use crate::event::Event;
use crate::geometry::onto_guard;
use crate::model::{Model, State, Watch};
use crate::motion::Contact;
use crate::motion::{Exits, Motion, MAX_SURFACES};
use crate::options::Options;
use crate::sliding::filippov::FilippovEnd;
use crate::sliding::{exits_at, motion_eval, motion_velocity, project};
use crate::stepper::control;
use crate::stepper::Stepper;
use crate::trajectory::{Sample, Termination};

/// A function watched for sign changes over a step.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Watched {
    /// Switching function `i`.
    Surface(usize),
    /// Exit function `k` of the sliding motion (two per surface slid along).
    Exit(usize),
}

/// The state of one run: the time, state and motion, the values of every watched function at
/// `(t, x)`, the output so far, and the bookkeeping of events at one instant and of Zeno.
struct Engine<'a, Md, St, const N: usize, const S: usize>
where
    Md: Model<N, S>,
{
    /// The model, evaluated counted and checked.
    probe: Probe<'a, Md, N, S>,
    /// The run's options.
    opt: &'a Options,
    /// The time tolerances, one per job.
    tol: Tolerances,
    /// The integrator, holding the last attempted step for its dense output.
    stepper: St,
    /// The end of the span.
    t_end: f64,
    /// The current time and state.
    t: f64,
    x: State<N>,
    /// Velocity of the motion at `(t, x)`.
    f: State<N>,
    /// What moves the state now.
    motion: Motion<Md::Mode>,
    /// Side (`±1`) of each surface the state is on.
    sides: [i8; S],
    /// Switching-function values at `(t, x)`.
    hs: [f64; S],
    /// Rates of watched switching functions at `(t, x)` (0 for unwatched ones).
    rates: [f64; S],
    /// Exit-function values of the sliding motion at `(t, x)`.
    exits: Exits,
    /// The accepted steps (with [`Options::save_steps`]).
    steps: Vec<Sample<Md::Mode, N>>,
    /// The dense-output samples at [`Options::output_times`].
    outputs: Vec<Sample<Md::Mode, N>>,
    /// Index of the next output time to emit.
    next_output: usize,
    /// The event log.
    events: Vec<Event<Md::Mode, N>>,
    /// The time of the current instant's first event, and how many events it has had (for
    /// [`Options::max_events_per_instant`]).
    instant: f64,
    events_at_instant: usize,
    /// Per surface: the jumps so far (last time, interval, shrinking count, rebound rate).
    zeno: [Bounces; S],
    /// How the run ended (a Zeno accumulation sets it before the end of the span).
    termination: Termination<Md::Mode, N>,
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
            probe: Probe::new(model),
            opt,
            tol: Tolerances::new(opt),
            stepper,
            t_end,
            t: t0,
            x: x0,
            f: State::zeros(),
            motion: Motion::Mode(mode),
            sides: [0; S],
            hs: [0.0; S],
            rates: [0.0; S],
            exits: [f64::INFINITY; 2 * MAX_SURFACES],
            steps: Vec::new(),
            outputs: Vec::new(),
            next_output: 0,
            events: Vec::new(),
            instant: f64::NAN,
            events_at_instant: 0,
            zeno: [Bounces::default(); S],
            termination: Termination::Completed,
            retrying: false,
            bounce: f64::INFINITY,
        }
    }

    fn here(&self) -> crate::error::At {
        at(self.probe.model, self.t, &self.motion, &self.x)
    }

    /// Switching function `i` at the current point.
    fn surface_here(&mut self, i: usize) -> Result<f64, Fault> {
        self.probe.surface(&self.motion, i, self.t, &self.x)
    }

    /// Switching function `i` at `(t, x)`, counted and checked.
    fn surface(&mut self, i: usize, t: f64, x: &State<N>) -> Result<f64, Fault> {
        self.probe.surface(&self.motion, i, t, x)
    }

    /// The surface a sliding motion slides along.
    fn sliding_surface(&self) -> Option<usize> {
        self.motion.sliding_surface()
    }

    /// Whether surface `i` is watched for crossings in the current motion.
    fn watch(&self, i: usize) -> Watch {
        self.motion.watch(self.probe.model, i)
    }

    /// Hairer's starting step for the current motion ([`control::initial_step`]).
    fn initial_step(&mut self) -> Result<f64, Fault> {
        let (probe, motion) = (&mut self.probe, self.motion);
        control::initial_step(
            (self.t, &self.x, &self.f),
            self.t_end,
            self.opt,
            self.stepper.order(),
            motion.degrees_of_freedom(N),
            |t, x| motion_velocity(probe, motion, t, x),
        )
    }

    /// Recomputes the velocity, switching functions, rates and exit values at `(t, x)`.
    fn refresh(&mut self) -> Result<(), Fault> {
        let (f, point) = motion_eval(&mut self.probe, self.motion, self.t, &self.x)?;
        self.f = f;
        let (t, x) = (self.t, self.x);
        for i in 0..S {
            self.hs[i] = self.surface(i, t, &x)?;
            self.rates[i] = if self.watch(i) == Watch::Ignore {
                0.0
            } else {
                self.probe.rate(self.motion.base_mode(), i, t, &x, &f)?
            };
        }
        self.exits = exits_at(&mut self.probe, self.motion, t, &x, point.as_ref())?;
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
            if let Motion::Constrained(Contact { surface, .. }) = self.motion {
                let hv = self.probe.model.surface(surface, to, &x);
                x = onto_guard(&mut self.probe, surface, to, &x, hv);
            }
            self.outputs.push(Sample {
                t: to,
                x,
                motion: self.motion,
            });
            self.next_output += 1;
        }
    }

    /// Projects a sliding state back onto its surfaces ([`crate::sliding::project`]) and says
    /// whether the state moved; `known`, the surface value and Filippov point already
    /// evaluated at the current state.
    fn project(&mut self, known: Option<(f64, FilippovEnd<N>)>) -> Result<bool, Fault> {
        let scale = (self.opt.atol, self.opt.rtol);
        project(
            &mut self.probe,
            self.motion,
            self.t,
            &mut self.x,
            scale,
            known,
        )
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
