//! Finding the first event of an accepted step: the sign changes of the watched switching
//! and exit functions over the step's dense output, the interior extrema that hide a pair of
//! crossings, and the root of the earliest.

use super::tolerance::Tolerances;
use super::{Engine, Watched};
use crate::error::Fault;
use crate::eval::Probe;
use crate::geometry::exact_rate_derivative;
use crate::model::{Direction, Model, State, Watch};
use crate::motion::{Exits, Motion, MAX_SURFACES};
use crate::options::Options;
use crate::root::narrow;
use crate::sliding::{exit_values, known_exits, motion_eval, StageEnd};
use crate::stepper::Stepper;

/// What [`Search::interior`] found of a switching function inside a step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) enum Interior {
    /// It stays on its side.
    Clear,
    /// At `(θ, h)` it is past zero.
    Past(f64, f64),
    /// The step is too long to tell.
    Unresolved,
}

/// The quartic in `θ ∈ [0, 1]` with values `g₀`, `g₁` and derivatives `s₀`, `s₁` at the ends
/// and the value `g_m` at `θ = ½`: `p(θ) + c θ²(1 − θ)²`, `p` the cubic Hermite interpolant
/// of the ends, `c = 16 (g_m − p(½))`.
struct Quartic {
    /// The coefficients `a₀..a₄` of `q(θ) = Σ aₖ θᵏ`.
    a: [f64; 5],
    /// `g_m − p(½)`.
    correction: f64,
}

impl Quartic {
    pub(super) fn new(ends: [f64; 4], gm: f64) -> Self {
        let [g0, g1, s0, s1] = ends;
        let correction = gm - (0.5 * (g0 + g1) + 0.125 * (s0 - s1));
        let c = 16.0 * correction;
        Quartic {
            a: [
                g0,
                s0,
                -3.0 * g0 - 2.0 * s0 + 3.0 * g1 - s1 + c,
                2.0 * g0 + s0 - 2.0 * g1 + s1 - 2.0 * c,
                c,
            ],
            correction,
        }
    }

    pub(super) fn at(&self, theta: f64) -> f64 {
        let a = self.a;
        (((a[4] * theta + a[3]) * theta + a[2]) * theta + a[1]) * theta + a[0]
    }

    /// `q''(θ)`.
    pub(super) fn curvature(&self, theta: f64) -> f64 {
        let a = self.a;
        (12.0 * a[4] * theta + 6.0 * a[3]) * theta + 2.0 * a[2]
    }

    /// `(θ, q(θ))` at the least of the minima of `q` inside `(0, 1)`: the sign changes of `q'`
    /// from negative to positive between the points `k/32`, narrowed by bisection.
    fn least_minimum(&self) -> Option<(f64, f64)> {
        let a = self.a;
        let slope = |t: f64| ((4.0 * a[4] * t + 3.0 * a[3]) * t + 2.0 * a[2]) * t + a[1];
        let mut best: Option<(f64, f64)> = None;
        let mut prev = (0.0, slope(0.0));
        for k in 1..=32 {
            let theta = f64::from(k) / 32.0;
            let next = (theta, slope(theta));
            if prev.1 < 0.0 && (next.1 > 0.0 || (next.1 == 0.0 && k < 32)) {
                let (mut lo, mut hi) = (prev.0, next.0);
                for _ in 0..40 {
                    let mid = 0.5 * (lo + hi);
                    if slope(mid) < 0.0 {
                        lo = mid;
                    } else {
                        hi = mid;
                    }
                }
                let m = (hi, self.at(hi));
                if best.is_none_or(|b| m.1 < b.1) {
                    best = Some(m);
                }
            }
            prev = next;
        }
        best
    }
}

