//! Questions about the model around the current point, which change nothing of the run (the
//! model is evaluated through the probe, counted): whether a state is on a surface, whether a
//! mode's field makes a contact with a surface and of which order, the region mode across a
//! surface, and the side of a surface on which a mode lives. The effects (`transition`,
//! `settle`, `slide`) ask them; they ask nothing of the effects.

use super::Engine;
use crate::error::Fault;
use crate::geometry::{rate_change, rate_estimate};
use crate::model::{Direction, Model, State, Transition, Watch};
use crate::stepper::Stepper;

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
    /// How the field of `mode` moves `h_i` at the current point: the direction and the order of
    /// contact — 1 when the rate `dh/dt` is nonzero beyond its error estimate (see
    /// [`rate_estimate`]) and beyond what it changes by over the event tolerance `τ` along the
    /// flow (`|r| > |r(t + τ) − r(t)|`: otherwise the rate vanishes within the tolerance to
    /// which events are located, as it does at a located tangential exit from sliding, where
    /// its sign is rounding); 2 when the rate vanishes so and the curvature `d²h/dt²` does not
    /// (`|d²h/dt²| > 1e-6 (1 + ‖f‖∞)²`, above the accuracy of its difference) — or
    /// `None` when the field is flat to second order.
    pub(super) fn contact(
        &mut self,
        mode: Md::Mode,
        i: usize,
    ) -> Result<Option<(Direction, u8)>, Fault> {
        let f = self.probe.field(mode, self.t, &self.x)?;
        let (r, err) = rate_estimate(&mut self.probe, i, self.t, &self.x, &f);
        if r.abs() > 4.0 * err {
            let tau = self.tol.tangency(self.t);
            let (t1, x1) = (self.t + tau, self.x + f * tau);
            let f1 = self.probe.field(mode, t1, &x1)?;
            let r0 = self.probe.rate(mode, i, self.t, &self.x, &f)?;
            let r1 = self.probe.rate(mode, i, t1, &x1, &f1)?;
            if r.abs() > (r1 - r0).abs() {
                return Ok(Direction::of_rate(r).map(|d| (d, 1)));
            }
        }
        let c = rate_change(&mut self.probe, mode, i, self.t, &self.x, &f)?;
        if c.abs() <= 1e-6 * (1.0 + f.amax()).powi(2) {
            Ok(None)
        } else {
            Ok(Direction::of_rate(c).map(|d| (d, 2)))
        }
    }

    /// The region mode across surface `s` from mode `m`, crossing it in direction `d`, asked at
    /// a point just off the surfaces on `m`'s own side (back along its field by
    /// `√ε (1 + ‖x‖∞)/(1 + ‖f‖∞)`): on a surface itself a model that finds regions by the
    /// signs of the other surfaces could answer for either side. `None` when the crossing is
    /// not a switch to another mode.
    pub(super) fn mode_across(
        &mut self,
        m: Md::Mode,
        s: usize,
        d: Direction,
    ) -> Result<Option<Md::Mode>, Fault> {
        let (t, x) = (self.t, self.x);
        let f = self.probe.field(m, t, &x)?;
        let tau = f64::EPSILON.sqrt() * (1.0 + x.amax()) / (1.0 + f.amax());
        Ok(
            match self.probe.model.transition(m, s, d, t, &(x - f * tau)) {
                Transition::Switch(next) if next != m => Some(next),
                _ => None,
            },
        )
    }

    /// The side of watched surface `i` (value `hv`) for mode `m` whose field is tangent to it
    /// at the current point: the side before a crossing it watches for; watched both ways (a
    /// region surface), the mode's own where its transitions tell it (the sign of `h` on the
    /// surface is rounding, and a tangent field does not move the state off), else the sign
    /// of `h`, else the side recorded.
    pub(super) fn tangent_side(&self, m: Md::Mode, i: usize, watch: Watch, hv: f64) -> i8 {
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
    pub(super) fn side_of_mode(&self, m: Md::Mode, i: usize) -> Option<i8> {
        let (t, x) = (self.t, &self.x);
        let switches = |d: Direction| matches!(self.probe.model.transition(m, i, d, t, x), Transition::Switch(n) if n != m);
        match (switches(Direction::Rising), switches(Direction::Falling)) {
            (true, false) => Some(-1),
            (false, true) => Some(1),
            _ => None,
        }
    }
}
