//! Simulation output: samples, the trajectory with its event log and statistics, CSV export,
//! and the [`Failure`] of a run that ended in an error.

use crate::error::Error;
use crate::event::{Event, EventKind};
use crate::model::State;
use crate::motion::Motion;
use core::fmt::{self, Debug, Display};
use std::io::Write;

/// A point of the trajectory.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample<M, const N: usize> {
    /// Time.
    pub t: f64,
    /// State.
    pub x: State<N>,
    /// Active motion.
    pub motion: Motion<M>,
}

/// Counters of a run.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Stats {
    /// Accepted steps (including steps cut short at an event; a step retried shortened to an
    /// event counts once).
    pub steps_accepted: usize,
    /// Steps rejected by error control.
    pub steps_rejected: usize,
    /// Evaluations of a mode's vector field (a sliding field costs two), including those of
    /// rejected and retried step attempts.
    pub field_evaluations: usize,
    /// Evaluations of a single switching function.
    pub surface_evaluations: usize,
    /// Entries in the event log.
    pub events: usize,
    /// Discrete transitions: events that changed the active motion or reset the state.
    pub mode_switches: usize,
    /// Total time spent in sliding motions.
    pub sliding_time: f64,
}

/// How a run ended.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum Termination<M, const N: usize> {
    /// The final time was reached.
    Completed,
    /// The run stopped at an error: the trajectory of a [`crate::Failure`], which holds the
    /// error.
    Failed,
    /// Events accumulated at `time` (estimated from the geometric decay of the intervals
    /// between the last events) and the model did not say how to continue.
    Zeno {
        /// Estimated accumulation time.
        time: f64,
        /// Surface on which the events accumulate.
        surface: usize,
        /// Mode of those events.
        mode: M,
        /// State at the last event.
        x: State<N>,
    },
}

/// The result of a run.
#[derive(Clone, Debug, PartialEq)]
pub struct Trajectory<M, const N: usize> {
    /// Every accepted step (when `Options::save_steps`), starting with the initial point.
    pub steps: Vec<Sample<M, N>>,
    /// Dense-output samples at `Options::output_times`.
    pub outputs: Vec<Sample<M, N>>,
    /// The event log, in time order.
    pub events: Vec<Event<M, N>>,
    /// Counters.
    pub stats: Stats,
    /// The last point reached.
    pub last: Sample<M, N>,
    /// How the run ended.
    pub termination: Termination<M, N>,
}

fn write_samples<M: Debug, const N: usize, W: Write>(
    samples: &[Sample<M, N>],
    writer: W,
) -> Result<(), Error> {
    let mut w = csv::Writer::from_writer(writer);
    let mut header = vec!["t".to_string(), "motion".to_string()];
    header.extend((0..N).map(|i| format!("x{i}")));
    w.write_record(&header)?;
    for s in samples {
        let mut row = vec![format!("{:e}", s.t), s.motion.to_string()];
        row.extend(s.x.iter().map(|v| format!("{v:e}")));
        w.write_record(&row)?;
    }
    Ok(w.flush()?)
}

impl<M: Copy + Debug, const N: usize> Trajectory<M, N> {
    /// Writes the accepted steps as CSV: `t, motion, x0, …, x{N-1}`.
    pub fn write_steps_csv<W: Write>(&self, writer: W) -> Result<(), Error> {
        write_samples(&self.steps, writer)
    }

    /// Writes the output-time samples as CSV: `t, motion, x0, …, x{N-1}`.
    pub fn write_outputs_csv<W: Write>(&self, writer: W) -> Result<(), Error> {
        write_samples(&self.outputs, writer)
    }

    /// Writes the event log as CSV: `t, surface, kind, before, after, x0, …, x{N-1}`.
    pub fn write_events_csv<W: Write>(&self, writer: W) -> Result<(), Error> {
        let mut w = csv::Writer::from_writer(writer);
        let mut header: Vec<String> = ["t", "surface", "kind", "before", "after"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        header.extend((0..N).map(|i| format!("x{i}")));
        w.write_record(&header)?;
        for e in &self.events {
            let mut row = vec![
                format!("{:e}", e.t),
                e.surface.to_string(),
                e.kind.to_string(),
                e.before.to_string(),
                e.after.to_string(),
            ];
            row.extend(e.x.iter().map(|v| format!("{v:e}")));
            w.write_record(&row)?;
        }
        Ok(w.flush()?)
    }

    /// Events of one kind.
    pub fn events_of(&self, kind: EventKind) -> impl Iterator<Item = &Event<M, N>> {
        self.events.iter().filter(move |e| e.kind == kind)
    }
}

/// A run that ended in an error: the error, and the trajectory up to it (steps, outputs,
/// events and statistics so far; `last` is the last point reached — the error's own `at` may
/// lie inside the step that failed, at a stage or after a reset — and `termination` is
/// [`crate::Termination::Failed`]). Errors found before the run starts (options, time span,
/// parameters, initial state) come with a trajectory that holds the initial point only.
///
/// `Failure` converts into its [`enum@Error`] (`?` into `Result<_, hybrid::Error>`) and is a
/// `std::error::Error` itself.
#[derive(Clone, Debug, PartialEq)]
pub struct Failure<M, const N: usize> {
    /// What went wrong.
    pub error: Error,
    /// The trajectory up to the error.
    pub trajectory: Box<Trajectory<M, N>>,
}

impl<M, const N: usize> Display for Failure<M, N> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} (after {} steps and {} events)",
            self.error,
            self.trajectory.stats.steps_accepted,
            self.trajectory.events.len()
        )
    }
}

impl<M: Debug, const N: usize> std::error::Error for Failure<M, N> {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        Some(&self.error)
    }
}

impl<M, const N: usize> From<Failure<M, N>> for Error {
    fn from(failure: Failure<M, N>) -> Self {
        failure.error
    }
}
