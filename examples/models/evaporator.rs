//! The evaporator vessel with an overflow pipe (seed Figs. 1, 8–11, 20, 21).
//!
//! State `(L, p)`: the level in the tank (the tank's pressure-like variable, capacitance `C`) and
//! the momentum of the fluid in the overflow pipe. Surface `h = L − Lth`.
//!
//! * `Closed` (`L < Lth`, seed eq. 1): `p' = −(Rpipe/I) p`, `L' = −L/(Rb C) + fin/C`
//! * `Open` (`L > Lth`, seed eq. 2): `p' = −(Rpipe/I) p + L`, `L' = −p/(I C) − L/(Rb C) + fin/C`
//!
//! Parameters of seed Fig. 10: `Rb = 1, Rpipe = 0.5, I = 0.5, C = 15, fin = 0.25`. The value
//! of `Lth` is not legible in the extracted text. The steady level of `Closed` is
//! `fin Rb = 0.25`, that of `Open` is `fin/(1/Rb + 1/Rpipe) = 0.0833`:
//!
//! * `Lth = 0.08`, below the open steady level: the tank settles in `Open` after one crossing
//!   (the seed's Fig. 8 case; the figures place the surface near 0.08);
//! * `Lth = 0.15`, between the two steady levels: `Closed` always pushes the level up at the
//!   surface and `Open` pushes it down once `p > I (fin − Lth/Rb)`, so the state slides along
//!   `L = Lth` (Figs. 9–11, 20, 21). On the surface Filippov's construction gives
//!   `p' = −(Rpipe/I) p + I (fin − Lth/Rb) Lth/p`, which has the rest point
//!   `p* = √(I² (fin − Lth/Rb) Lth/Rpipe)`: the state slides into a rest point on the surface.
//!
//! `fin_ramp` raises the inflow linearly after `t_ramp` (`fin(t) = fin + fin_ramp (t − t_ramp)⁺`),
//! so that the open mode's field turns and sliding ends where `p = I (fin(t) − Lth/Rb)`.

hybrid::model! {
    /// The evaporator with overflow (seed Fig. 1).
    pub model Evaporator {
        /// Bernoulli resistance of the outflow `Rb`.
        param rb: f64 = 1.0;
        /// Resistance of the overflow pipe `Rpipe`.
        param rpipe: f64 = 0.5;
        /// Inertia of the fluid in the pipe `I`.
        param inertia: f64 = 0.5;
        /// Capacitance of the tank `C`.
        param c: f64 = 15.0;
        /// Inflow `fin`.
        param fin: f64 = 0.25;
        /// Rate of the inflow's rise after `t_ramp` (0: constant inflow).
        param fin_ramp: f64 = 0.0;
        /// Time at which the inflow starts to rise.
        param t_ramp: f64 = 0.0;
        /// Overflow level `Lth`.
        param lth: f64 = 0.15;
        state level, momentum;
        surface overflow = level - lth;
        /// Overflow inactive.
        mode Closed where overflow < 0 {
            let inflow = fin + fin_ramp * (t - t_ramp).max(0.0);
            d(level) = -level / (rb * c) + inflow / c;
            d(momentum) = -rpipe / inertia * momentum;
        }
        /// Overflow active.
        mode Open where overflow > 0 {
            let inflow = fin + fin_ramp * (t - t_ramp).max(0.0);
            d(level) = -momentum / (inertia * c) - level / (rb * c) + inflow / c;
            d(momentum) = -rpipe / inertia * momentum + level;
        }
    }
}

impl Evaporator {
    /// The inflow at time `t`.
    pub fn inflow(&self, t: f64) -> f64 {
        self.fin + self.fin_ramp * (t - self.t_ramp).max(0.0)
    }

    /// The momentum above which the open mode pushes the level down at the surface:
    /// `I (fin(t) − Lth/Rb)`.
    pub fn sliding_threshold(&self, t: f64) -> f64 {
        self.inertia * (self.inflow(t) - self.lth / self.rb)
    }

    /// The rest point on the surface with constant inflow, `p* = √(I² (fin − Lth/Rb) Lth/Rpipe)`.
    pub fn rest_momentum(&self) -> f64 {
        (self.inertia * self.inertia * (self.fin - self.lth / self.rb) * self.lth / self.rpipe)
            .sqrt()
    }

    /// Filippov's sliding dynamics of the momentum on `L = Lth`:
    /// `p' = −(Rpipe/I) p + I (fin(t) − Lth/Rb) Lth / p`.
    pub fn sliding_rate(&self, t: f64, p: f64) -> f64 {
        -self.rpipe / self.inertia * p + self.sliding_threshold(t) * self.lth / p
    }
}
