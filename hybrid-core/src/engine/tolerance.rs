//! The engine's time tolerances, one per job. All derive from the time resolution of events,
//! `τ(t) = event_tol · max(1, |t|)` ([`Options::event_tol`]): the time an event is located
//! to, and the scale below which two instants or a motion's arrival are not told apart.

use crate::options::Options;

/// The time tolerances of a run ([`Options::event_tol`]).
#[derive(Clone, Copy, Debug)]
pub(super) struct Tolerances {
    event_tol: f64,
}

impl Tolerances {
    /// The tolerances of a run with options `opt`.
    #[inline]
    pub(super) fn new(opt: &Options) -> Self {
        Tolerances {
            event_tol: opt.event_tol,
        }
    }

    /// `τ(t) = event_tol · max(1, |t|)`: the time resolution of events at `t`.
    #[inline]
    fn resolution(self, t: f64) -> f64 {
        self.event_tol * t.abs().max(1.0)
    }

    /// The root tolerance in units `θ` of a step `[t, t + h]`: `min(τ(t), τ(t + h)) / h`, the
    /// smaller of `τ` at its ends (the smallest over the step, `max(1, |t|)` being convex). A
    /// crossing located to it is within the tolerance at the event that the tests on the
    /// surface there allow ([`Self::on_surface`]); taken at the end, a long step would locate
    /// a crossing near its start past what those tests accept.
    #[inline]
    pub(super) fn root(self, t: f64, h: f64) -> f64 {
        self.resolution(t).min(self.resolution(t + h)) / h
    }

    /// Two crossings in a step `[t, t + h]` closer than the root tolerance ([`Self::root`],
    /// in units `θ`) are simultaneous: the lower index goes first.
    #[inline]
    pub(super) fn tie(self, t: f64, h: f64) -> f64 {
        self.root(t, h)
    }

    /// A step that would end within `τ(t_end)` of the end of the span takes the rest of it.
    #[inline]
    pub(super) fn end_snap(self, t_end: f64) -> f64 {
        self.resolution(t_end)
    }

    /// Events within `τ(t)` of the first event of an instant belong to that instant (for
    /// [`Options::max_events_per_instant`]).
    #[inline]
    pub(super) fn same_instant(self, t: f64) -> f64 {
        self.resolution(t)
    }

    /// A state is on a surface when it reaches it within a few of this time at its rate:
    /// `τ(t)` (see `on_surface` in `regions.rs`).
    #[inline]
    pub(super) fn on_surface(self, t: f64) -> f64 {
        self.resolution(t)
    }

    /// The time `τ(t)` over which a rate's own change along the flow decides whether the rate
    /// is nonzero or vanishes within the tolerance events are located to (`Engine::contact`).
    #[inline]
    pub(super) fn tangency(self, t: f64) -> f64 {
        self.resolution(t)
    }

    /// An event further than `100 τ(t)` into a step is located again on the step retried to
    /// end just past it, where the interpolant is as accurate as the step.
    #[inline]
    pub(super) fn retry(self, t: f64) -> f64 {
        100.0 * self.resolution(t)
    }

    /// A sign change inside a step that the step's quartic model cannot resolve rejects the
    /// step while it is longer than `10³ τ(t)`; below that it is taken as resolved.
    #[inline]
    pub(super) fn shrink_floor(self, t: f64) -> f64 {
        1e3 * self.resolution(t)
    }

    /// Steps towards a fold of an intersection's weights are bounded while the time to the
    /// fold exceeds `10³ τ(t)` ([`crate::sliding::intersection::fold_step`]).
    #[inline]
    pub(super) fn fold_floor(self, t: f64) -> f64 {
        1e3 * self.resolution(t)
    }

    /// The search for the first point on a surface's side, in a step that starts on the
    /// surface, halves towards the start down to `τ(t)`.
    #[inline]
    pub(super) fn search_floor(self, t: f64) -> f64 {
        self.resolution(t)
    }

    /// The bound a bounce's flight puts on the next step is at least `τ(t)`.
    #[inline]
    pub(super) fn shortest_flight(self, t: f64) -> f64 {
        self.resolution(t)
    }
}
