//! What a crossing does: region switches (crossing, Filippov sliding, repelling), guarded jumps
//! (and the constrained sliding a chain of them becomes), Zeno, the event log, and settling the
//! state on the surfaces it sits on.

use super::{Bounces, Engine};
use crate::error::{ChainLink, Error, SurfaceRef};
use crate::intersection::{corner_point, corner_side, Leave, CORNERS, MAX_SURFACES};
use crate::model::{Direction, Model, State, Transition, Watch};
use crate::motion::{corner_with, Motion};
use crate::options::SlidingMethod;
use crate::sliding::{
    at, contact_velocity, curvature, exit_values, flow, mode_field, motion_velocity, onto_guard,
    probe_step, rate, rate_change,
};
use crate::stepper::{scaled_norm, Stepper};
use crate::trajectory::{Event, EventKind, Termination};

/// How many of the last events [`Error::EventLimit`] looks at when the total limit is reached.
const CHAIN_WINDOW: usize = 32;

/// The most distinct events [`Error::EventLimit`] names.
const CHAIN_LINKS: usize = 8;

/// Whether a state `x` where a switching function has the value `h` and the rate `r` is on its
/// surface (in its zero band), for deciding whether a crossing happens at once: `h` reaches
/// zero within four event tolerances `τ` at that rate, or is rounding of the state's size,
/// `|h| ≤ 4 |r| τ + 64 ε (1 + ‖x‖∞)`. A state near the surface whose field approaches it
/// slowly (`x' = −x` from `x = 10⁻¹²`) is not on it: it reaches it later, if ever, and the
/// integration finds that crossing.
pub(super) fn on_surface<const N: usize>(h: f64, r: f64, tau: f64, x: &State<N>) -> bool {
    h.abs() <= 4.0 * r.abs() * tau + 64.0 * f64::EPSILON * (1.0 + x.amax())
}

