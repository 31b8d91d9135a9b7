//! Guarded jumps: the reset, the side the state lands on, a jump that keeps sliding, and a
//! chain of jumps at one instant.

use super::regions::on_surface;
use super::Engine;
use crate::error::{Error, Fault, SurfaceRef};
use crate::eval::at;
use crate::event::EventKind;
use crate::geometry::{curvature, flow, onto_guard, probe_step};
use crate::model::{Direction, Model, State, Transition};
use crate::motion::Motion;
use crate::motion::{Contact, Slide};
use crate::options::SlidingMethod;
use crate::sliding::exit_values;
use crate::stepper::{scaled_norm, Stepper};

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
    pub(super) fn bound_bounce(&mut self, m: Md::Mode, i: usize, r: f64) -> Result<(), Fault> {
        let kappa = curvature(&mut self.probe, m, i, self.t, &self.x)?;
        if kappa * r < 0.0 {
            let flight = 2.0 * (r / kappa).abs();
            self.bounce = self
                .bounce
                .min(flight.max(self.tol.shortest_flight(self.t)));
        }
        Ok(())
    }

    /// Whether a jump on another surface `i` to `state` (same mode) leaves a Filippov sliding
    /// motion in place: the reset keeps the state on the sliding surface
    /// (`|h| ≤ surface_tol`) and both fields still press into it there (both exit values
    /// positive). The sliding then goes on from the reset state with one `Jump` event, instead
    /// of ending, jumping and starting again.
    pub(super) fn jump_keeps_sliding(&mut self, i: usize, state: &State<N>) -> Result<bool, Fault> {
        let Motion::Filippov(Slide { surface, .. }) = self.motion else {
            return Ok(false);
        };
        if surface == i || !state.iter().all(|v| v.is_finite()) {
            return Ok(false);
        }
        if self.surface(surface, self.t, state)?.abs() > self.opt.surface_tol {
            return Ok(false);
        }
        let exits = exit_values(&mut self.probe, self.motion, self.t, state)?;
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

    /// Guarded jump on surface `i` from mode `m` to `mode` with reset state `state`.
    pub(super) fn jump(
        &mut self,
        i: usize,
        d: Direction,
        m: Md::Mode,
        mode: Md::Mode,
        state: State<N>,
    ) -> Result<(), Fault> {
        if !state.iter().all(|v| v.is_finite()) {
            return Err(Fault::from(Error::NonFiniteReset {
                surface: SurfaceRef::of(self.probe.model, i),
                at: self.here(),
            }));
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
                self.motion = Motion::Constrained(Contact {
                    surface: i,
                    mode: m,
                    direction: d,
                    order,
                });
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
            self.x = onto_guard(&mut self.probe, i, self.t, &self.x, hv);
        }
        self.motion = Motion::Mode(mode);
        // A switch's side is the one the new mode carries (its field reads it): the state may
        // have landed on the switch (it slid along it before the jump), where `h`'s sign says
        // nothing and a side kept from before would hide the crossing the field makes.
        for j in (0..S).filter(|&j| j != i) {
            if let Some(side) = self.probe.model.switch_side(mode, j) {
                self.sides[j] = side.as_i8();
            }
        }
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
    ) -> Result<i8, Fault> {
        let past = d.sign() as i8;
        let (t, x) = (self.t, self.x);
        let hr = self.surface(i, t, state)?;
        let f = self.probe.field(mode, t, state)?;
        let r = self.probe.rate(mode, i, t, state, &f)?;
        let f0 = self.probe.field(m, t, &x)?;
        let r0 = self.probe.rate(m, i, t, &x, &f0)?;
        // The crossing was located to the event tolerance at the approach's rate `r0`: the
        // reset state is that far past the guard at most, whatever the rebound's rate.
        if on_surface(hr, r.abs().max(r0.abs()), self.tol.on_surface(t), state) {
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
        if r * d.sign() < 0.0 && self.probe.model.watch(mode, i).admits(d) {
            return Err(Fault::from(Error::ResetPastGuard {
                surface: SurfaceRef::of(self.probe.model, i),
                value: hr,
                at: at(self.probe.model, t, &Motion::Mode(mode), state),
            }));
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
    fn chains(&mut self, mode: Md::Mode, i: usize, d: Direction, order: u8) -> Result<bool, Fault> {
        let (t, x) = (self.t, self.x);
        let f = self.probe.field(mode, t, &x)?;
        let delta = probe_step(&x, &f);
        let tf = t + delta;
        let xf = flow(&mut self.probe, mode, t, &x, &f, delta)?;
        let xr = match self.probe.model.transition(mode, i, d, tf, &xf) {
            Transition::Jump { mode: m2, state } if m2 == mode => state,
            _ => return Ok(false),
        };
        let (free, reset) = if order == 1 {
            (self.surface(i, tf, &xf)?, self.surface(i, tf, &xr)?)
        } else {
            let ff = self.probe.field(mode, tf, &xf)?;
            let fr = self.probe.field(mode, tf, &xr)?;
            let free = self.probe.rate(mode, i, tf, &xf, &ff)?;
            (free, self.probe.rate(mode, i, tf, &xr, &fr)?)
        };
        // Turned back with `e ≤ 1` (up to rounding of the probe), or at least halved on the
        // same side (a projection's residue).
        let turned = reset * free <= 0.0 && reset.abs() <= free.abs() * (1.0 + 1e-6);
        Ok(free != 0.0 && (turned || reset.abs() <= 0.5 * free.abs()))
    }
}
