//! What a crossing does: region switches (crossing, Filippov sliding, repelling), guarded jumps
//! (and the constrained sliding a chain of them becomes), Zeno, the event log, and settling the
//! state on the surfaces it sits on.

use super::Engine;
use crate::error::Error;
use crate::intersection::corner_point;
use crate::model::{Direction, Model, State, Transition, Watch};
use crate::options::SlidingMethod;
use crate::sliding::{
    exit_values, filippov_point_checked, flow, mode_field, motion_velocity, probe_step, rate,
};
use crate::stepper::{scaled_norm, Stepper};
use crate::trajectory::{Event, EventKind, Motion, Termination};

impl<'a, Md, St, const N: usize, const S: usize> Engine<'a, Md, St, N, S>
where
    Md: Model<N, S>,
    St: Stepper<N>,
{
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
                Motion::Filippov {
                    surface,
                    alpha,
                    beta,
                    alpha_side,
                } if self.opt.sliding == SlidingMethod::Filippov
                    && next != alpha
                    && self.enter_intersection(i, d, surface, [alpha, beta], alpha_side)? =>
                {
                    return Ok(());
                }
                Motion::Intersection { surfaces, .. } => {
                    return Err(Error::IntersectionSliding {
                        surfaces,
                        reason: "a third region surface is reached",
                        at: self.here(),
                    })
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
                    return self.check_zeno(i, mode);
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

    /// Sliding on surface `s` between `alpha` (on the `alpha_side` of `s`) and `beta`, the state
    /// reaches region surface `j` in direction `d` (`modes = [alpha, beta]`). The state is trapped on the intersection when on the
    /// far side of `j` both modes press into `s` too and their sliding motion on `s` returns
    /// to `j`; it then slides on the intersection with the bilinear field, provided its
    /// weights `λ` lie in the unit square (within `1e-9`). Returns whether it does.
    fn enter_intersection(
        &mut self,
        j: usize,
        d: Direction,
        s: usize,
        modes: [Md::Mode; 2],
        alpha_side: i8,
    ) -> Result<bool, Error> {
        let [alpha, beta] = modes;
        let (t, x) = (self.t, self.x);
        // The modes across `j`, asked at points just off `s` on each mode's own side (back
        // along its field, which presses into `s`): on `s` itself a model that finds regions
        // by the signs of the other surfaces could answer for either side.
        let mut across = |m: Md::Mode| -> Result<Option<Md::Mode>, Error> {
            let f = mode_field(self.model, m, t, &x, &mut self.stats)?;
            let tau = f64::EPSILON.sqrt() * (1.0 + x.amax()) / (1.0 + f.amax());
            Ok(match self.model.transition(m, j, d, t, &(x - f * tau)) {
                Transition::Switch(next) if next != m => Some(next),
                _ => None,
            })
        };
        let (Some(alpha2), Some(beta2)) = (across(alpha)?, across(beta)?) else {
            return Ok(false);
        };
        let far = filippov_point_checked(self.model, s, alpha2, beta2, t, &x, &mut self.stats)?;
        let side = f64::from(alpha_side);
        if !(far.na * side < 0.0 && far.nb * side > 0.0) {
            return Ok(false);
        }
        let returns = rate(
            self.model,
            alpha2,
            j,
            t,
            &x,
            &far.velocity(),
            &mut self.stats,
        )?;
        if returns * d.sign() >= 0.0 {
            return Ok(false);
        }
        // Corner c = c₀ + 2c₁ of the surfaces in index order; cₖ = 1 on the positive side.
        let surfaces = if s < j { [s, j] } else { [j, s] };
        let corner = |on_s_positive: bool, on_j_positive: bool| {
            let (b_s, b_j) = (usize::from(on_s_positive), usize::from(on_j_positive));
            if s < j {
                b_s + 2 * b_j
            } else {
                b_j + 2 * b_s
            }
        };
        let (a_pos, j_pos) = (alpha_side > 0, d == Direction::Rising);
        let mut around = [alpha; 4];
        around[corner(a_pos, !j_pos)] = alpha;
        around[corner(!a_pos, !j_pos)] = beta;
        around[corner(a_pos, j_pos)] = alpha2;
        around[corner(!a_pos, j_pos)] = beta2;
        let point = corner_point(self.model, surfaces, around, t, &x, &mut self.stats)?;
        let inside = point
            .weights()
            .is_some_and(|l| l.iter().all(|&v| (-1e-9..=1.0 + 1e-9).contains(&v)));
        if !inside {
            return Ok(false);
        }
        let before = self.motion;
        self.motion = Motion::Intersection {
            surfaces,
            modes: around,
            entered: corner(a_pos, !j_pos) as u8,
        };
        self.sides[j] = d.sign() as i8;
        let _ = self.project(None)?;
        self.log(j, EventKind::SlidingStart, before)?;
        Ok(true)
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
            let (t, x) = (self.t, self.x);
            let p = filippov_point_checked(self.model, i, alpha, beta, t, &x, &mut self.stats)?;
            let s = d.sign();
            let beta_pushes_back = self
                .contact(beta, i)?
                .is_some_and(|(dir, _)| dir.sign() * s < 0.0);
            let alpha_pushes_on = p.na * s > 0.0;
            if beta_pushes_back && alpha_pushes_on {
                self.motion = Motion::Filippov {
                    surface: i,
                    alpha,
                    beta,
                    alpha_side: -s as i8,
                };
                let _ = self.project(None)?;
                return self.log(i, EventKind::SlidingStart, before);
            }
            if beta_pushes_back {
                // Both fields point away from the surface into their own regions: repelling.
                // The state is on the surface; by convention the mode on the positive side
                // (h > 0) is taken.
                let positive = if s > 0.0 { beta } else { alpha };
                self.motion = Motion::Mode(positive);
                self.sides[i] = 1;
                return self.log(i, EventKind::Repelling, before);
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
                surface: i,
                at: self.here(),
            });
        }
        let before = self.motion;
        if self.opt.sliding != SlidingMethod::Off && mode == m && self.is_fixed_point(&state) {
            // The reset would change nothing and the field presses on into the guard: the
            // chain of jumps is a sliding motion along the guard.
            let pressing = self.contact(m, i)?.filter(|&(dir, _)| dir == d);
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
                return self.log(i, EventKind::SlidingStart, before);
            }
        }
        if !self.is_fixed_point(&state) {
            // The reset moved the state: which side of the guard it is on now is for `settle`
            // to decide with the new field.
            self.sides[i] = 0;
        } else {
            self.sides[i] = d.sign() as i8;
        }
        self.x = state;
        self.motion = Motion::Mode(mode);
        self.log(i, EventKind::Jump, before)?;
        self.check_zeno(i, mode)
    }

    /// Whether flowing with `mode` and resetting, over and over, holds the state on guard `i`:
    /// the flow leaves the surface at contact order `order` (`h ∝ δ` for order 1, `h ∝ δ²` with
    /// `dh/dt ∝ δ` for order 2) and the reset undoes that departure — it brings `h` back for
    /// order 1, or cancels `dh/dt` for order 2 — to at most half, at the probe step `δ` after
    /// which the reset is applied. A reset that leaves the departure alone (an identity, for instance)
    /// lets the state pass through the guard instead.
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
        if order == 1 {
            let free = self.surface(i, tf, &xf)?;
            let reset = self.surface(i, tf, &xr)?;
            Ok(reset.abs() <= 0.5 * free.abs())
        } else {
            let ff = mode_field(self.model, mode, tf, &xf, &mut self.stats)?;
            let fr = mode_field(self.model, mode, tf, &xr, &mut self.stats)?;
            let free = rate(self.model, mode, i, tf, &xf, &ff, &mut self.stats)?;
            let reset = rate(self.model, mode, i, tf, &xr, &fr, &mut self.stats)?;
            Ok(reset.abs() <= 0.5 * free.abs())
        }
    }

    /// Zeno detection: the intervals between jumps on surface `i` shrink (three in a row) and
    /// fall below `zeno_interval · max(1, |t|)`. The accumulation time of the geometric series
    /// with ratio `q = Δₖ/Δₖ₋₁` is `t + Δₖ q/(1 − q)`.
    pub(super) fn check_zeno(&mut self, i: usize, mode: Md::Mode) -> Result<(), Error> {
        let (last_t, last_dt, shrinking) = self.zeno[i];
        let dt = self.t - last_t;
        let shrinking = if dt < last_dt { shrinking + 1 } else { 0 };
        self.zeno[i] = (self.t, dt, shrinking);
        if !(shrinking >= 3 && dt < self.opt.zeno_interval * self.t.abs().max(1.0)) {
            return Ok(());
        }
        let q = dt / last_dt;
        let tz = self.t + dt * q / (1.0 - q);
        let before = self.motion;
        match self.model.at_zeno(mode, i, tz, &self.x) {
            Some((m2, x2)) => {
                if !x2.iter().all(|v| v.is_finite()) {
                    return Err(Error::NonFiniteReset {
                        surface: i,
                        at: self.here(),
                    });
                }
                self.t = tz.min(self.t_end);
                self.x = x2;
                self.motion = Motion::Mode(m2);
                self.sides[i] = 0;
                self.zeno[i] = (f64::NAN, f64::NAN, 0);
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
            return Err(Error::EventLimit {
                limit: self.opt.max_events,
                at: self.here(),
            });
        }
        if (self.t - self.instant).abs() <= self.time_tol(self.t) {
            self.events_at_instant += 1;
            if self.events_at_instant > self.opt.max_events_per_instant {
                return Err(Error::EventLimit {
                    limit: self.opt.max_events_per_instant,
                    at: self.here(),
                });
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
    /// A surface counts as "on" when `|h| ≤ surface_tol + 4 |dh/dt| event_tol max(1,|t|)`.
    /// If the field is tangent to it, the side is the one before a watched crossing; if the
    /// field crosses it in a watched direction, that crossing happens now; otherwise the side
    /// is the one the field moves to.
    pub(super) fn settle(&mut self) -> Result<(), Error> {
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
            let on = hv.abs() <= self.opt.surface_tol + 4.0 * r.abs() * self.time_tol(self.t);
            let watch = self.watch(i);
            if !on || watch == Watch::Ignore || self.motion.is_sliding() {
                if hv != 0.0 {
                    self.sides[i] = if hv > 0.0 { 1 } else { -1 };
                } else if self.sides[i] == 0 {
                    self.sides[i] = 1;
                }
                i += 1;
                continue;
            }
            let pre_crossing_side = match watch {
                Watch::Rising => -1,
                Watch::Falling => 1,
                _ if hv < 0.0 => -1,
                _ => 1,
            };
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
                        None => pre_crossing_side,
                    }
                };
                i += 1;
                continue;
            }
            // The direction the field moves h in: by its rate, or at a tangency by its
            // curvature (a contact of second order).
            let Some((d, _)) = self.contact(m, i)? else {
                self.sides[i] = pre_crossing_side;
                i += 1;
                continue;
            };
            if !watch.admits(d) || self.sides[i] == d.sign() as i8 {
                // Not an event, or the state has already passed the surface in `d`.
                self.sides[i] = d.sign() as i8;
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
                return Err(Error::EventLimit {
                    limit: self.opt.max_events_per_instant,
                    at: self.here(),
                });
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