/// Whether a watched function whose value times the side it should have before a crossing is
/// `g0` at the start of a step and `g1` at its end has crossed zero by the end: it is past
/// zero (`g1 < 0`), or it reached zero from the side (`g1 = 0 < g0`). A function that stays at
/// zero (`g0 = g1 = 0`: a state at rest on the surface, or a flow along it) has not crossed.
fn crossed(g0: f64, g1: f64) -> bool {
    g1 < 0.0 || (g1 == 0.0 && g0 > 0.0)
}

/// The values at the end of an accepted step `[t, t₁]`, which become the run's at `t₁` when
/// the step has no event.
pub(super) struct StepEnd<const N: usize, const S: usize> {
    /// The motion's velocity at the end.
    pub f1: State<N>,
    /// What the last stage kept of a sliding velocity there.
    pub point: Option<StageEnd<N>>,
    /// The switching functions there.
    pub h1: [f64; S],
    /// The rates of the watched ones (0 for the others).
    pub r1: [f64; S],
    /// The exit functions of the sliding motion.
    pub e1: Exits,
}

/// What the search over an accepted step found ([`Search::run`]).
pub(super) enum Found<const N: usize, const S: usize> {
    /// A watched function whose course inside the step the step's quartic model does not
    /// resolve ([`Interior::Unresolved`]): the step is to be shortened.
    Unresolved,
    /// The values at the end of the step, and its earliest event, if any: `(θ, the watched
    /// function, the direction of its crossing)`.
    Searched {
        end: StepEnd<N, S>,
        earliest: Option<(f64, Watched, Direction)>,
    },
}

impl<'a, Md, St, const N: usize, const S: usize> Engine<'a, Md, St, N, S>
where
    Md: Model<N, S>,
    St: Stepper<N>,
{
    /// The search over the step just attempted ([`Search::run`]), from the run's state at the
    /// start of the step.
    #[inline(always)]
    pub(super) fn search(
        &mut self,
        t1: f64,
        h: f64,
        x1: &State<N>,
        stage_end: Option<(State<N>, Option<StageEnd<N>>)>,
    ) -> Result<Found<N, S>, Fault> {
        Search {
            probe: &mut self.probe,
            stepper: &self.stepper,
            opt: self.opt,
            tol: self.tol,
            motion: self.motion,
            t: self.t,
            x: &self.x,
            f: &self.f,
            sides: &self.sides,
            hs: &self.hs,
            rates: &self.rates,
            exits: &self.exits,
            dense: None,
        }
        .run(t1, h, x1, stage_end)
    }
}

/// What the search over one step reads of the run: its state at the start of the step
/// (time, state, velocity, motion, sides, and the values, rates and exit values there), the
/// options and the stepper's dense output. It changes nothing of the run: the probe's
/// evaluation counts (and, sliding on held switches, the probe's kept factorisation of their
/// matrix) and its own cache of the last dense-output point are all it writes.
pub(super) struct Search<'s, 'a, Md, St, const N: usize, const S: usize>
where
    Md: Model<N, S>,
{
    probe: &'s mut Probe<'a, Md, N, S>,
    stepper: &'s St,
    opt: &'a Options,
    tol: Tolerances,
    motion: Motion<Md::Mode>,
    t: f64,
    x: &'s State<N>,
    f: &'s State<N>,
    sides: &'s [i8; S],
    hs: &'s [f64; S],
    rates: &'s [f64; S],
    exits: &'s Exits,
    /// The last dense-output point of the step, `(θ, x)`: several watched functions are often
    /// evaluated at the same `θ`.
    dense: Option<(f64, State<N>)>,
}

