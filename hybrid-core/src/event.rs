//! The event log's entries: what happened at a surface, when, and the motions before and
//! after.

use crate::model::State;
use crate::motion::Motion;
use core::fmt::{self, Display};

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
