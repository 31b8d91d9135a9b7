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

hybrid::model! {
    /// The evaporator's sliding motion reduced to the surface `L = Lth` (constant inflow):
    /// `p' = −(Rpipe/I) p + I (fin − Lth/Rb) Lth / p`, the limit the engine's sliding is
    /// benchmarked against.
    pub model EvaporatorOnSurface {
        param rb: f64 = 1.0;
        param rpipe: f64 = 0.5;
        param inertia: f64 = 0.5;
        param fin: f64 = 0.25;
        param lth: f64 = 0.15;
        state momentum;
        mode Sliding {
            d(momentum) = -rpipe / inertia * momentum
                + inertia * (fin - lth / rb) * lth / momentum;
        }
    }
}

hybrid::model! {
    /// The same sliding motion written out by hand in the evaporator's own coordinates:
    /// `L' = 0`, `p' = −(Rpipe/I) p + I (fin − Lth/Rb) Lth / p` — the smooth sliding dynamics
    /// in the full state space, without the surface.
    pub model EvaporatorSlidingField {
        param rb: f64 = 1.0;
        param rpipe: f64 = 0.5;
        param inertia: f64 = 0.5;
        param fin: f64 = 0.25;
        param lth: f64 = 0.15;
        state level, momentum;
        mode Sliding {
            d(level) = 0.0;
            d(momentum) = -rpipe / inertia * momentum
                + inertia * (fin - lth / rb) * lth / momentum;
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

use super::roots::{bisect, first_fall};
use hybrid::nalgebra::{Matrix2, Vector2};

/// The exact evaporator from `(0, 0)` with constant inflow and `Lth` between the steady levels:
/// closed phase in closed form, open phase by the matrix exponential, sliding phase in closed
/// form (`p² = K/α + (p_s² − K/α) e^{−2α(t − t_s)}`, `α = Rpipe/I`, `K = I(fin − Lth/Rb)Lth`).
pub struct Reference {
    /// Time the level reaches the overflow from below.
    pub t_cross: f64,
    /// Time the level returns to the overflow from above: sliding starts.
    pub t_slide: f64,
    /// Momentum at the start of sliding.
    pub p_slide: f64,
}

impl Reference {
    /// The reference for `m`, from `(0, 0)` at `t = 0`.
    pub fn new(m: &Evaporator) -> Self {
        let (rb, c, fin, lth) = (m.rb, m.c, m.fin, m.lth);
        let t_cross = -rb * c * (1.0 - lth / (fin * rb)).ln();
        let (a, b) = Self::open_system(m);
        let x_star = -a.try_inverse().unwrap() * b;
        let x_cross = Vector2::new(lth, 0.0);
        let open = |t: f64| x_star + (a * (t - t_cross)).exp() * (x_cross - x_star);
        let t_slide = first_fall(|t| open(t)[0] - lth, t_cross + 1e-9, t_cross + 50.0, 1e-3)
            .expect("the level returns to the overflow");
        let p_slide = open(t_slide)[1];
        Reference {
            t_cross,
            t_slide,
            p_slide,
        }
    }

    /// `x' = A x + b` of the open mode, `x = (L, p)`.
    pub fn open_system(m: &Evaporator) -> (Matrix2<f64>, Vector2<f64>) {
        let a = Matrix2::new(
            -1.0 / (m.rb * m.c),
            -1.0 / (m.inertia * m.c),
            1.0,
            -m.rpipe / m.inertia,
        );
        (a, Vector2::new(m.fin / m.c, 0.0))
    }

    /// The exact state `(L, p)` at `t`.
    pub fn state(&self, m: &Evaporator, t: f64) -> [f64; 2] {
        if t <= self.t_cross {
            [m.fin * m.rb * (1.0 - (-t / (m.rb * m.c)).exp()), 0.0]
        } else if t <= self.t_slide {
            let (a, b) = Self::open_system(m);
            let x_star = -a.try_inverse().unwrap() * b;
            let x = x_star + (a * (t - self.t_cross)).exp() * (Vector2::new(m.lth, 0.0) - x_star);
            [x[0], x[1]]
        } else {
            [m.lth, self.sliding_momentum(m, t)]
        }
    }

    /// The momentum at `t` during sliding.
    pub fn sliding_momentum(&self, m: &Evaporator, t: f64) -> f64 {
        let alpha = m.rpipe / m.inertia;
        let k = m.inertia * (m.fin - m.lth / m.rb) * m.lth;
        let ps2 = self.p_slide * self.p_slide;
        (k / alpha + (ps2 - k / alpha) * (-2.0 * alpha * (t - self.t_slide)).exp()).sqrt()
    }
}

/// The sliding motion under a rising inflow, integrated by classic RK4 at a step of 1e-4 from
/// the entry point, until the open mode's field turns (`p = I (fin(t) − Lth/Rb)`).
pub fn exit_reference(m: &Evaporator, t0: f64, p0: f64) -> f64 {
    let h = 1e-4;
    let f = |t: f64, p: f64| m.sliding_rate(t, p);
    let step = |t: f64, p: f64, h: f64| {
        let k1 = f(t, p);
        let k2 = f(t + h / 2.0, p + h / 2.0 * k1);
        let k3 = f(t + h / 2.0, p + h / 2.0 * k2);
        let k4 = f(t + h, p + h * k3);
        p + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    };
    let (mut t, mut p) = (t0, p0);
    loop {
        let p1 = step(t, p, h);
        if p1 - m.sliding_threshold(t + h) <= 0.0 {
            // Bisect inside the step on RK4 sub-steps from (t, p).
            return bisect(|s| step(t, p, s - t) - m.sliding_threshold(s), t, t + h);
        }
        t += h;
        p = p1;
    }
}
