//! Zeno detection: jumps on one guard at shrinking intervals, the accumulation point they
//! converge to, and the contact that continues past it.

use super::Engine;
use crate::error::{Error, Fault, SurfaceRef};
use crate::event::EventKind;
use crate::geometry::rate_change;
use crate::model::{Direction, Model};
use crate::motion::Contact;
use crate::motion::Motion;
use crate::options::SlidingMethod;
use crate::sliding::constrained::contact_velocity;
use crate::sliding::exit_values;
use crate::stepper::Stepper;
use crate::trajectory::Termination;

/// The jumps on one guard so far, for Zeno detection ([`Engine::check_zeno`]).
#[derive(Clone, Copy, Debug)]
pub(super) struct Bounces {
    /// Time of the last jump.
    t: f64,
    /// Interval before it.
    dt: f64,
    /// How many intervals in a row have shrunk.
    shrinking: u32,
    /// The rate `dh/dt` after the last jump (the rebound), for the ratio of two rebounds.
    rebound: f64,
}

impl Default for Bounces {
    fn default() -> Self {
        Bounces {
            t: f64::NAN,
            dt: f64::NAN,
            shrinking: 0,
            rebound: f64::NAN,
        }
    }
}

impl<'a, Md, St, const N: usize, const S: usize> Engine<'a, Md, St, N, S>
where
    Md: Model<N, S>,
    St: Stepper<N>,
{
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
    ) -> Result<(), Fault> {
        let last = self.zeno[i];
        let dt = self.t - last.t;
        let shrinking = if dt < last.dt { last.shrinking + 1 } else { 0 };
        let (t, x) = (self.t, self.x);
        let f = self.probe.field(mode, t, &x)?;
        let rebound = self.probe.rate(mode, i, t, &x, &f)?;
        self.zeno[i] = Bounces {
            t,
            dt,
            shrinking,
            rebound,
        };
        if shrinking < 2 {
            return Ok(());
        }
        let kappa = rate_change(&mut self.probe, mode, i, t, &x, &f)?;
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
        match self.probe.model.at_zeno(mode, i, tz, &self.x) {
            Some((m2, x2)) => {
                if !x2.iter().all(|v| v.is_finite()) {
                    return Err(Fault::from(Error::NonFiniteReset {
                        surface: SurfaceRef::of(self.probe.model, i),
                        at: self.here(),
                    }));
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
    ) -> Result<bool, Fault> {
        let (t, x) = (self.t, self.x);
        let on = Contact {
            surface: i,
            mode,
            direction: d,
            order: 2,
        };
        let contact = Motion::Constrained(on);
        let f = self.probe.field(mode, t, &x)?;
        let Ok(contact_point) = contact_velocity(&mut self.probe, on, t, &x, &f) else {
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
        let presses = exit_values(&mut self.probe, contact, self.t, &self.x)?[0] > 0.0;
        if !presses {
            // Accumulated where the contact force vanishes: the state leaves the guard at
            // once, moving with it.
            self.motion = Motion::Mode(mode);
        }
        self.sides[i] = -d.sign() as i8;
        Ok(true)
    }
}