impl<'a, Md, St, const N: usize, const S: usize> Engine<'a, Md, St, N, S>
where
    Md: Model<N, S>,
    St: Stepper<N>,
{
    /// A state on watched surface `i` leaving it at the rate `r` in mode `m`, whose curvature
    /// brings it back (a rebound under a field that presses into the guard): the return comes
    /// after the flight `2|r/κ|`, and a step that started exactly on the surface would not see
    /// a return and a second departure inside it (the dense output leaves the surface, comes
    /// back and goes on past it). The next step is bounded by that flight.
    fn bound_bounce(&mut self, m: Md::Mode, i: usize, r: f64) -> Result<(), Error> {
        let kappa = curvature(self.model, m, i, self.t, &self.x, &mut self.stats)?;
        if kappa * r < 0.0 {
            let flight = 2.0 * (r / kappa).abs();
            self.bounce = self.bounce.min(flight.max(self.time_tol(self.t)));
        }
        Ok(())
    }

    /// Applies, in index order, the crossings a step without located events leaves for its
    /// end: every watched surface whose sign at the current point is opposite to the side
    /// recorded for it (the surfaces slid along are not watched). Returns whether it applied
    /// any.
    pub(super) fn cross_unlocated(&mut self) -> Result<bool, Error> {
        let mut any = false;
        for i in 0..S {
            let side = f64::from(self.sides[i]);
            let d = if side > 0.0 {
                Direction::Falling
            } else {
                Direction::Rising
            };
            if side != 0.0 && self.watch(i).admits(d) && self.surface_here(i)? * side < 0.0 {
                self.cross(i, d)?;
                any = true;
            }
        }
        Ok(any)
    }

    /// A crossing of surface `i` in direction `d` at the current point.
    pub(super) fn cross(&mut self, i: usize, d: Direction) -> Result<(), Error> {
        let m = self.motion.base_mode();
        let transition = self.model.transition(m, i, d, self.t, &self.x);
        if let Transition::None = transition {
            self.sides[i] = d.sign() as i8;
            return Ok(());
        }
        if let Transition::Switch(next) = transition {
            let motion = self.motion;
            match motion {
                Motion::Filippov { alpha, .. }
                    if self.opt.sliding == SlidingMethod::Filippov
                        && next != alpha
                        && self.enter_intersection(i, d)? =>
                {
                    return Ok(());
                }
                Motion::Intersection { count, .. }
                    if usize::from(count) < MAX_SURFACES && self.enter_intersection(i, d)? =>
                {
                    return Ok(());
                }
                Motion::Mode(_) if next != m && self.enter_intersection(i, d)? => {
                    return Ok(());
                }
                Motion::Intersection {
                    surfaces, count, ..
                } => {
                    let reason = if usize::from(count) < MAX_SURFACES {
                        "a further region surface is reached and the modes beyond it do not \
                         slide back to it"
                    } else {
                        "a fourth region surface is reached"
                    };
                    return Err(self.intersection_sliding(&surfaces[..usize::from(count)], reason));
                }
                _ => {}
            }
        }
        if self.motion.is_sliding() {
            if let Transition::Jump { mode, state } = transition {
                if mode == m && self.is_fixed_point(&state) {
                    // A jump that changes nothing while sliding: not an event.
                    self.sides[i] = d.sign() as i8;
                    return Ok(());
                }
                if mode == m && self.jump_keeps_sliding(i, &state)? {
                    let before = self.motion;
                    self.sides[i] = 0;
                    self.x = state;
                    let _ = self.project(None)?;
                    self.log(i, EventKind::Jump, before)?;
                    return self.check_zeno(i, d, mode);
                }
            }
            let before = self.motion;
            let surface = self.sliding_surface().unwrap_or(i);
            if let Motion::Filippov { alpha_side, .. } = before {
                // Back in α, on α's side of the surface it slid along (on it, in fact):
                // `settle` decides with the next field whether it crosses or slides again.
                self.sides[surface] = alpha_side;
            }
            self.motion = Motion::Mode(m);
            self.log(surface, EventKind::SlidingEnd, before)?;
        }
        match transition {
            Transition::None => Ok(()),
            Transition::Switch(beta) => self.region(i, d, m, beta),
            Transition::Jump { mode, state } => self.jump(i, d, m, mode, state),
        }
    }

    /// Sliding on a set of region surfaces (one, or the intersection of several), or in a mode
    /// at a corner where it is on another region surface too ([`Self::corner_surface`]), the
    /// state reaches region surface `j` in direction `d`. It is trapped on the intersection with
    /// `j` when the modes around it have a multilinear combination tangent to all the surfaces
    /// whose weights `λ` lie in the unit cube (within `1e-9`); it then slides on the
    /// intersection. Returns whether it does.
    fn enter_intersection(&mut self, j: usize, d: Direction) -> Result<bool, Error> {
        // The current set: its surfaces and the modes at its corners (bit i of the corner
        // index set on the positive side of surfaces[i]), and the corner of the base mode.
        let mut surfaces = [0; MAX_SURFACES];
        let mut near = [self.motion.base_mode(); CORNERS];
        let (k, entered) = match self.motion {
            Motion::Filippov {
                surface,
                alpha,
                beta,
                alpha_side,
            } => {
                surfaces[0] = surface;
                let a = usize::from(alpha_side > 0);
                near[a] = alpha;
                near[1 - a] = beta;
                (1, a)
            }
            Motion::Intersection {
                surfaces: s,
                count,
                modes,
                entered,
                ..
            } => {
                surfaces = s;
                near = modes;
                (usize::from(count), usize::from(entered))
            }
            Motion::Mode(m) => {
                // At a corner: on another region surface (within `surface_tol`) at the crossing
                // of `j`, with the mode across it.
                let Some((s, across)) = self.corner_surface(m, j)? else {
                    return Ok(false);
                };
                surfaces[0] = s;
                let a = usize::from(self.sides[s] > 0);
                near[a] = m;
                near[1 - a] = across;
                (1, a)
            }
            _ => return Ok(false),
        };
        if k >= MAX_SURFACES || surfaces[..k].contains(&j) {
            return Ok(false);
        }
        let (t, x) = (self.t, self.x);
        // The modes across `j`, asked at points just off the surfaces on each mode's own side
        // (back along its field): on a surface itself a model that finds regions by the signs
        // of the other surfaces could answer for either side.
        let mut far = near;
        for c in 0..1 << k {
            far[c] = match self.mode_across(near[c], j, d)? {
                Some(next) => next,
                None => return Ok(false),
            };
        }
        // The set with `j`, in index order; `j` takes bit `pos` of the corner index.
        let pos = surfaces[..k].iter().filter(|&&s| s < j).count();
        let mut joined = [0; MAX_SURFACES];
        joined[..pos].copy_from_slice(&surfaces[..pos]);
        joined[pos] = j;
        joined[pos + 1..=k].copy_from_slice(&surfaces[pos..k]);
        let spread = |c: usize, positive: bool| corner_with(c, pos, positive);
        // The state was on the side of `j` opposite to `d` before the crossing.
        let near_positive = d == Direction::Falling;
        let mut modes = [near[0]; CORNERS];
        for c in 0..1 << k {
            modes[spread(c, near_positive)] = near[c];
            modes[spread(c, !near_positive)] = far[c];
        }
        let point = corner_point(
            self.model,
            &joined[..=k],
            &modes[..2 << k],
            t,
            &x,
            &mut self.stats,
        )?;
        let Some(branch) = point.inside() else {
            // No sliding on the intersection holds the state: on a corner of two surfaces it
            // leaves in the motion consistent with every field around it.
            return match (k, point.leave(None)) {
                (1, Some(leave)) => {
                    self.leave_corner([joined[0], joined[1]], &modes, leave)?;
                    Ok(true)
                }
                _ => Ok(false),
            };
        };
        let before = self.motion;
        self.motion = Motion::Intersection {
            surfaces: joined,
            count: (k + 1) as u8,
            modes,
            entered: spread(entered, near_positive) as u8,
            branch,
        };
        self.sides[j] = d.sign() as i8;
        let _ = self.project(None)?;
        self.log(j, EventKind::SlidingStart, before)?;
        Ok(true)
    }

    /// The side of watched surface `i` (value `hv`) for mode `m` whose field is tangent to it
    /// at the current point: the side before a crossing it watches for; watched both ways (a
    /// region surface), the mode's own where its transitions tell it (the sign of `h` on the
    /// surface is rounding, and a tangent field does not move the state off), else the sign
    /// of `h`, else the side recorded.
    fn tangent_side(&self, m: Md::Mode, i: usize, watch: Watch, hv: f64) -> i8 {
        match watch {
            Watch::Rising => -1,
            Watch::Falling => 1,
            _ => match self.side_of_mode(m, i) {
                Some(side) => side,
                None if hv < 0.0 => -1,
                None if hv == 0.0 && self.sides[i] != 0 => self.sides[i],
                None => 1,
            },
        }
    }

    /// The side of surface `i` on which mode `m` lives, by its transitions at the current
    /// point: `−1` where crossing `i` rising switches it to another mode and crossing falling
    /// does not, `+1` the other way round, `None` otherwise.
    fn side_of_mode(&self, m: Md::Mode, i: usize) -> Option<i8> {
        let (t, x) = (self.t, &self.x);
        let switches = |d: Direction| matches!(self.model.transition(m, i, d, t, x), Transition::Switch(n) if n != m);
        match (switches(Direction::Rising), switches(Direction::Falling)) {
            (true, false) => Some(-1),
            (false, true) => Some(1),
            _ => None,
        }
    }

    /// Leaves the corner of `surfaces` (in index order; `modes[c]` at corner `c`, bit `j` of
    /// `c` set on the positive side of `surfaces[j]`) in the motion `leave`, setting the sides
    /// of both surfaces to the ones it moves into. Logs one event per surface the motion
    /// changed on, at the same instant: slides that ended, then crossings, then slides that
    /// began (each in surface order); the first names the motion before, every one the motion
    /// after.
    pub(super) fn leave_corner(
        &mut self,
        surfaces: [usize; 2],
        modes: &[Md::Mode; CORNERS],
        leave: Leave,
    ) -> Result<(), Error> {
        let before = self.motion;
        let old_sides = surfaces.map(|s| self.sides[s]);
        match leave {
            Leave::Mode(c) => {
                self.motion = Motion::Mode(modes[c]);
                self.sides[surfaces[0]] = corner_side(c, 0);
                self.sides[surfaces[1]] = corner_side(c, 1);
            }
            Leave::Slide { j, positive } => {
                let o = 1 - j;
                let minus = usize::from(positive) << o;
                self.motion = Motion::Filippov {
                    surface: surfaces[j],
                    alpha: modes[minus],
                    beta: modes[minus | 1 << j],
                    alpha_side: -1,
                };
                self.sides[surfaces[j]] = -1;
                self.sides[surfaces[o]] = corner_side(minus, o);
            }
        }
        let _ = self.project(None)?;
        let mut changes: Vec<(EventKind, usize)> = Vec::with_capacity(2);
        for (j, &s) in surfaces.iter().enumerate() {
            match (before.slides_on(s), self.motion.slides_on(s)) {
                (true, false) => changes.push((EventKind::SlidingEnd, s)),
                (false, true) => changes.push((EventKind::SlidingStart, s)),
                (false, false) if old_sides[j] != self.sides[s] => {
                    changes.push((EventKind::Crossing, s));
                }
                _ => {}
            }
        }
        // Slides ended, then crossings, then slides begun (each in surface order).
        let rank = |k: EventKind| match k {
            EventKind::SlidingEnd => 0,
            EventKind::Crossing => 1,
            _ => 2,
        };
        changes.sort_by_key(|&(k, s)| (rank(k), s));
        let mut prior = before;
        for (kind, s) in changes {
            self.log(s, kind, prior)?;
            prior = self.motion;
        }
        Ok(())
    }

    /// The region surface other than `j` that the state, in mode `m`, is on (`|h| ≤
    /// surface_tol`), with the mode across it, if any: a corner that a crossing of `j` reaches.
    fn corner_surface(
        &mut self,
        m: Md::Mode,
        j: usize,
    ) -> Result<Option<(usize, Md::Mode)>, Error> {
        if self.opt.sliding != SlidingMethod::Filippov {
            return Ok(None);
        }
        for s in (0..S).filter(|&s| s != j) {
            if self.model.watch(m, s) != Watch::Either
                || self.surface_here(s)?.abs() > self.opt.surface_tol
            {
                continue;
            }
            let d = if self.sides[s] > 0 {
                Direction::Falling
            } else {
                Direction::Rising
            };
            if let Some(across) = self.mode_across(m, s, d)? {
                return Ok(Some((s, across)));
            }
        }
        Ok(None)
    }

    /// The region mode across surface `s` from mode `m`, crossing it in direction `d`, asked at
    /// a point just off the surfaces on `m`'s own side (back along its field by
    /// `√ε (1 + ‖x‖∞)/(1 + ‖f‖∞)`): on a surface itself a model that finds regions by the
    /// signs of the other surfaces could answer for either side. `None` when the crossing is
    /// not a switch to another mode.
    fn mode_across(
        &mut self,
        m: Md::Mode,
        s: usize,
        d: Direction,
    ) -> Result<Option<Md::Mode>, Error> {
        let (t, x) = (self.t, self.x);
        let f = mode_field(self.model, m, t, &x, &mut self.stats)?;
        let tau = f64::EPSILON.sqrt() * (1.0 + x.amax()) / (1.0 + f.amax());
        Ok(match self.model.transition(m, s, d, t, &(x - f * tau)) {
            Transition::Switch(next) if next != m => Some(next),
            _ => None,
        })
    }

    /// Whether a jump on another surface `i` to `state` (same mode) leaves a Filippov sliding
    /// motion in place: the reset keeps the state on the sliding surface
    /// (`|h| ≤ surface_tol`) and both fields still press into it there (both exit values
    /// positive). The sliding then goes on from the reset state with one `Jump` event, instead
    /// of ending, jumping and starting again.
    fn jump_keeps_sliding(&mut self, i: usize, state: &State<N>) -> Result<bool, Error> {
        let Motion::Filippov { surface, .. } = self.motion else {
            return Ok(false);
        };
        if surface == i || !state.iter().all(|v| v.is_finite()) {
            return Ok(false);
        }
        if self.surface(surface, self.t, state)?.abs() > self.opt.surface_tol {
            return Ok(false);
        }
        let exits = exit_values(self.model, self.motion, self.t, state, &mut self.stats)?;
        Ok(exits.iter().all(|&e| e > 0.0))
    }

    /// Whether a reset to `state` leaves the current state unchanged within a hundredth of the
    /// integration tolerance (scaled norm `≤ 0.01`, the norm of the error control): such a jump
    /// changes nothing the integration could resolve.
    pub(super) fn is_fixed_point(&self, state: &State<N>) -> bool {
        scaled_norm(
            &(state - self.x),
            &self.x,
            state,
            self.opt.atol,
            self.opt.rtol,
            N,
        ) <= 0.01
    }

    /// Region switch from `alpha` to `beta` across surface `i`, reached moving in `d`:
    /// crossing if `beta`'s field carries on in `d`, Filippov sliding if it pushes back.
    pub(super) fn region(
        &mut self,
        i: usize,
        d: Direction,
        alpha: Md::Mode,
        beta: Md::Mode,
    ) -> Result<(), Error> {
        let before = self.motion;
        self.sides[i] = d.sign() as i8;
        if alpha == beta {
            return Ok(());
        }
        if self.opt.sliding != SlidingMethod::Off {
            let s = d.sign();
            let beta_pushes_back = self
                .contact(beta, i)?
                .is_some_and(|(dir, _)| dir.sign() * s < 0.0);
            // `alpha` reached the surface moving in `d`: `settle` found it so (`contact`), or
            // the step saw it cross. Where its normal component points back (a rounding of a
            // grazing: it crosses within the event tolerance, as the step saw), `beta` pushing
            // back still makes it a slide, which ends at once if `alpha` does turn back.
            if beta_pushes_back {
                self.motion = Motion::Filippov {
                    surface: i,
                    alpha,
                    beta,
                    alpha_side: -s as i8,
                };
                let _ = self.project(None)?;
                return self.log(i, EventKind::SlidingStart, before);
            }
        }
        self.motion = Motion::Mode(beta);
        self.log(i, EventKind::Crossing, before)
    }

    /// On region surface `i`, mode `m` moves into its own region (direction `d`, no
    /// transition that way) while the mode across the surface moves away into its region too:
    /// a repelling surface. Logs it and takes the mode on the positive side (`h > 0`).
    pub(super) fn repels(&mut self, i: usize, d: Direction, m: Md::Mode) -> Result<bool, Error> {
        if !matches!(
            self.model.transition(m, i, d, self.t, &self.x),
            Transition::None
        ) {
            return Ok(false);
        }
        let beta = match self.model.transition(m, i, d.reverse(), self.t, &self.x) {
            Transition::Switch(beta) if beta != m => beta,
            _ => return Ok(false),
        };
        if self.contact(beta, i)?.map(|(dir, _)| dir) != Some(d.reverse()) {
            return Ok(false);
        }
        let before = self.motion;
        let positive = if d == Direction::Rising { m } else { beta };
        self.motion = Motion::Mode(positive);
        self.sides[i] = 1;
        self.log(i, EventKind::Repelling, before)?;
        Ok(true)
    }

    /// Guarded jump on surface `i` from mode `m` to `mode` with reset state `state`.
    pub(super) fn jump(
        &mut self,
        i: usize,
        d: Direction,
        m: Md::Mode,
        mode: Md::Mode,
        state: State<N>,
    ) -> Result<(), Error> {
        if !state.iter().all(|v| v.is_finite()) {
            return Err(Error::NonFiniteReset {
                surface: SurfaceRef::of(self.model, i),
                at: self.here(),
            });
        }
        let before = self.motion;
        if self.opt.sliding != SlidingMethod::Off && mode == m {
            // The field presses on into the guard and the reset changes nothing (or the
            // approach's rate is below its own resolution, a contact of second order: the
            // rebounds are too small to resolve and accumulate at once): the chain of jumps is
            // the contact motion along the guard.
            let fixed = self.is_fixed_point(&state);
            let pressing = self
                .contact(m, i)?
                .filter(|&(dir, order)| dir == d && (fixed || order == 2));
            let chain = match pressing {
                Some((_, order)) => self.chains(m, i, d, order)?.then_some(order),
                None => None,
            };
            if let Some(order) = chain {
                self.motion = Motion::Constrained {
                    surface: i,
                    mode: m,
                    direction: d.sign() as i8,
                    order,
                };
                self.sides[i] = -d.sign() as i8;
                self.x = state;
                if !fixed {
                    let _ = self.project(None)?;
                }
                return self.log(i, EventKind::SlidingStart, before);
            }
        }
        self.sides[i] = self.side_after_reset(i, d, (m, mode), &state)?;
        self.x = state;
        if self.sides[i] == 0 && self.opt.locate_events {
            // In the guard's zero band with a new rate: the reset meant to land on the guard,
            // and is past it by the location's residue at the approach's rate. On it, `settle`
            // sees the contact that follows, if the field presses on (a state left behind the
            // guard with a rebound of zero would fall through it unseen).
            let hv = self.surface_here(i)?;
            self.x = onto_guard(self.model, i, self.t, &self.x, hv, &mut self.stats);
        }
        self.motion = Motion::Mode(mode);
        self.log(i, EventKind::Jump, before)?;
        self.check_zeno(i, d, mode)
    }

    /// The side of guard `i` after a jump from mode `m` that crossed it in direction `d` and
    /// reset the state to `state` in `mode`.
    ///
    /// A crossing that fired is consumed: a reset that leaves the guard's value in its zero
    /// band ([`on_surface`], at the larger of the rates before and after the jump: the
    /// crossing was located at the approach's rate) and its rate `dh/dt` as it was (the new mode's field at the reset
    /// state moves `h` as the old one did at the crossing, within `10⁻⁶` of the rate) counts as
    /// past the guard (`d`'s side), so the guard fires again only after the state has returned
    /// to the side it came from: a counter `n ← n + 1` on `x = 0` counts each crossing once. A
    /// reset in the zero band that changes the rate (an impact reversing or cancelling the
    /// approach, or a mode with another field) leaves the side to [`Self::settle`], which
    /// decides with the new field. A reset that moves the state back before the guard is on
    /// that side (a sawtooth).
    ///
    /// A reset that lands past its guard, beyond the zero band, where the new field heads back
    /// towards it while the new mode watches it in the same direction, is an
    /// [`Error::ResetPastGuard`]: the state would recross the guard against its direction and
    /// the jump meant to land on it (a ball reset below its floor falls through it). Without
    /// located events (the naive simulation) such a state is the rule, and its side is left to
    /// [`Self::settle`].
    fn side_after_reset(
        &mut self,
        i: usize,
        d: Direction,
        (m, mode): (Md::Mode, Md::Mode),
        state: &State<N>,
    ) -> Result<i8, Error> {
        let past = d.sign() as i8;
        let (t, x) = (self.t, self.x);
        let hr = self.surface(i, t, state)?;
        let f = mode_field(self.model, mode, t, state, &mut self.stats)?;
        let r = rate(self.model, mode, i, t, state, &f, &mut self.stats)?;
        let f0 = mode_field(self.model, m, t, &x, &mut self.stats)?;
        let r0 = rate(self.model, m, i, t, &x, &f0, &mut self.stats)?;
        // The crossing was located to the event tolerance at the approach's rate `r0`: the
        // reset state is that far past the guard at most, whatever the rebound's rate.
        if on_surface(hr, r.abs().max(r0.abs()), self.time_tol(t), state) {
            let unchanged = (r - r0).abs() <= 1e-6 * r0.abs().max(r.abs());
            return Ok(if unchanged { past } else { 0 });
        }
        if hr * d.sign() < 0.0 {
            return Ok(-past);
        }
        if !self.opt.locate_events {
            // The naive simulation applies crossings at the end of the step, past the guard.
            return Ok(0);
        }
        if r * d.sign() < 0.0 && self.model.watch(mode, i).admits(d) {
            return Err(Error::ResetPastGuard {
                surface: SurfaceRef::of(self.model, i),
                value: hr,
                at: at(self.model, t, &Motion::Mode(mode), state),
            });
        }
        Ok(past)
    }

    /// Whether flowing with `mode` and resetting, over and over, holds the state on guard `i`:
    /// the flow leaves the surface at contact order `order` (`h ∝ δ` for order 1, `h ∝ δ²` with
    /// `dh/dt ∝ δ` for order 2), and the reset, applied after the probe step `δ`, turns that
    /// departure back without enlarging it — `h` (order 1) or `dh/dt` (order 2) after the reset
    /// is zero or of the other sign, and no larger: a restitution `e ∈ [0, 1]` — or at least
    /// halves it on the same side (a projection that leaves a residue). The bounces
    /// then shrink by `e` each time and accumulate at once: the limit is the contact. A reset
    /// that leaves the departure alone (an identity, for instance), or one that enlarges it,
    /// lets the state leave the guard instead.
    pub(super) fn chains(
        &mut self,
        mode: Md::Mode,
        i: usize,
        d: Direction,
        order: u8,
    ) -> Result<bool, Error> {
        let (t, x) = (self.t, self.x);
        let f = mode_field(self.model, mode, t, &x, &mut self.stats)?;
        let delta = probe_step(&x, &f);
        let tf = t + delta;
        let xf = flow(self.model, mode, t, &x, &f, delta, &mut self.stats)?;
        let xr = match self.model.transition(mode, i, d, tf, &xf) {
            Transition::Jump { mode: m2, state } if m2 == mode => state,
            _ => return Ok(false),
        };
        let (free, reset) = if order == 1 {
            (self.surface(i, tf, &xf)?, self.surface(i, tf, &xr)?)
        } else {
            let ff = mode_field(self.model, mode, tf, &xf, &mut self.stats)?;
            let fr = mode_field(self.model, mode, tf, &xr, &mut self.stats)?;
            let free = rate(self.model, mode, i, tf, &xf, &ff, &mut self.stats)?;
            (
                free,
                rate(self.model, mode, i, tf, &xr, &fr, &mut self.stats)?,
            )
        };
        // Turned back with `e ≤ 1` (up to rounding of the probe), or at least halved on the
        // same side (a projection's residue).
        let turned = reset * free <= 0.0 && reset.abs() <= free.abs() * (1.0 + 1e-6);
        Ok(free != 0.0 && (turned || reset.abs() <= 0.5 * free.abs()))
    }

    /// Zeno detection after a jump on guard `i` (crossed in direction `d`) into `mode`: the
    /// intervals between jumps shrink, three in a row, and fall below
    /// `zeno_interval · max(1, |t|)`; or two in a row while the rebounds' heights `r⁺²/2|κ|`
    /// (`r⁺ = dh/dt` after the jump, `κ = d²h/dt²` of the free flight, pressing back) fall to
    /// `10⁷ ε (1 + ‖x‖∞)` (about `2e-9` of the state's size): the guard's value is a difference of numbers of the
    /// state's size (a floor at height `H`), and an impact located at a rebound speed `r⁺` is
    /// `ε ‖x‖/r⁺` off in time, which lower bounces would make dominate the estimate below.
    ///
    /// A rebound of zero (or rounded into the guard) at that level is a landing, left to
    /// [`Self::settle`]. The accumulation time: where two rebounds give a ratio
    /// `q = r⁺ₖ/r⁺ₖ₋₁ ∈ (0, 1)` and the flight presses back, from the velocities, `t + 2|r⁺|/(|κ| (1 − q))` (the sum of the
    /// flights `2 r⁺ qʲ/|κ|`, exact for a constant `κ`); otherwise from the intervals, the
    /// geometric series `t + Δₖ q/(1 − q)`, `q = Δₖ/Δₖ₋₁`.
    ///
    /// There the model's `zeno` clause ([`Model::at_zeno`]) decides; without one, impacts
    /// whose flight presses back into the guard continue as contact from the accumulation
    /// point ([`Self::accumulate`]), the physical limit; otherwise the run ends with
    /// [`Termination::Zeno`].
    pub(super) fn check_zeno(
        &mut self,
        i: usize,
        d: Direction,
        mode: Md::Mode,
    ) -> Result<(), Error> {
        let last = self.zeno[i];
        let dt = self.t - last.t;
        let shrinking = if dt < last.dt { last.shrinking + 1 } else { 0 };
        let (t, x) = (self.t, self.x);
        let f = mode_field(self.model, mode, t, &x, &mut self.stats)?;
        let rebound = rate(self.model, mode, i, t, &x, &f, &mut self.stats)?;
        self.zeno[i] = Bounces {
            t,
            dt,
            shrinking,
            rebound,
        };
        if shrinking < 2 {
            return Ok(());
        }
        let kappa = rate_change(self.model, mode, i, t, &x, &f, &mut self.stats)?;
        let at_rounding =
            rebound * rebound / (2.0 * kappa.abs()) <= 1e7 * f64::EPSILON * (1.0 + x.amax());
        if rebound * d.sign() >= 0.0 && at_rounding {
            // A rebound of zero, or one that rounding turned into the guard, is a landing:
            // `settle` turns it into contact where the field presses on.
            return Ok(());
        }
        // Two rebounds give the ratio; rebounds that alternate in sign (a guard watched both
        // ways) give no flights.
        let q = rebound / last.rebound;
        let presses_back = kappa * d.sign() > 0.0;
        let flights =
            (presses_back && q > 0.0 && q < 1.0).then(|| 2.0 * (rebound / kappa).abs() / (1.0 - q));
        let small = shrinking >= 3 && dt < self.opt.zeno_interval * t.abs().max(1.0);
        if !(small || (flights.is_some() && at_rounding)) {
            return Ok(());
        }
        let tz = match flights {
            Some(rest) => t + rest,
            None => {
                let q = dt / last.dt;
                t + dt * q / (1.0 - q)
            }
        };
        let before = self.motion;
        match self.model.at_zeno(mode, i, tz, &self.x) {
            Some((m2, x2)) => {
                if !x2.iter().all(|v| v.is_finite()) {
                    return Err(Error::NonFiniteReset {
                        surface: SurfaceRef::of(self.model, i),
                        at: self.here(),
                    });
                }
                self.t = tz.min(self.t_end);
                self.x = x2;
                self.motion = Motion::Mode(m2);
                self.sides[i] = 0;
                self.zeno[i] = Bounces::default();
                self.log(i, EventKind::Zeno, before)
            }
            // Into contact: from a mode (not inside a slide), with a method that follows
            // contacts; an accumulation past the end of the span is taken at the end.
            None if flights.is_some()
                && matches!(before, Motion::Mode(_))
                && self.opt.sliding == SlidingMethod::Filippov
                && self.accumulate(i, d, mode, tz.min(self.t_end))? =>
            {
                self.zeno[i] = Bounces::default();
                self.log(i, EventKind::Zeno, before)
            }
            None => {
                self.termination = Termination::Zeno {
                    time: tz,
                    surface: i,
                    mode,
                    x: self.x,
                };
                self.log(i, EventKind::Zeno, before)
            }
        }
    }

    /// Impacts of `mode` on guard `i` (crossed in direction `d`) that accumulate at `tz`
    /// continue as contact there: the state moves to `tz` with the contact velocity (the
    /// bounces in between are shorter than the integration resolves) and onto
    /// `{h = 0, dh/dt = 0}`, and the contact motion of second order begins where the free
    /// field presses into the guard there; where it does not, the state leaves the guard at
    /// once in `mode`, moving with it. Returns `false` where the contact velocity cannot be
    /// formed (no impact direction), and the run ends at the Zeno point.
    fn accumulate(
        &mut self,
        i: usize,
        d: Direction,
        mode: Md::Mode,
        tz: f64,
    ) -> Result<bool, Error> {
        let (t, x) = (self.t, self.x);
        let contact = Motion::Constrained {
            surface: i,
            mode,
            direction: d.sign() as i8,
            order: 2,
        };
        let f = mode_field(self.model, mode, t, &x, &mut self.stats)?;
        let Ok(contact_point) =
            contact_velocity(self.model, mode, i, d, 2, t, &x, &f, &mut self.stats)
        else {
            return Ok(false);
        };
        let v = contact_point.v;
        // The bounces in between are below resolution: the samples there are on the contact,
        // moved with its velocity and put on the guard (the guard may move meanwhile).
        self.motion = contact;
        self.emit_outputs(tz, |_, to| x + v * (to - t));
        self.t = tz;
        self.x = x + v * (tz - t);
        let _ = self.project(None)?;
        let presses = exit_values(self.model, contact, self.t, &self.x, &mut self.stats)?[0] > 0.0;
        if !presses {
            // Accumulated where the contact force vanishes: the state leaves the guard at
            // once, moving with it.
            self.motion = Motion::Mode(mode);
        }
        self.sides[i] = -d.sign() as i8;
        Ok(true)
    }

    /// [`Error::IntersectionSliding`] on `surfaces` for `reason`, at the current point.
    pub(super) fn intersection_sliding(&self, surfaces: &[usize], reason: &'static str) -> Error {
        Error::IntersectionSliding {
            surfaces: surfaces
                .iter()
                .map(|&s| SurfaceRef::of(self.model, s))
                .collect(),
            reason,
            at: self.here(),
        }
    }

    /// [`Error::EventLimit`] for `limit`, naming the distinct events among the last `last` of
    /// the log (surface, kind, motion after; in order of first occurrence, at most
    /// [`CHAIN_LINKS`]).
    fn event_limit(&self, limit: usize, last: usize) -> Error {
        let mut chain: Vec<ChainLink> = Vec::new();
        let from = self.events.len().saturating_sub(last);
        for e in &self.events[from..] {
            let link = ChainLink {
                surface: SurfaceRef::of(self.model, e.surface),
                kind: e.kind,
                after: e.after.named(|i| self.model.surface_name(i)).to_string(),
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

    /// Appends an event to the log, enforcing the event limits.
    pub(super) fn log(
        &mut self,
        surface: usize,
        kind: EventKind,
        before: Motion<Md::Mode>,
    ) -> Result<(), Error> {
        if self.motion != before || kind == EventKind::Jump {
            self.stats.mode_switches += 1;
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
            return Err(self.event_limit(self.opt.max_events, CHAIN_WINDOW));
        }
        if (self.t - self.instant).abs() <= self.time_tol(self.t) {
            self.events_at_instant += 1;
            if self.events_at_instant > self.opt.max_events_per_instant {
                let n = self.events_at_instant;
                return Err(self.event_limit(self.opt.max_events_per_instant, n));
            }
        } else {
            self.instant = self.t;
            self.events_at_instant = 1;
        }
        Ok(())
    }

    /// Examines every surface the state sits on (after an event and at the start) and decides,
    /// with the current field, which side it is on or which event happens at once.
    ///
    /// A surface counts as "on" when the field would reach it within the event tolerance
    /// ([`on_surface`]).
    /// If the field is tangent to it, the side is the one before a watched crossing; if the
    /// field crosses it in a watched direction, that crossing happens now; otherwise the side
    /// is the one the field moves to. A sliding motion keeps the side of each surface it does
    /// not slide on while the state is within `surface_tol` of it (or in its zero band): there
    /// the sign of `h` is rounding or the projection's residue, and the side is the one the
    /// transition into the motion chose.
    pub(super) fn settle(&mut self) -> Result<(), Error> {
        let first_event = self.events.len();
        let mut i = 0;
        let mut guard = 0;
        // The velocity at the current point, evaluated once per pass over the surfaces.
        let mut velocity: Option<State<N>> = None;
        while i < S && self.termination == Termination::Completed {
            let hv = self.surface_here(i)?;
            if self.motion.slides_on(i) {
                i += 1;
                continue;
            }
            let m = self.motion.base_mode();
            let f = match velocity {
                Some(f) => f,
                None => {
                    let f = if self.motion.is_sliding() {
                        motion_velocity(self.model, self.motion, self.t, &self.x, &mut self.stats)?
                    } else {
                        mode_field(self.model, m, self.t, &self.x, &mut self.stats)?
                    };
                    *velocity.insert(f)
                }
            };
            let r = rate(self.model, m, i, self.t, &self.x, &f, &mut self.stats)?;
            let on = on_surface(hv, r, self.time_tol(self.t), &self.x);
            let watch = self.watch(i);
            if !on || watch == Watch::Ignore || self.motion.is_sliding() {
                if self.motion.is_sliding()
                    && self.sides[i] != 0
                    && (on || hv.abs() <= self.opt.surface_tol)
                {
                    // On the surface the sign of `h` is rounding (or the projection's residue
                    // at a corner); the side is the one the transition chose.
                } else if !self.motion.is_sliding()
                    && self.sides[i] != 0
                    && hv * f64::from(self.sides[i]) < 0.0
                    && hv.abs() <= self.opt.surface_tol
                    && self.side_of_mode(m, i) == Some(self.sides[i])
                {
                    // A mode just entered (a corner left, a slide ended) within `surface_tol`
                    // of a region surface, behind it by the projection's residue: the side is
                    // the mode's own, which the transition chose. The first step finds the
                    // state moving into it, or a crossing at its start.
                } else if hv != 0.0 {
                    self.sides[i] = if hv > 0.0 { 1 } else { -1 };
                } else if self.sides[i] == 0 {
                    self.sides[i] = 1;
                }
                i += 1;
                continue;
            }
            if self.opt.sliding == SlidingMethod::Off {
                // The naive simulation decides at the end of the next step; exactly on the
                // surface, the state is before the crossing the field is heading for.
                self.sides[i] = if hv != 0.0 {
                    hv.signum() as i8
                } else {
                    match self.contact(m, i)? {
                        // Already past the surface in `d` (the crossing just handled), or not.
                        Some((d, _)) if self.sides[i] == d.sign() as i8 => self.sides[i],
                        Some((d, _)) => -d.sign() as i8,
                        None => self.tangent_side(m, i, watch, hv),
                    }
                };
                i += 1;
                continue;
            }
            // The direction the field moves h in: by its rate, or at a tangency by its
            // curvature (a contact of second order).
            let Some((d, order)) = self.contact(m, i)? else {
                self.sides[i] = self.tangent_side(m, i, watch, hv);
                i += 1;
                continue;
            };
            if !watch.admits(d) || self.sides[i] == d.sign() as i8 {
                // Not an event, or the state has already passed the surface in `d`.
                self.sides[i] = d.sign() as i8;
                if order == 1 && watch.admits(d.reverse()) {
                    self.bound_bounce(m, i, r)?;
                }
                i += 1;
                continue;
            }
            let before = (self.motion, self.x, self.events.len());
            self.sides[i] = -d.sign() as i8;
            if !self.repels(i, d, m)? {
                self.cross(i, d)?;
            }
            guard += 1;
            if guard > self.opt.max_events_per_instant {
                let n = self.events.len() - first_event;
                let n = if n == 0 { CHAIN_WINDOW } else { n };
                return Err(self.event_limit(self.opt.max_events_per_instant, n));
            }
            // Anything changed: examine every surface again from the start.
            i = if (self.motion, self.x, self.events.len()) != before {
                velocity = None;
                0
            } else {
                i + 1
            };
        }
        Ok(())
    }
}
