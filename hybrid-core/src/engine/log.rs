//! The event log: appending an event, the limits on events (in all and per instant), and the
//! errors that name the recent events or the surfaces of a motion. Every effect of an event
//! ends here; this file calls nothing else of the engine.

use super::Engine;
use crate::error::{ChainLink, Error, Fault, SurfaceRef};
use crate::event::{Event, EventKind};
use crate::model::Model;
use crate::motion::Motion;
use crate::stepper::Stepper;

/// How many of the last events [`Error::EventLimit`] looks at when the total limit is reached.
pub(super) const CHAIN_WINDOW: usize = 32;

/// The most distinct events [`Error::EventLimit`] names.
const CHAIN_LINKS: usize = 8;

impl<'a, Md, St, const N: usize, const S: usize> Engine<'a, Md, St, N, S>
where
    Md: Model<N, S>,
    St: Stepper<N>,
{
    /// Logs one event per surface of `old` (each with its side before) whose motion changed
    /// from `before` to the current one, all at this instant: slides that ended, then
    /// crossings (a side changed), then slides that began, each in surface order. The first
    /// names the motion before, every one the motion after; all count towards
    /// `max_events_per_instant` when `each_counts`, else only the first (one decision).
    pub(super) fn log_changes(
        &mut self,
        before: Motion<Md::Mode>,
        old: &[(usize, i8)],
        each_counts: bool,
    ) -> Result<(), Fault> {
        let mut changes: Vec<(EventKind, usize)> = Vec::with_capacity(old.len());
        for &(s, side) in old {
            match (before.slides_on(s), self.motion.slides_on(s)) {
                (true, false) => changes.push((EventKind::SlidingEnd, s)),
                (false, true) => changes.push((EventKind::SlidingStart, s)),
                (false, false) if side != self.sides[s] => changes.push((EventKind::Crossing, s)),
                _ => {}
            }
        }
        let rank = |k: EventKind| match k {
            EventKind::SlidingEnd => 0,
            EventKind::Crossing => 1,
            _ => 2,
        };
        changes.sort_by_key(|&(k, s)| (rank(k), s));
        let mut prior = before;
        for (n, (kind, s)) in changes.into_iter().enumerate() {
            self.log_counted(s, kind, prior, each_counts || n == 0)?;
            prior = self.motion;
        }
        Ok(())
    }

    /// Appends an event to the log, enforcing the event limits.
    #[inline]
    pub(super) fn log(
        &mut self,
        surface: usize,
        kind: EventKind,
        before: Motion<Md::Mode>,
    ) -> Result<(), Fault> {
        self.log_counted(surface, kind, before, true)
    }

    /// [`Self::log`], counting the event towards [`Options::max_events_per_instant`] only when
    /// `per_instant`: the events after the first of one decision on many switches (one per
    /// switch whose motion changed) count as that one.
    ///
    /// [`Options::max_events_per_instant`]: crate::Options::max_events_per_instant
    pub(super) fn log_counted(
        &mut self,
        surface: usize,
        kind: EventKind,
        before: Motion<Md::Mode>,
        per_instant: bool,
    ) -> Result<(), Fault> {
        if self.motion != before || kind == EventKind::Jump {
            self.probe.stats.mode_switches += 1;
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
            return Err(Fault::from(
                self.event_limit(self.opt.max_events, CHAIN_WINDOW),
            ));
        }
        if !per_instant {
            return Ok(());
        }
        if (self.t - self.instant).abs() <= self.tol.same_instant(self.t) {
            self.events_at_instant += 1;
            if self.events_at_instant > self.opt.max_events_per_instant {
                let n = self.events_at_instant;
                return Err(Fault::from(
                    self.event_limit(self.opt.max_events_per_instant, n),
                ));
            }
        } else {
            self.instant = self.t;
            self.events_at_instant = 1;
        }
        Ok(())
    }

    /// [`Error::EventLimit`] for `limit`, naming the distinct events among the last `last` of
    /// the log (surface, kind, motion after; in order of first occurrence, at most
    /// [`CHAIN_LINKS`]).
    pub(super) fn event_limit(&self, limit: usize, last: usize) -> Error {
        let mut chain: Vec<ChainLink> = Vec::new();
        let from = self.events.len().saturating_sub(last);
        for e in &self.events[from..] {
            let link = ChainLink {
                surface: SurfaceRef::of(self.probe.model, e.surface),
                kind: e.kind,
                after: e
                    .after
                    .named(|i| self.probe.model.surface_name(i))
                    .to_string(),
            };
            if !chain.contains(&link) && chain.len() < CHAIN_LINKS {
                chain.push(link);
            }
        }
        Error::EventLimit {
            limit,
            at: self.here(),
            chain,
        }
    }

    /// [`Error::IntersectionSliding`] on `surfaces` for `reason`, at the current point.
    pub(super) fn intersection_sliding(&self, surfaces: &[usize], reason: &'static str) -> Error {
        Error::IntersectionSliding {
            surfaces: surfaces
                .iter()
                .map(|&s| SurfaceRef::of(self.probe.model, s))
                .collect(),
            reason,
            at: self.here(),
        }
    }
}
