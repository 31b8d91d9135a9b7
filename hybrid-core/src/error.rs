//! Typed errors of the engine. Every error that happens during a run names the time, the mode
//! (as its `Debug` text) and the state.

use thiserror::Error;

/// Where in a run an error happened.
#[derive(Clone, Debug, PartialEq)]
pub struct At {
    /// Simulation time.
    pub t: f64,
    /// The active mode (or sliding motion), as text.
    pub mode: String,
    /// The state.
    pub state: Vec<f64>,
}

impl core::fmt::Display for At {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(
            f,
            "t = {:e}, mode {}, state {:?}",
            self.t, self.mode, self.state
        )
    }
}

/// Everything that can go wrong in a simulation.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum Error {
    /// The initial state has a NaN or infinite component.
    #[error("initial state is not finite: {0}")]
    NonFiniteInitialState(At),
    /// The initial or final time is not finite, or the final time is before the initial time.
    #[error("invalid time span [{t0}, {t_end}]")]
    InvalidTimeSpan {
        /// Initial time.
        t0: f64,
        /// Final time.
        t_end: f64,
    },
    /// A model parameter is NaN or infinite.
    #[error("parameter `{name}` is not finite: {value}")]
    NonFiniteParameter {
        /// Parameter name.
        name: &'static str,
        /// Its value.
        value: f64,
    },
    /// An option is out of range.
    #[error("invalid option `{option}`: {reason}")]
    InvalidOptions {
        /// The option's name.
        option: &'static str,
        /// What is wrong with it.
        reason: String,
    },
    /// A vector field returned NaN or infinity.
    #[error("the field returned a non-finite value at {0}")]
    NonFiniteField(At),
    /// A switching function returned NaN or infinity.
    #[error("switching function {surface} returned a non-finite value at {at}")]
    NonFiniteSurface {
        /// Index of the surface.
        surface: usize,
        /// Where.
        at: At,
    },
    /// A reset map returned a non-finite state.
    #[error("the reset on surface {surface} returned a non-finite state at {at}")]
    NonFiniteReset {
        /// Index of the surface.
        surface: usize,
        /// Where (the state before the reset).
        at: At,
    },
    /// The step size fell below the smallest step the options allow.
    #[error("step size {h:e} underflowed at {at}")]
    StepSizeUnderflow {
        /// The rejected step size.
        h: f64,
        /// Where.
        at: At,
    },
    /// More steps than `Options::max_steps` were needed.
    #[error("step limit {limit} reached at {at}")]
    StepLimit {
        /// The limit.
        limit: usize,
        /// Where.
        at: At,
    },
    /// More events than `Options::max_events` happened, or more than
    /// `Options::max_events_per_instant` at a single instant (an endless chain of events).
    #[error("event limit {limit} reached at {at}")]
    EventLimit {
        /// The limit.
        limit: usize,
        /// Where.
        at: At,
    },
    /// A sliding motion after a jump needs the reset map near the point of contact, but the
    /// model's transition returned no jump there.
    #[error("the reset on surface {surface} is undefined near the sliding state at {at}")]
    ResetUndefined {
        /// Index of the surface.
        surface: usize,
        /// Where.
        at: At,
    },
    /// Sliding on the intersection of surfaces cannot go on: the motion reached a further
    /// region surface while sliding on as many as the engine slides on at once (three), or
    /// the method in use slides on one surface only.
    #[error(
        "sliding on the intersection of surfaces {surfaces:?} cannot go on ({reason}) at {at}"
    )]
    IntersectionSliding {
        /// The surfaces slid along.
        surfaces: Vec<usize>,
        /// What ended it.
        reason: &'static str,
        /// Where.
        at: At,
    },
    /// A jump's reset put the state past the guard it fired on (beyond its zero band, on the
    /// side the crossing led to) and the new field heads back towards the guard, which the new
    /// mode watches in the same direction: the state would recross the guard against that
    /// direction, unseen, and the guard could not fire again (a ball reset below its floor
    /// falls through it). Make the reset land on the guard (`h = 0`) or before it.
    #[error(
        "the reset on surface {surface} lands past its guard (h = {value:e}) and heads back to it, \
         so the guard could not fire again; make the reset land on the guard or before it, at {at}"
    )]
    ResetPastGuard {
        /// Index of the guard.
        surface: usize,
        /// The guard's value at the reset state.
        value: f64,
        /// Where (the state after the reset).
        at: At,
    },
    /// Writing CSV output failed.
    #[error("CSV output failed: {0}")]
    Csv(String),
}

impl From<csv::Error> for Error {
    fn from(e: csv::Error) -> Self {
        Error::Csv(e.to_string())
    }
}
