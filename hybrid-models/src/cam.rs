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

use super::roots::first_fall;
use hybrid::nalgebra::{Matrix2, Vector2};

/// What the reference cam-follower does, in order.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum CamEvent {
    /// The rod leaves the cam.
    LiftOff(f64),
    /// An impact after which the rod flies on.
    Bounce(f64),
    /// An inelastic impact after which the rod rides the cam.
    Lands(f64),
}

/// A piece of the reference motion, from its start time on.
#[derive(Debug, Clone, Copy)]
enum Piece {
    /// Riding the cam.
    OnCam(f64),
    /// In the air from `(t0, z0)`.
    Flight(f64, Vector2<f64>),
}

/// The exact cam-follower from rest on the cam at `t = 0`, up to `t_end`: on the cam the
/// motion is the cam's and lift-off the first fall of the closed-form contact force; in the air
/// the linear spring-damper is the matrix exponential and impacts the first fall of the
/// closed-form gap; impacts apply the restitution law.
pub struct Reference {
    model: CamFollower,
    system: Matrix2<f64>,
    pieces: Vec<Piece>,
    /// The events, in order.
    pub events: Vec<CamEvent>,
}

impl Reference {
    /// The reference motion of `m` on `[0, t_end]`.
    pub fn new(m: &CamFollower, t_end: f64) -> Self {
        let a = Matrix2::new(-m.r / m.m, -1.0 / m.m, 1.0 / m.c, 0.0);
        let mut events = Vec::new();
        let mut pieces = vec![Piece::OnCam(0.0)];
        let mut t = 0.0;
        'riding: while let Some(t_lift) =
            first_fall(|s| m.normal_force_on_cam(s), t + 1e-9, t_end, 1e-4)
        {
            events.push(CamEvent::LiftOff(t_lift));
            let (x, v, _) = m.cam(t_lift);
            let (mut t0, mut z0) = (t_lift, Vector2::new(v, x / m.c));
            pieces.push(Piece::Flight(t0, z0));
            loop {
                let flight = |s: f64| (a * (s - t0)).exp() * z0;
                let gap = |s: f64| m.c * flight(s)[1] - m.cam(s).0;
                let Some(t_hit) = first_fall(gap, t0 + 1e-9, t_end, 1e-4) else {
                    break 'riding;
                };
                let z = flight(t_hit);
                let (xc, vc, _) = m.cam(t_hit);
                let v_after = if vc - z[0] > m.threshold {
                    vc - m.eps * (z[0] - vc)
                } else if m.normal_force(t_hit, xc / m.c) > 0.0 {
                    events.push(CamEvent::Lands(t_hit));
                    pieces.push(Piece::OnCam(t_hit));
                    t = t_hit;
                    continue 'riding;
                } else {
                    // Inelastic, but the cam pulls away at once: the rod flies on.
                    vc
                };
                events.push(CamEvent::Bounce(t_hit));
                t0 = t_hit;
                z0 = Vector2::new(v_after, xc / m.c);
                pieces.push(Piece::Flight(t0, z0));
            }
        }
        Reference {
            model: m.clone(),
            system: a,
            pieces,
            events,
        }
    }

    /// The exact state `(v, F)` at `t` (the state after an event at its time).
    pub fn state(&self, t: f64) -> [f64; 2] {
        let piece = self
            .pieces
            .iter()
            .rev()
            .find(|p| match p {
                Piece::OnCam(t0) | Piece::Flight(t0, _) => *t0 <= t,
            })
            .unwrap_or(&self.pieces[0]);
        match *piece {
            Piece::OnCam(_) => {
                let (x, v, _) = self.model.cam(t);
                [v, x / self.model.c]
            }
            Piece::Flight(t0, z0) => {
                let z = (self.system * (t - t0)).exp() * z0;
                [z[0], z[1]]
            }
        }
    }
}
