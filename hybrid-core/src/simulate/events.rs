//! Event detection and location over an accepted step, the step's acceptance, projection
//! onto a sliding surface, and the end of a sliding motion.

use super::{Engine, Watched};
use crate::error::{Error, SurfaceRef};
use crate::intersection::{
    corner_side, interior, intersection_point, onto_surfaces, Leave, CORNERS, FOLD_EXIT,
    MAX_SURFACES,
};
use crate::model::{Direction, Model, State, Watch};
use crate::motion::{corner_with, corner_without, Motion};
use crate::root::narrow;
use crate::sliding::{
    contact_velocity, direction_of, exact_rate_derivative, exit_values, filippov_eval, gradient,
    known_exits, mode_field, motion_eval, motion_velocity, onto_guard, probe_step, rate, two_fold,
    Exits, FilippovEnd, StageEnd, TWO_FOLD,
};
use crate::stepper::{scaled_norm, Stepper};
use crate::trajectory::EventKind;

/// How near its bound (0 or 1) a weight `λⱼ` of sliding on an intersection must be at the
/// located end of the sliding for the end to count as reaching that face of the square rather
/// than a fold of the weights (and how far apart two branches must be to count as distinct).
/// A heuristic: above the residue the location and the projection leave (of the order of the
/// tolerance); a fold within it of a face is taken as the face.
const FACE_BAND: f64 = 1e-3;

/// A step with an event is retried ending this fraction of the step past the event.
const RETRY_MARGIN: f64 = 1e-3;

/// What the driver does with a step once its events have been looked at.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) enum Next {
    /// The step was taken (up to its earliest event, which was applied).
    Done,
    /// Retry the step with this fraction of its size, which ends just past its earliest event.
    Retry(f64),
    /// Reject the step: a watched function is not resolved by it ([`Interior::Unresolved`]).
    Shrink,
}

