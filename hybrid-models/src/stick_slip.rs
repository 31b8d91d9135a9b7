//! A dry-friction (stick-slip) oscillator on a moving belt: mass `m`, spring `k` to a wall,
//! Coulomb friction `μ m g` against a belt moving at `v_b`. State `(x, v)`; the surface is
//! the relative velocity `s = v − v_b`.
//!
//! * `SlipBack` (`s < 0`, the mass slower than the belt, dragged forward):
//!   `v' = −(k/m) x + μ g`;
//! * `SlipAhead` (`s > 0`): `v' = −(k/m) x − μ g`.
//!
//! Sticking is Filippov sliding on `v = v_b`: both fields push into the surface while
//! `|k x| < μ m g`; then `x' = v_b`. It ends where the spring force reaches the friction limit,
//! `x = x_s = μ m g / k` (the field of `SlipBack` turns tangent).
//!
//! From rest at `x = 0` (with `ω = √(k/m)`): slip `x = x_s (1 − cos ωt)` until `v = v_b` at
//! `t₁ = asin(v_b/(ω x_s))/ω`; stick `x = x₁ + v_b (t − t₁)` until `t₂ = t₁ + (x_s − x₁)/v_b`;
//! slip again, `x = x_s + (v_b/ω) sin ω(t − t₂)`, `v = v_b cos ω(t − t₂)`.

hybrid::model! {
    /// A mass on a moving belt with Coulomb friction.
    pub model StickSlip {
        param m: f64 = 1.0;
        param k: f64 = 1.0;
        /// `μ g`, the friction deceleration.
        param mu_g: f64 = 1.0;
        /// Belt velocity.
        param v_belt: f64 = 0.5;
        state x, v;
        surface relative = v - v_belt;
        mode SlipBack where relative < 0 {
            d(x) = v;
            d(v) = -k / m * x + mu_g;
        }
        mode SlipAhead where relative > 0 {
            d(x) = v;
            d(v) = -k / m * x - mu_g;
        }
    }
}

impl StickSlip {
    /// The exact solution from rest at `x = 0` (valid until `t₂ + 2π/ω`): the state and
    /// the times `t₁` (stick) and `t₂` (slip).
    pub fn exact(&self, t: f64) -> ([f64; 2], f64, f64) {
        let w = (self.k / self.m).sqrt();
        let xs = self.mu_g * self.m / self.k;
        let t1 = (self.v_belt / (w * xs)).asin() / w;
        let x1 = xs * (1.0 - (w * t1).cos());
        let t2 = t1 + (xs - x1) / self.v_belt;
        let state = if t <= t1 {
            [xs * (1.0 - (w * t).cos()), xs * w * (w * t).sin()]
        } else if t <= t2 {
            [x1 + self.v_belt * (t - t1), self.v_belt]
        } else {
            let s = w * (t - t2);
            [xs + self.v_belt / w * s.sin(), self.v_belt * s.cos()]
        };
        (state, t1, t2)
    }
}
