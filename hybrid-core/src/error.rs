//! Typed errors of the engine. Every error that happens during a run names the time, the
//! motion (modes by their `Debug` text, surfaces by name where the model names them) and the
//! state; [`crate::Failure`] carries it together with the trajectory up to it.

use crate::event::EventKind;
use crate::model::Model;
use core::fmt::{self, Debug, Display};
use std::sync::Arc;
use thiserror::Error;

/// An [`Error`](enum@Error) behind one pointer: the error type inside the engine. A `Result`
/// of a value and a `Fault` is one word larger than the value (a `Result<f64, Fault>` comes
/// back in two registers), where one that carried the error inline would take the size of its
/// largest variant and go through memory on every return of the hot path.
/// [`crate::simulate`] hands the error itself to the user.
#[derive(Debug)]
pub(crate) struct Fault(Box<Error>);

impl From<Error> for Fault {
    #[cold]
    #[inline(never)]
    fn from(error: Error) -> Self {
        Fault(Box::new(error))
    }
}

impl Fault {
    /// The error.
    pub(crate) fn error(&self) -> &Error {
        &self.0
    }

    /// The error, unboxed.
    pub(crate) fn into_error(self) -> Error {
        *self.0
    }
}

/// A switching surface as errors name it: its index and, when the model names its surfaces
/// ([`Model::surface_name`]), its name.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct SurfaceRef {
    /// Index of the surface.
    pub index: usize,
    /// Its name, if the model has one.
    pub name: Option<&'static str>,
}

impl SurfaceRef {
    /// Surface `index` of `model`, with its name.
    pub fn of<Md, const N: usize, const S: usize>(model: &Md, index: usize) -> Self
    where
        Md: Model<N, S> + ?Sized,
    {
        SurfaceRef {
            index,
            name: model.surface_name(index),
        }
    }
}

impl Display for SurfaceRef {
    /// `` `floor` (surface 0) ``, or `surface 0` without a name.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.name {
            Some(name) => write!(f, "`{name}` (surface {})", self.index),
            None => write!(f, "surface {}", self.index),
        }
    }
}

/// Where in a run an error happened.
#[derive(Clone, Debug, PartialEq)]
pub struct At {
    /// Simulation time.
    pub t: f64,
    /// The active mode (or sliding motion), as text: [`crate::Motion`]'s `Display` with the surfaces
    /// named by [`Model::surface_name`].
    pub mode: String,
    /// The state.
    pub state: Vec<f64>,
}

/// One event of the chain that reached [`Error::EventLimit`]: the surface, what happened and
/// the motion it led to.
#[derive(Clone, Debug, PartialEq)]
pub struct ChainLink {
    /// The surface of the event.
    pub surface: SurfaceRef,
    /// What happened.
    pub kind: EventKind,
    /// The motion after the event, as text (as in [`At::mode`]).
    pub after: String,
}

impl Display for ChainLink {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} on {} to {}", self.kind, self.surface, self.after)
    }
}

/// `items` displayed and joined by `separator`, for messages.
fn joined<T: Display>(items: &[T], separator: &str) -> String {
    let texts: Vec<String> = items.iter().map(T::to_string).collect();
    texts.join(separator)
}

impl Display for At {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "t = {:e}, mode {}, state {:?}",
            self.t, self.mode, self.state
        )
    }
}