/// What [`Engine::interior`] found of a switching function inside a step.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Interior {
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
    fn new(ends: [f64; 4], gm: f64) -> Self {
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

    fn at(&self, theta: f64) -> f64 {
        let a = self.a;
        (((a[4] * theta + a[3]) * theta + a[2]) * theta + a[1]) * theta + a[0]
    }

    /// `q''(θ)`.
    fn curvature(&self, theta: f64) -> f64 {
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
pub(super) fn crossed(g0: f64, g1: f64) -> bool {
    g1 < 0.0 || (g1 == 0.0 && g0 > 0.0)
}

impl<'a, Md, St, const N: usize, const S: usize> Engine<'a, Md, St, N, S>
where
    Md: Model<N, S>,
    St: Stepper<N>,
{
    /// Value of a watched function on the dense output at `θ` of a step from `t` of size `h`.
    pub(super) fn watched_at(
        &mut self,
        w: Watched,
        t: f64,
        h: f64,
        theta: f64,
    ) -> Result<f64, Error> {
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

    /// Looks for the earliest sign change of `w` in the step `[t, t+h]` after `θ₀`, given its
    /// values `g0` at `θ₀` and `g1` at the end, the sign `side` it should have before a
    /// crossing, and a point `(θ, g)` inside the step where it is known to be past zero
    /// (`g · side ≤ 0`; found by [`Self::interior`]), if any. Returns `θ` of the first point
    /// past the crossing.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn locate(
        &mut self,
        w: Watched,
        h: f64,
        theta0: f64,
        g0: f64,
        g1: f64,
        side: f64,
        inside: Option<(f64, f64)>,
    ) -> Result<Option<f64>, Error> {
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
        let tol = self.theta_tol(h);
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
    fn interior(
        &mut self,
        i: usize,
        h: f64,
        side: f64,
        ends: [f64; 4],
        end: (f64, &State<N>, &State<N>),
    ) -> Result<Interior, Error> {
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
    ) -> Result<bool, Error> {
        let Motion::Mode(mode) = self.motion else {
            return Ok(false);
        };
        let (t0, x0, f0) = (self.t, self.x, self.f);
        for (theta, t, x, f) in [(0.0, t0, &x0, &f0), (1.0, t1, x1, f1)] {
            let Some(kappa) =
                exact_rate_derivative(self.model, mode, i, (t, 1.0), x, f, &mut self.stats)
            else {
                return Ok(false);
            };
            if (side * h * h * kappa - q.curvature(theta)).abs() > 8.0 * margin.max(0.0) {
                return Ok(true);
            }
        }
        Ok(false)
    }

    /// The event tolerance in units `θ` of a step of size `h`, the smaller of those at its
    /// ends (the smallest over the step, `max(1, |t|)` being convex): a crossing located to it
    /// is within the tolerance at the event that the tests on the surface there allow
    /// ([`super::transitions::on_surface`]). Taken at the end, a long step located a crossing
    /// near its start past what those tests accept.
    fn theta_tol(&self, h: f64) -> f64 {
        self.time_tol(self.t).min(self.time_tol(self.t + h)) / h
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
                let tol = self.theta_tol(h);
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
    fn may_have_event(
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
    fn earliest_event(
        &mut self,
        h: f64,
        watched: &[Watch; S],
        h1: &[f64; S],
        dips: &[Option<(f64, f64)>; S],
        e1: &Exits,
    ) -> Result<Option<(f64, Watched, Direction)>, Error> {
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
                        let Some(theta1) = self.locate(w, h, 0.0, self.hs[i], h1[i], side, dip)?
                        else {
                            continue;
                        };
                        let g = self.watched_at(w, self.t, h, theta1)?;
                        if let Some(theta) = self.locate(w, h, theta1, g, h1[i], -side, None)? {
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
                        let tol = self.theta_tol(h);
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
                (true, ..) if past || dip.is_some() => self.locate(w, h, 0.0, g0, g1, side, dip)?,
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

    /// Handles an accepted step from `t` to `t1` with end state `x1`: finds the earliest event,
    /// cuts the step there and applies it, or moves to the end of the step.
    pub(super) fn advance(
        &mut self,
        t1: f64,
        h: f64,
        x1: State<N>,
        end: Option<(State<N>, Option<StageEnd<N>>)>,
    ) -> Result<Next, Error> {
        let (f1, point) = match end {
            Some(e) => e,
            None => motion_eval(self.model, self.motion, t1, &x1, &mut self.stats)?,
        };
        let mut h1 = [0.0; S];
        let mut r1 = [0.0; S];
        let mut watched = [Watch::Ignore; S];
        for i in 0..S {
            h1[i] = self.surface(i, t1, &x1)?;
            watched[i] = self.watch(i);
            if watched[i] != Watch::Ignore {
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
        let e1 = match known_exits(self.motion, point.as_ref()) {
            Some(e) => e,
            None => exit_values(self.model, self.motion, t1, &x1, &mut self.stats)?,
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
                match self.interior(i, h, side, [g0, g1, s0, s1], (t1, &x1, &f1))? {
                    Interior::Clear => {}
                    Interior::Past(theta, g) => dips[i] = Some((theta, g)),
                    Interior::Unresolved => {
                        if self.stepper.adaptive() && h > 1e3 * self.time_tol(self.t) {
                            return Ok(Next::Shrink);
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
        // An event inside an adaptive step is located on the dense output, which is a
        // 4th-order interpolant whose error peaks mid-step. Retry the step once, shortened to
        // end just past the event, where the interpolant meets the 5th-order solution: the
        // event is then located (and the state there taken) to the accuracy of the step.
        if let Some((theta, _, _)) = earliest {
            if !self.retrying
                && self.stepper.adaptive()
                && theta < 1.0 - 2.0 * RETRY_MARGIN
                && theta * h > 100.0 * self.time_tol(self.t)
            {
                return Ok(Next::Retry(theta + RETRY_MARGIN));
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
                let known = match (point, self.sliding_surface()) {
                    (Some(StageEnd::Filippov(p)), Some(i)) => Some((h1[i], p)),
                    _ => None,
                };
                if self.project(known)? {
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
                // The dense output at the event is as far off a sliding surface as the step
                // end would be: the recorded point is projected like every step end.
                let _ = self.project(None)?;
                // The other surfaces keep their sides: one crossed at this very instant is
                // found on the surface, and fired, by `settle`.
                self.record_step();
                match w {
                    Watched::Surface(i) => self.cross(i, dir)?,
                    Watched::Exit(k) => self.end_sliding(k)?,
                }
                if !self.opt.locate_events {
                    // The naive simulation applies every crossing of the step at its end (with
                    // located events the others come at their own times).
                    self.cross_unlocated()?;
                }
                self.settle()?;
                self.refresh()?;
                self.record_step();
            }
        }
        Ok(Next::Done)
    }

    /// Projects a sliding state back onto its surface and says whether the state moved: for
    /// Filippov sliding Newton steps along `fα − fβ` (`x ← x − h (fα − fβ)/(fαn − fβn)`),
    /// skipped while that correction is below a thousandth of the tolerance (scaled norm; the
    /// state then keeps its velocity, first-same-as-last); on an intersection the orthogonal
    /// Newton step onto all its surfaces ([`onto_surfaces`], skipped likewise); for a contact
    /// a Newton step along the gradient (`x ← x − h ∇h/‖∇h‖²`) and, at second order, one
    /// along the impact direction onto `dh/dt = 0` (`x ← x − d r / D_d r`).
    ///
    /// `known`, when given, is the surface value and the Filippov point already evaluated at the
    /// current state. The Newton step converges quadratically, so a second one is taken only if
    /// the first leaves the correction above that threshold.
    pub(super) fn project(&mut self, known: Option<(f64, FilippovEnd<N>)>) -> Result<bool, Error> {
        match self.motion {
            Motion::Mode(_) => Ok(false),
            Motion::Filippov {
                surface,
                alpha,
                beta,
                alpha_side,
            } => {
                let mut known = known;
                let mut moved = false;
                for _ in 0..2 {
                    let (hv, point) = match known.take() {
                        Some((hv, p)) => (hv, Some(p)),
                        None => (self.surface_here(surface)?, None),
                    };
                    if hv == 0.0 {
                        break;
                    }
                    let p = match point {
                        Some(p) => p,
                        None => {
                            let (t, x) = (self.t, self.x);
                            let stats = &mut self.stats;
                            let (m, s) = (self.model, surface);
                            filippov_eval(m, s, alpha, beta, alpha_side, t, &x, stats)?.1
                        }
                    };
                    // dx = c (fα − fβ): its scaled norm against the threshold, squared, as
                    // c² Σ((fα − fβ)ᵢ/scaleᵢ)² ≤ 1e-6 N, so that the divisions by the scales
                    // run beside the one by fαn − fβn and no square root follows them (this runs
                    // after every sliding step).
                    let c = hv / (p.na - p.nb);
                    let (atol, rtol) = (self.opt.atol, self.opt.rtol);
                    let mut sum = 0.0;
                    for (d, x) in p.diff.iter().zip(self.x.iter()) {
                        let r = d / (atol + rtol * x.abs());
                        sum += r * r;
                    }
                    if c * c * sum <= 1e-6 * N as f64 {
                        break;
                    }
                    self.x -= p.diff * c;
                    moved = true;
                }
                Ok(moved)
            }
            Motion::Intersection {
                surfaces, count, ..
            } => {
                let k = usize::from(count);
                let mut moved = false;
                for _ in 0..2 {
                    let mut h = [0.0; MAX_SURFACES];
                    for (hj, &s) in h.iter_mut().zip(&surfaces[..k]) {
                        *hj = self.surface_here(s)?;
                    }
                    if h.iter().all(|&v| v == 0.0) {
                        break;
                    }
                    let mut g = [State::<N>::zeros(); MAX_SURFACES];
                    for (gj, &s) in g.iter_mut().zip(&surfaces[..k]) {
                        *gj = gradient(self.model, s, self.t, &self.x, &mut self.stats);
                    }
                    let Some(dx) = onto_surfaces(&g[..k], &h) else {
                        break;
                    };
                    let (atol, rtol) = (self.opt.atol, self.opt.rtol);
                    if scaled_norm(&dx, &self.x, &self.x, atol, rtol, N) <= 1e-3 {
                        break;
                    }
                    self.x += dx;
                    moved = true;
                }
                Ok(moved)
            }
            Motion::Constrained {
                surface,
                mode,
                direction,
                order,
            } => {
                let hv = self.surface_here(surface)?;
                self.x = onto_guard(self.model, surface, self.t, &self.x, hv, &mut self.stats);
                if order == 2 {
                    // Back onto `dh/dt = 0` along the impact direction: `x ← x − d r / D_d r`.
                    let (t, x, m) = (self.t, self.x, self.model);
                    let f = mode_field(m, mode, t, &x, &mut self.stats)?;
                    let r = rate(m, mode, surface, t, &x, &f, &mut self.stats)?;
                    let dir = direction_of(direction);
                    let c = contact_velocity(m, mode, surface, dir, 2, t, &x, &f, &mut self.stats)?;
                    let dx = c.d * (r / c.along_d);
                    if dx.iter().all(|v| v.is_finite()) {
                        self.x -= dx;
                    }
                }
                Ok(true)
            }
        }
    }

    /// Whether the slide `motion`, starting at the current point, moves into side `side` of
    /// surface `s`: by the sign of its mean rate over the probe step `δ` along it,
    /// `(h_s(t + δ) − h_s(t))/δ ≈ ψ + δ/2 · dψ/dt` (`ψ = dh_s/dt` along the slide, `dψ/dt` by a
    /// central difference over `±δ`); `true` where that is negligible (`≤ 10⁻⁶ (1 + ‖v‖∞)² δ`,
    /// the bound [`Self::contact`] puts on a curvature, times `δ`).
    ///
    /// Where an intersection's weight `λⱼ` reaches a face, the face's slide is tangent to
    /// surface `j` (`ψ = 0` is what `λⱼ = 0` means), and at the located exit `ψ` is the residue
    /// of the location and the projection, of either sign: there the trend decides. Where the
    /// weights end at a fold instead, `ψ` itself does.
    fn slide_moves_to(
        &mut self,
        motion: Motion<Md::Mode>,
        s: usize,
        side: i8,
    ) -> Result<bool, Error> {
        let m = motion.base_mode();
        let (t, x) = (self.t, self.x);
        let v = motion_velocity(self.model, motion, t, &x, &mut self.stats)?;
        let psi0 = rate(self.model, m, s, t, &x, &v, &mut self.stats)?;
        let delta = probe_step(&x, &v);
        let mut psi = [0.0; 2];
        for (p, dt) in psi.iter_mut().zip([delta, -delta]) {
            // The probe points are off the trajectory: where the model fails there, the
            // first-order sign decides.
            let (t, x) = (t + dt, x + v * dt);
            let probe = motion_velocity(self.model, motion, t, &x, &mut self.stats)
                .and_then(|w| rate(self.model, m, s, t, &x, &w, &mut self.stats));
            match probe {
                Ok(r) => *p = r,
                Err(_) => return Ok(psi0 * f64::from(side) > 0.0),
            }
        }
        let mean = psi0 + 0.25 * (psi[0] - psi[1]);
        Ok(mean.abs() <= 1e-6 * (1.0 + v.amax()).powi(2) * delta || mean * f64::from(side) > 0.0)
    }

    /// [`Corner::leave`] for the corner of the two-surface intersection `motion` at the end
    /// of its probe step `δ` along it, `(t + δ, x + δ v)`, where at the current point the
    /// first-order signs leave no motion: at a tangential exit from the corner (several relays
    /// losing hold at one instant) the normal components of the fields that leave vanish
    /// there, and their trend decides. `None` where none leaves there either, or where the
    /// model fails at the probe point (off the trajectory).
    ///
    /// [`Corner::leave`]: crate::intersection::Corner::leave
    fn leave_ahead(
        &mut self,
        motion: Motion<Md::Mode>,
        except: Option<Leave>,
    ) -> Result<Option<Leave>, Error> {
        let Motion::Intersection {
            surfaces, modes, ..
        } = motion
        else {
            return Ok(None);
        };
        let (t, x) = (self.t, self.x);
        let v = motion_velocity(self.model, motion, t, &x, &mut self.stats)?;
        let delta = probe_step(&x, &v);
        let (t, x) = (t + delta, x + v * delta);
        Ok(
            intersection_point(self.model, &surfaces, 2, &modes, t, &x, &mut self.stats)
                .ok()
                .and_then(|c| c.leave(except)),
        )
    }

    /// Ends the sliding motion because exit function `k` reached zero. The caller has
    /// projected the state onto the sliding surface.
    pub(super) fn end_sliding(&mut self, k: usize) -> Result<(), Error> {
        let before = self.motion;
        let (surface, mode, side) = match before {
            Motion::Mode(_) => return Ok(()),
            Motion::Intersection {
                surfaces,
                count,
                modes,
                entered,
                branch,
            } => {
                // λⱼ reached 0 (even k) or 1 (odd k): the state leaves surface j to that side
                // and slides on the others between the modes on that side. At a fold of two
                // surfaces' weights no face is reached: `j` then only feeds the face test,
                // which a fold fails.
                let count = usize::from(count);
                let fold = count == 2 && k == FOLD_EXIT;
                let (j, side) = if fold { (0, 0) } else { (k / 2, k % 2) };
                if count == 2 {
                    // The face of the square is Filippov sliding on the other surface between
                    // the two modes on that side of surface j. Where those do not both press
                    // into it (the weights reached the face of a repelling pair), or where the
                    // weights ceased to exist (a fold of the bilinear system), the motion
                    // leaves the corner as every field around it allows.
                    let (t, x) = (self.t, self.x);
                    let stats = &mut self.stats;
                    let c = intersection_point(self.model, &surfaces, 2, &modes, t, &x, stats)?;
                    let o = 1 - j;
                    let (below, above) = (side << j, side << j | 1 << o);
                    let tol = c.rounding();
                    let presses = c.n[o][below] > tol && c.n[o][above] < -tol;
                    // The weights reached the face when λⱼ is at its bound (to what the
                    // location and the projection leave of it); otherwise they ceased to exist
                    // at a fold, where both branches meet and no face is reached.
                    let bound = f64::from(side as u8);
                    let (other, mine) = (1 - (branch & 1), c.weights(branch));
                    let at_face = !fold && mine.is_some_and(|l| (l[j] - bound).abs() <= FACE_BAND);
                    // The face's slide is tangent to surface j here; it leaves the corner only
                    // if it moves into side `side` of j after.
                    let face = Motion::Filippov {
                        surface: surfaces[o],
                        alpha: modes[below],
                        beta: modes[above],
                        alpha_side: -1,
                    };
                    let holds = at_face && presses;
                    if !holds || !self.slide_moves_to(face, surfaces[j], corner_side(below, j))? {
                        // At a face, where the other branch of weights lies inside the square
                        // and apart from this one (not at a fold where both meet), the sliding
                        // goes on with it: its velocity jumps within Filippov's set, logged as
                        // sliding on surface j starting again.
                        let goes_on = match (mine, c.weights(other)) {
                            (Some(a), Some(b)) => {
                                let apart = (a[0] - b[0]).abs().max((a[1] - b[1]).abs());
                                at_face && interior(&b, 2) && apart > FACE_BAND
                            }
                            _ => false,
                        };
                        if goes_on {
                            self.motion = Motion::Intersection {
                                surfaces,
                                count: 2,
                                modes,
                                entered,
                                branch: other,
                            };
                            return self.log(surfaces[j], EventKind::SlidingStart, before);
                        }
                        // A face slide that returns to surface j is no way out.
                        let except = holds.then_some(Leave::Slide {
                            j: o,
                            positive: side == 1,
                        });
                        let leave = match c.leave(except) {
                            Some(leave) => Some(leave),
                            None => self.leave_ahead(before, except)?,
                        };
                        let Some(leave) = leave else {
                            let reason = "no motion leaving the corner is consistent with the \
                                          fields around it";
                            return Err(self.intersection_sliding(&surfaces[..2], reason));
                        };
                        return self.leave_corner([surfaces[0], surfaces[1]], &modes, leave);
                    }
                }
                // The corners on that side of surface j, with bit j taken out of the index.
                let spread = |c: usize| corner_with(c, j, side == 1);
                let rest: Vec<usize> = (0..count)
                    .filter(|&i| i != j)
                    .map(|i| surfaces[i])
                    .collect();
                self.motion = if count == 2 {
                    Motion::Filippov {
                        surface: rest[0],
                        alpha: modes[spread(0)],
                        beta: modes[spread(1)],
                        alpha_side: -1,
                    }
                } else {
                    let mut next = [modes[0]; CORNERS];
                    for (c, m) in next.iter_mut().enumerate().take(1 << (count - 1)) {
                        *m = modes[spread(c)];
                    }
                    let mut kept = [0; MAX_SURFACES];
                    kept[..count - 1].copy_from_slice(&rest);
                    // The face's branch is the one that continues the cube's weights without
                    // λⱼ (where the cube has none, the one nearest to the square).
                    let (t, x, c) = (self.t, self.x, (count - 1) as u8);
                    let m = self.model;
                    let cube = intersection_point(m, &surfaces, 3, &modes, t, &x, &mut self.stats)?
                        .weights(0);
                    let face = intersection_point(m, &kept, c, &next, t, &x, &mut self.stats)?;
                    let branch = match cube {
                        Some(l) => {
                            let rest = [l[usize::from(j == 0)], l[if j == 2 { 1 } else { 2 }]];
                            let off = |b: u8| {
                                face.weights(b).map_or(f64::INFINITY, |f| {
                                    (f[0] - rest[0]).abs().max((f[1] - rest[1]).abs())
                                })
                            };
                            u8::from(off(1) < off(0))
                        }
                        None => face.nearest().map_or(0, |(_, b)| b),
                    };
                    Motion::Intersection {
                        surfaces: kept,
                        count: c,
                        modes: next,
                        entered: corner_without(usize::from(entered), j) as u8,
                        branch,
                    }
                };
                self.sides[surfaces[j]] = if side == 1 { 1 } else { -1 };
                return self.log(surfaces[j], EventKind::SlidingEnd, before);
            }
            Motion::Filippov {
                surface,
                alpha,
                beta,
                alpha_side,
            } => {
                // At a located exit both normal components are as accurate as the state: one
                // within a hundred relative tolerances of zero is that of a two-fold the
                // integration cannot tell from a pass next to it (near a two-fold the sliding
                // velocity is a ratio of two small numbers, and the point where the slide
                // meets a fold line moves far for a small error in the state).
                let rel = (100.0 * self.opt.rtol).max(TWO_FOLD);
                if two_fold(
                    self.model,
                    surface,
                    alpha,
                    beta,
                    self.t,
                    &self.x,
                    rel,
                    &mut self.stats,
                )? {
                    return Err(Error::TwoFold {
                        surface: SurfaceRef::of(self.model, surface),
                        at: self.here(),
                    });
                }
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
}