impl<'s, 'a, Md, St, const N: usize, const S: usize> Search<'s, 'a, Md, St, N, S>
where
    Md: Model<N, S>,
    St: Stepper<N>,
{
    /// The search over the step just attempted, `[t, t₁]` of size `h` ending at `x₁` (with
    /// the last stage's velocity, when the stepper has it): the values at its end, the points
    /// inside it past a surface ([`Self::interior`]) and its earliest event. The step loop
    /// applies what it found (`Engine::advance`).
    #[inline(always)]
    fn run(
        mut self,
        t1: f64,
        h: f64,
        x1: &State<N>,
        stage_end: Option<(State<N>, Option<StageEnd<N>>)>,
    ) -> Result<Found<N, S>, Fault> {
        let (f1, point) = match stage_end {
            Some(e) => e,
            None => motion_eval(self.probe, self.motion, t1, x1)?,
        };
        let mut h1 = [0.0; S];
        let mut r1 = [0.0; S];
        let mut watched = [Watch::Ignore; S];
        for i in 0..S {
            h1[i] = self.probe.surface(&self.motion, i, t1, x1)?;
            watched[i] = self.motion.watch(self.probe.model, i);
            if watched[i] != Watch::Ignore {
                r1[i] = self.probe.rate(self.motion.base_mode(), i, t1, x1, &f1)?;
            }
        }
        let e1 = match known_exits(self.motion, point.as_ref()) {
            Some(e) => e,
            None => exit_values(self.probe, self.motion, t1, x1)?,
        };

        // Points inside the step past a surface, before its end.
        let mut dips = [None; S];
        if self.opt.locate_events {
            for i in 0..S {
                let side = f64::from(self.sides[i]);
                let (g0, g1) = (side * self.hs[i], side * h1[i]);
                let (s0, s1) = (side * self.rates[i] * h, side * r1[i] * h);
                // On the surface at the start and leaving it to its side (a rebound), a dip
                // back past it inside the step is as possible as from the side itself.
                if watched[i] == Watch::Ignore || g0 < 0.0 || (g0 == 0.0 && s0 <= 0.0) {
                    continue;
                }
                match self.interior(i, h, side, [g0, g1, s0, s1], (t1, x1, &f1))? {
                    Interior::Clear => {}
                    Interior::Past(theta, g) => dips[i] = Some((theta, g)),
                    Interior::Unresolved => {
                        if self.stepper.adaptive() && h > self.tol.shrink_floor(self.t) {
                            return Ok(Found::Unresolved);
                        }
                    }
                }
            }
        }
        // The earliest event in the step: (θ, watched function, direction of crossing).
        let earliest = if self.may_have_event(&watched, &h1, &dips, &e1) {
            self.earliest_event(h, &watched, &h1, &dips, &e1)?
        } else {
            None
        };
        Ok(Found::Searched {
            end: StepEnd {
                f1,
                point,
                h1,
                r1,
                e1,
            },
            earliest,
        })
    }

    /// Value of a watched function on the dense output at `θ` of a step from `t` of size `h`.
    fn watched_at(&mut self, w: Watched, t: f64, h: f64, theta: f64) -> Result<f64, Fault> {
        let x = match self.dense {
            Some((th, x)) if th == theta => x,
            _ => {
                let x = self.stepper.interpolate(theta);
                self.dense = Some((theta, x));
                x
            }
        };
        let tt = t + theta * h;
        match w {
            Watched::Surface(i) => self.probe.surface(&self.motion, i, tt, &x),
            Watched::Exit(k) => Ok(exit_values(self.probe, self.motion, tt, &x)?[k]),
        }
    }

    /// Looks for the earliest sign change of `w` in the step `[t, t+h]` after `θ₀`, given its
    /// values `g0` at `θ₀` (`from = (θ₀, g0)`) and `g1` at the end, the sign `side` it should have before a
    /// crossing, and a point `(θ, g)` inside the step where it is known to be past zero
    /// (`g · side ≤ 0`; found by [`Self::interior`]), if any. Returns `θ` of the first point
    /// past the crossing.
    fn locate(
        &mut self,
        w: Watched,
        h: f64,
        (theta0, g0): (f64, f64),
        g1: f64,
        side: f64,
        inside: Option<(f64, f64)>,
    ) -> Result<Option<f64>, Fault> {
        let t = self.t;
        let inside = inside.filter(|&(theta, g)| theta > theta0 && g * side <= 0.0);
        let past = crossed(g0 * side, g1 * side);
        if !past && inside.is_none() {
            return Ok(None);
        }
        let (mut a, mut ga, mut b, mut gb) = match inside {
            Some((theta, g)) => (theta0, g0, theta, g),
            None => (theta0, g0, 1.0, g1),
        };
        if g0 * side <= 0.0 {
            // The step starts on the surface (on the wrong side by rounding): find the first
            // point on `side` — at the start, or by halving towards the start from the first
            // sample — then the first sample past it.
            let k = self.opt.double_crossing_samples;
            let first = theta0 + (1.0 - theta0) / k as f64;
            let mut start = (g0 * side > 0.0).then_some((theta0, g0));
            let mut theta = first;
            while start.is_none() && (theta - theta0) * h > self.tol.search_floor(t) {
                let g = self.watched_at(w, t, h, theta)?;
                if g * side > 0.0 {
                    start = Some((theta, g));
                }
                theta = theta0 + 0.5 * (theta - theta0);
            }
            let Some((mut pa, mut pg)) = start else {
                // The excursion to `side` is shorter than the event tolerance, but the end is
                // past the surface: the crossing happens at the start.
                return Ok(past.then_some(theta0));
            };
            // A point past the surface inside the step after the excursion began (a dip the
            // quartic model found) closes the bracket; otherwise the samples are searched.
            let mut found = inside
                .filter(|&(theta, _)| theta > pa)
                .map(|(theta, g)| (pa, pg, theta, g));
            for j in (1..=k).take_while(|_| found.is_none()) {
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
        let tol = self.tol.root(self.t, h);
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

    /// Whether switching function `i`, on its side at the start of the step of size `h` (or on
    /// the surface and leaving it to that side: `ends = [g₀, g₁, s₀, s₁]`, its values times
    /// `side`, `g₀ > 0` or `g₀ = 0 < s₀`, and its rates times `side · h`, the derivatives in
    /// `θ`), is past zero somewhere inside it before the end.
    ///
    /// Along the dense output `g(θ)` is modelled by the quartic `q` that matches the values
    /// and rates at both ends and the value `g(½)` at the midpoint: the cubic Hermite
    /// interpolant `p` plus `16 (g(½) − p(½)) θ²(1 − θ)²`. For a surface affine in the state
    /// and independent of `t`, `q` is `g` on Dormand–Prince's quartic dense output exactly.
    /// `θ*` is the least interior minimum of `q` (or, without one, the quarter point next to
    /// the lower end). `g` is taken to stay positive when `q(θ*)` exceeds twice the quartic
    /// correction `|g(½) − p(½)|`; otherwise `g` is evaluated at `θ*`, `¼` and `¾`: past zero
    /// at one of them, it is [`Interior::Past`] there (the earliest); positive but more than
    /// half its value away from `q` at one, the quartic does not represent `g` over the step
    /// and the step must be shortened ([`Interior::Unresolved`]). So must it where `q`'s
    /// curvature at an end is off `g`'s by enough to hide a dip below its least value
    /// ([`Self::curvature_hides`]): a guard that oscillates inside a long step (a cam under a
    /// free flight) can match the quartic at every sample.
    pub(super) fn interior(
        &mut self,
        i: usize,
        h: f64,
        side: f64,
        ends: [f64; 4],
        end: (f64, &State<N>, &State<N>),
    ) -> Result<Interior, Fault> {
        let w = Watched::Surface(i);
        let t = self.t;
        let gm = side * self.watched_at(w, t, h, 0.5)?;
        if gm <= 0.0 {
            return Ok(Interior::Past(0.5, side * gm));
        }
        let q = Quartic::new(ends, gm);
        let (theta, qmin) = match q.least_minimum() {
            Some(m) => m,
            // No minimum inside: the quarter next to the lower end.
            None => {
                let theta = if ends[0] < ends[1] { 0.25 } else { 0.75 };
                (theta, q.at(theta))
            }
        };
        if qmin > 2.0 * q.correction.abs() {
            return Ok(if self.curvature_hides(i, h, side, &q, qmin, end)? {
                Interior::Unresolved
            } else {
                Interior::Clear
            });
        }
        // Check the quartic where it dips and at the quarter points (away from the midpoint,
        // where it matches by construction).
        let mut unresolved = false;
        let mut checks = [theta, 0.25, 0.75];
        checks.sort_by(f64::total_cmp);
        for theta in checks {
            let g = side * self.watched_at(w, t, h, theta)?;
            if g <= 0.0 {
                return Ok(Interior::Past(theta, side * g));
            }
            unresolved |= (g - q.at(theta)).abs() > 0.5 * g;
        }
        Ok(
            if unresolved || self.curvature_hides(i, h, side, &q, qmin, end)? {
                Interior::Unresolved
            } else {
                Interior::Clear
            },
        )
    }

    /// Whether the quartic `q` of guard `i` over a step of size `h` (ending at `end`: time,
    /// state, field) misses `g`'s curvature `g'' = side · h² d²h/dt²` at either end by more
    /// than `8 margin`, `margin` its least value inside: the error `g − q` vanishes with its
    /// slope at both ends and at the midpoint, so a curvature error `δ` at an end bends it by
    /// about `δ/32` before the quarter point, and by more than the margin the quartic leaves.
    /// Checked in a mode's own flow, on guards whose exact `d²h/dt²` the model gives
    /// ([`Model::rate_derivative`]); elsewhere a difference of it would cost more than the
    /// step.
    fn curvature_hides(
        &mut self,
        i: usize,
        h: f64,
        side: f64,
        q: &Quartic,
        margin: f64,
        (t1, x1, f1): (f64, &State<N>, &State<N>),
    ) -> Result<bool, Fault> {
        let Motion::Mode(mode) = self.motion else {
            return Ok(false);
        };
        let (t0, x0, f0) = (self.t, *self.x, *self.f);
        for (theta, t, x, f) in [(0.0, t0, &x0, &f0), (1.0, t1, x1, f1)] {
            let Some(kappa) = exact_rate_derivative(self.probe, mode, i, (t, 1.0), x, f) else {
                return Ok(false);
            };
            if (side * h * h * kappa - q.curvature(theta)).abs() > 8.0 * margin.max(0.0) {
                return Ok(true);
            }
        }
        Ok(false)
    }

    /// Whether a crossing of `w` at `θ` comes before `best`: earlier by more than the event
    /// tolerance, or within it and of a lower index (surfaces by index, then exit functions).
    fn earlier(
        &self,
        theta: f64,
        w: Watched,
        best: Option<(f64, Watched, Direction)>,
        h: f64,
    ) -> bool {
        let index = |w: Watched| match w {
            Watched::Surface(i) => i,
            Watched::Exit(k) => S + k,
        };
        match best {
            None => true,
            Some((b, bw, _)) => {
                let tol = self.tol.tie(self.t, h);
                theta < b - tol || (theta <= b + tol && index(w) < index(bw))
            }
        }
    }

    /// Whether a watched function can have an event in the step that ends with switching
    /// function values `h1` and exit values `e1` (`watched`: each surface's watch in the
    /// current motion; `dips`: points inside the step past a surface, [`Self::interior`]): a
    /// watched surface past which the end lies or which was reached and left inside the step,
    /// or an exit function that is not positive at the end. Only then is the step searched
    /// ([`Self::earliest_event`]); most steps have none of these.
    pub(super) fn may_have_event(
        &self,
        watched: &[Watch; S],
        h1: &[f64; S],
        dips: &[Option<(f64, f64)>; S],
        e1: &Exits,
    ) -> bool {
        let surfaces = (0..S).any(|i| {
            let side = f64::from(self.sides[i]);
            watched[i] != Watch::Ignore
                && (crossed(self.hs[i] * side, h1[i] * side) || dips[i].is_some())
        });
        surfaces || (self.motion.is_sliding() && e1.iter().any(|&e| e <= 0.0))
    }

    /// The earliest event in the step of size `h` from the current point to the end values
    /// `h1`, `e1` (`watched` as for [`Self::may_have_event`]; `dips[i]`, a point inside the step
    /// past surface `i`, from [`Self::interior`]): `(θ, watched function, direction of
    /// crossing)`.
    pub(super) fn earliest_event(
        &mut self,
        h: f64,
        watched: &[Watch; S],
        h1: &[f64; S],
        dips: &[Option<(f64, f64)>; S],
        e1: &Exits,
    ) -> Result<Option<(f64, Watched, Direction)>, Fault> {
        let mut earliest: Option<(f64, Watched, Direction)> = None;
        // The plain sign change with the earliest secant estimate goes first, so that the
        // others are mostly dismissed by one evaluation at its crossing (below).
        let first = (0..S)
            .filter(|&i| {
                let side = f64::from(self.sides[i]);
                watched[i] != Watch::Ignore && self.hs[i] * side > 0.0 && h1[i] * side <= 0.0
            })
            .map(|i| (self.hs[i] / (self.hs[i] - h1[i]), i))
            .min_by(|a, b| a.0.total_cmp(&b.0))
            .map(|(_, i)| i);
        let candidates = first
            .map(Watched::Surface)
            .into_iter()
            .chain((0..S).filter(|&i| Some(i) != first).map(Watched::Surface))
            .chain((0..2 * MAX_SURFACES).map(Watched::Exit));
        for w in candidates {
            let (g0, g1, side, dip, dir) = match w {
                Watched::Surface(i) => {
                    let watch = watched[i];
                    if watch == Watch::Ignore {
                        continue;
                    }
                    let side = f64::from(self.sides[i]);
                    let dir = if side > 0.0 {
                        Direction::Falling
                    } else {
                        Direction::Rising
                    };
                    let dip = dips[i];
                    if !watch.admits(dir) {
                        // Only the return crossing of an excursion can be an event: locate
                        // the unwatched crossing first, then the watched one after it.
                        if !(dip.is_some() && self.opt.locate_events) {
                            continue;
                        }
                        let Some(theta1) =
                            self.locate(w, h, (0.0, self.hs[i]), h1[i], side, dip)?
                        else {
                            continue;
                        };
                        let g = self.watched_at(w, self.t, h, theta1)?;
                        if let Some(theta) = self.locate(w, h, (theta1, g), h1[i], -side, None)? {
                            if self.earlier(theta, w, earliest, h) {
                                earliest = Some((theta, w, dir.reverse()));
                            }
                        }
                        continue;
                    }
                    (self.hs[i], h1[i], side, dip, dir)
                }
                Watched::Exit(k) => {
                    if !self.motion.is_sliding() || !e1[k].is_finite() {
                        continue;
                    }
                    (self.exits[k], e1[k], 1.0, None, Direction::Falling)
                }
            };
            let plain = g0 * side > 0.0 && g1 * side <= 0.0;
            let past = crossed(g0 * side, g1 * side);
            let theta = match (self.opt.locate_events, plain, earliest) {
                (false, ..) => past.then_some(1.0),
                (true, true, Some((best, _, _))) => {
                    // Only a crossing before the earliest one found so far matters: the sign
                    // at that point decides whether there is one.
                    let g = self.watched_at(w, self.t, h, best)?;
                    if g * side > 0.0 {
                        None
                    } else {
                        let tol = self.tol.root(self.t, h);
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
                (true, ..) if past || dip.is_some() => {
                    self.locate(w, h, (0.0, g0), g1, side, dip)?
                }
                (true, ..) => None,
            };
            if let Some(theta) = theta {
                if self.earlier(theta, w, earliest, h) {
                    earliest = Some((theta, w, dir));
                }
            }
        }

        Ok(earliest)
    }
}