/// Everything that can go wrong in a simulation.
///
/// The variants carry their payload inline, so that an error is matched on directly
/// (`Err(Failure { error: Error::EventLimit { chain, .. }, .. })`). Inside a run the engine
/// passes errors behind one pointer, so its hot path returns register-sized results; the
/// error is unboxed once, when the run ends. Where it reaches the user it travels with the
/// trajectory ([`crate::Failure`], the trajectory boxed) or from a cold call (the CSV
/// writers, [`crate::Options::validate`]).
#[derive(Clone, Debug, Error, PartialEq)]
#[non_exhaustive]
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
    #[error("the switching function of {surface} returned a non-finite value at {at}")]
    NonFiniteSurface {
        /// The surface.
        surface: SurfaceRef,
        /// Where.
        at: At,
    },
    /// A switching function is identically zero around the initial point (zero there and at
    /// probes around it in every state component and in `t`): it separates nothing, so no
    /// region lies on either side of it and no crossing of it can be located.
    #[error(
        "the switching function of {surface} is identically zero around the initial point, so \
         it separates nothing; give it an expression that changes sign there, at {at}"
    )]
    IdenticallyZeroSurface {
        /// The surface.
        surface: SurfaceRef,
        /// The initial point.
        at: At,
    },
    /// A reset map returned a non-finite state.
    #[error("the reset on {surface} returned a non-finite state at {at}")]
    NonFiniteReset {
        /// The surface.
        surface: SurfaceRef,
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
    #[error(
        "event limit {limit} reached at {at}; the last events alternate between: {}",
        joined(chain, "; ")
    )]
    EventLimit {
        /// The limit.
        limit: usize,
        /// Where.
        at: At,
        /// The distinct events among the last ones (at the instant, for the limit per
        /// instant), in the order they first occur: which surfaces and motions alternated.
        chain: Vec<ChainLink>,
    },
    /// A contact after a jump needs the reset map near the point of contact (for its impact
    /// direction, the column of `DR − I` that moves the constraint most), but the model's
    /// transition returned no jump there: a guard that fails along the contact, for instance.
    /// Declaring the jump's impact direction (`impact { … }` in `model!`, or
    /// [`crate::Model::impact_direction`]) spares the engine the reset there.
    #[error(
        "the reset on {surface} is undefined near the contact state at {at} (declare the \
         jump's impact direction)"
    )]
    ResetUndefined {
        /// The surface.
        surface: SurfaceRef,
        /// Where.
        at: At,
    },
    /// Sliding on the intersection of surfaces cannot go on: the motion reached a further
    /// region surface while sliding on as many as the engine slides on at once (three), the
    /// method in use slides on one surface only, or the sliding on two surfaces ended where no
    /// motion leaving their corner is consistent with the fields around it.
    #[error(
        "sliding on the intersection of {} cannot go on ({reason}) at {at}",
        joined(surfaces, ", ")
    )]
    IntersectionSliding {
        /// The surfaces slid along.
        surfaces: Vec<SurfaceRef>,
        /// What ended it.
        reason: &'static str,
        /// Where.
        at: At,
    },
    /// Sliding on a surface reached a *two-fold*: both fields are tangent to the surface at
    /// once (`|∇h · f| ≤ 10⁻⁶ ‖∇h‖ ‖f‖` for both, ∞-norms), where Filippov's sliding field
    /// is `0/0`. Forward solutions through a two-fold are typically not unique (Jeffrey and
    /// Colombo, *SIAM J. Appl. Dyn. Syst.* 8, 2009): the state may leave into either region
    /// or slide on along the repelling side; the engine does not choose one.
    #[error(
        "sliding on {surface} reached a two-fold (both fields tangent to it), where the \
         continuation is not unique, at {at}"
    )]
    TwoFold {
        /// The surface slid along.
        surface: SurfaceRef,
        /// Where.
        at: At,
    },
    /// A jump's reset put the state past the guard it fired on (beyond its zero band, on the
    /// side the crossing led to) and the new field heads back towards the guard, which the new
    /// mode watches in the same direction: the state would recross the guard against that
    /// direction, unseen, and the guard could not fire again (a ball reset below its floor
    /// falls through it). Make the reset land on the guard (`h = 0`) or before it.
    #[error(
        "the reset on {surface} lands past its guard (h = {value:e}) and heads back to it, \
         so the guard could not fire again; make the reset land on the guard or before it, at {at}"
    )]
    ResetPastGuard {
        /// The guard.
        surface: SurfaceRef,
        /// The guard's value at the reset state.
        value: f64,
        /// Where (the state after the reset).
        at: At,
    },
    /// Writing CSV output failed; the writer's error is the source.
    #[error("CSV output failed: {0}")]
    Csv(#[source] CsvError),
}

/// The error a CSV writer returned ([`Error::Csv`]), kept whole: its message is this error's,
/// and it is the [`source`](std::error::Error::source) (an I/O error of the writer, or the
/// `csv` crate's). Shared, so that [`enum@Error`] stays `Clone`; equal when it is the same
/// error or has the same message.
#[derive(Clone, Debug)]
pub struct CsvError(Arc<dyn std::error::Error + Send + Sync + 'static>);

impl CsvError {
    /// The writer's error.
    pub fn inner(&self) -> &(dyn std::error::Error + Send + Sync + 'static) {
        &*self.0
    }
}

impl Display for CsvError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        Display::fmt(&self.0, f)
    }
}

impl std::error::Error for CsvError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        Some(&*self.0)
    }
}

impl PartialEq for CsvError {
    fn eq(&self, other: &Self) -> bool {
        Arc::ptr_eq(&self.0, &other.0) || self.0.to_string() == other.0.to_string()
    }
}

impl From<std::io::Error> for Error {
    fn from(e: std::io::Error) -> Self {
        Error::Csv(CsvError(Arc::new(e)))
    }
}

impl From<csv::Error> for Error {
    fn from(e: csv::Error) -> Self {
        Error::Csv(CsvError(Arc::new(e)))
    }
}
