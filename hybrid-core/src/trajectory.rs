//! Simulation output: samples, the event log, statistics, and CSV export.

use crate::error::Error;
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

/// Kind of an event in the log.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum EventKind {
    /// A region surface crossed transversally: the mode changed, the state is continuous.
    Crossing,
    /// A guarded jump: the state was reset.
    Jump,
    /// Sliding along a surface started (Filippov, or constrained after a jump).
    SlidingStart,
    /// Sliding ended at a tangency (`r` reached 0 or 1, or the guard stopped being pressed).
    SlidingEnd,
    /// Both fields push away from the surface; the engine chose the mode on the positive side.
    Repelling,
    /// Events accumulated (Zeno); the time is the estimated accumulation time.
    Zeno,
}

impl Display for EventKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            EventKind::Crossing => "crossing",
            EventKind::Jump => "jump",
            EventKind::SlidingStart => "sliding start",
            EventKind::SlidingEnd => "sliding end",
            EventKind::Repelling => "repelling",
            EventKind::Zeno => "zeno",
        })
    }
}

/// One entry of the event log.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Event<M, const N: usize> {
    /// Time of the event.
    pub t: f64,
    /// Surface involved.
    pub surface: usize,
    /// What happened.
    pub kind: EventKind,
    /// Motion before.
    pub before: Motion<M>,
    /// Motion after.
    pub after: Motion<M>,
    /// State after the event.
    pub x: State<N>,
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
