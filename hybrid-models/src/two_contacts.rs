//! Two masses on one belt, each with its own Coulomb friction contact: positions `x₁, x₂`,
//! velocities `v₁, v₂`, springs `k₁` (wall to mass 1), `k₁₂` (between the masses) and `k₂`
//! (mass 2 to the other wall), friction forces `F₁`, `F₂` against a belt moving at `v_b`.
//! Surfaces: the velocities relative to the belt, `sᵢ = vᵢ − v_b`.
//!
//! With the spring forces `f₁ = −k₁ x₁ + k₁₂ (x₂ − x₁)`, `f₂ = −k₂ x₂ − k₁₂ (x₂ − x₁)`, mass `i`
//! slower than the belt is dragged forward (`vᵢ' = fᵢ + Fᵢ`), faster it is held back
//! (`vᵢ' = fᵢ − Fᵢ`). A mass sticks (Filippov sliding on `sᵢ = 0`) while `|fᵢ| < Fᵢ`; both
//! stick at once on the intersection of the two surfaces, where the engine's bilinear field
//! gives each contact its own friction force, `vᵢ' = 0`, and the masses ride the belt:
//! `xᵢ = xᵢ₀ + v_b (t − t₀)`. That ends where a spring force reaches its friction limit,
//! `fᵢ = −Fᵢ`, a time that is linear in `t` ([`TwoContacts::double_stick_end`]).

hybrid::model! {
    /// Two masses on a belt with a friction contact each.
    pub model TwoContacts {
        param k1: f64 = 1.0;
        param k12: f64 = 0.5;
        param k2: f64 = 0.8;
        param f1: f64 = 0.6;
        param f2: f64 = 0.9;
        param vb: f64 = 0.3;
        state x1, v1, x2, v2;
        surface slip1 = v1 - vb;
        surface slip2 = v2 - vb;
        mode BehindBehind where slip1 < 0, slip2 < 0 {
            d(x1) = v1; d(v1) = -k1 * x1 + k12 * (x2 - x1) + f1;
            d(x2) = v2; d(v2) = -k2 * x2 - k12 * (x2 - x1) + f2;
        }
        mode AheadBehind where slip1 > 0, slip2 < 0 {
            d(x1) = v1; d(v1) = -k1 * x1 + k12 * (x2 - x1) - f1;
            d(x2) = v2; d(v2) = -k2 * x2 - k12 * (x2 - x1) + f2;
        }
        mode BehindAhead where slip1 < 0, slip2 > 0 {
            d(x1) = v1; d(v1) = -k1 * x1 + k12 * (x2 - x1) + f1;
            d(x2) = v2; d(v2) = -k2 * x2 - k12 * (x2 - x1) - f2;
        }
        mode AheadAhead where slip1 > 0, slip2 > 0 {
            d(x1) = v1; d(v1) = -k1 * x1 + k12 * (x2 - x1) - f1;
            d(x2) = v2; d(v2) = -k2 * x2 - k12 * (x2 - x1) - f2;
        }
    }
}

impl TwoContacts {
    /// The spring forces `(f₁, f₂)` at positions `(x₁, x₂)`.
    pub fn spring_forces(&self, x1: f64, x2: f64) -> (f64, f64) {
        (
            -self.k1 * x1 + self.k12 * (x2 - x1),
            -self.k2 * x2 - self.k12 * (x2 - x1),
        )
    }

    /// Both masses sticking from `t₀` at positions `(x₁₀, x₂₀)`: the time the first spring
    /// force reaches `−Fᵢ` (the masses move at `v_b`, the forces change at the constant rates
    /// `f₁' = −k₁ v_b`, `f₂' = −k₂ v_b`), and which mass (0 or 1) slips then.
    pub fn double_stick_end(&self, t0: f64, x10: f64, x20: f64) -> (f64, usize) {
        let (g1, g2) = self.spring_forces(x10, x20);
        let t1 = t0 + (g1 + self.f1) / (self.k1 * self.vb);
        let t2 = t0 + (g2 + self.f2) / (self.k2 * self.vb);
        if t1 <= t2 {
            (t1, 0)
        } else {
            (t2, 1)
        }
    }
}
