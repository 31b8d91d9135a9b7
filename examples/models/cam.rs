//! The cam-follower (seed Figs. 13–16, 22, 23): a cam drives a valve rod of mass `m`, held
//! against it by a spring of compliance `C`, with rocker-arm friction `R`.
//!
//! State `(v, F)`: rod velocity and spring force; the rod position is `x = C F` (spring relaxed
//! at `x = 0`). Cam profile (not given in the seed; chosen to match the ranges of its figures,
//! positions in `[0, 0.08]`, velocities in `[−1, 1]`): `x_cam = a (1 − cos ωt)`, `a = 0.04`,
//! `ω = 25 rad/s`.
//!
//! * free rod (seed eq. 3): `v' = −F/m − (R/m) v`, `F' = v/C`;
//! * surface: the gap `g = C F − x_cam(t)`, a guard when falling (the rod reaches the cam);
//! * impact (Newton, restitution `ε`): `v⁺ = v_cam − ε (v⁻ − v_cam)`, perfectly inelastic
//!   (`v⁺ = v_cam`) when the impact speed `v_cam − v⁻` is below `threshold`; the reset also
//!   puts the rod on the cam (`F⁺ = x_cam/C`), as a fixed-step simulation must.
//!
//! After an inelastic impact the free field presses the rod into the cam: the engine follows
//! the rod on the cam (`v = v_cam`, `F' = v_cam/C`: seed eq. 4) until the contact force the cam
//! must supply, `F_normal = m a_cam + R v_cam + F`, turns negative. On the cam `F = x_cam/C`,
//! so the lift-off time is the first root of
//! `m a ω² cos ωt + R a ω sin ωt + a (1 − cos ωt)/C`.
//! Parameters: seed Fig. 15 `R = 10, m = 0.5, C = 0.02`; Fig. 16 `C = 0.01`; step `T = 0.01`.

hybrid::model! {
    /// The cam-follower (seed Fig. 13).
    pub model CamFollower {
        /// Rocker-arm friction `R`.
        param r: f64 = 10.0;
        /// Rod mass `m`.
        param m: f64 = 0.5;
        /// Spring compliance `C`.
        param c: f64 = 0.02;
        /// Cam lift amplitude `a` (lift `a (1 − cos ωt)`).
        param a: f64 = 0.04;
        /// Cam angular velocity `ω`.
        param omega: f64 = 25.0;
        /// Coefficient of restitution `ε`.
        param eps: f64 = 0.5;
        /// Impact speed below which the collision is perfectly inelastic.
        param threshold: f64 = 0.05;
        state v, force;
        surface gap = c * force - a * (1.0 - (omega * t).cos());
        /// The rod moves on its own (it rides the cam as a constrained motion of this mode).
        mode Free {
            d(v) = -force / m - r / m * v;
            d(force) = v / c;
            on gap falling if a * omega * (omega * t).sin() - v > threshold => Free {
                let v_cam = a * omega * (omega * t).sin();
                v = v_cam - eps * (v - v_cam);
                force = a * (1.0 - (omega * t).cos()) / c;
            }
            on gap falling => Free {
                v = a * omega * (omega * t).sin();
                force = a * (1.0 - (omega * t).cos()) / c;
            }
        }
    }
}

impl CamFollower {
    /// Cam position, velocity and acceleration at `t`.
    pub fn cam(&self, t: f64) -> (f64, f64, f64) {
        let (s, co) = (self.omega * t).sin_cos();
        let (a, w) = (self.a, self.omega);
        (a * (1.0 - co), a * w * s, a * w * w * co)
    }

    /// The force the cam must supply to keep the rod on it, with the rod on the cam:
    /// `m a_cam + R v_cam + x_cam/C`.
    pub fn normal_force_on_cam(&self, t: f64) -> f64 {
        let (x, v, acc) = self.cam(t);
        self.m * acc + self.r * v + x / self.c
    }

    /// The contact force of state `(v, F)` when the rod moves with the cam.
    pub fn normal_force(&self, t: f64, force: f64) -> f64 {
        let (_, v, acc) = self.cam(t);
        self.m * acc + self.r * v + force
    }
}
