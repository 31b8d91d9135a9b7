//! The bouncing ball (seed Figs. 3, 4): height `x`, velocity `v`, `x' = v`, `v' = −g`; on the
//! floor `x = 0` falling, `v⁺ = −e v⁻`. With `e = 1` the bounces are periodic (period
//! `2√(2x₀/g)` from rest at `x₀`); with `e < 1` they accumulate at the Zeno time
//! `t∞ = t₁ (1 + 2e/(1 − e))`, `t₁ = √(2x₀/g)`, where the ball comes to rest.

hybrid::model! {
    /// A ball bouncing on a floor.
    pub model Ball {
        /// Gravity.
        param g: f64 = 9.81;
        /// Coefficient of restitution.
        param e: f64 = 0.8;
        state height, velocity;
        surface floor = height;
        /// In the air.
        mode Flight {
            d(height) = velocity;
            d(velocity) = -g;
            on floor falling => Flight { velocity = -e * velocity; }
            zeno floor => Rest { height = 0.0; velocity = 0.0; }
        }
        /// At rest on the floor, past the Zeno point.
        mode Rest {
            d(height) = 0.0;
            d(velocity) = 0.0;
        }
    }
}

impl Ball {
    /// First impact time from rest at `x0`.
    pub fn first_impact(&self, x0: f64) -> f64 {
        (2.0 * x0 / self.g).sqrt()
    }

    /// The exact state at `t` of the elastic ball (`e = 1`) dropped from rest at `x0`: with
    /// period `P = 2t₁` and `τ = t mod P`, `x = x₀ − gτ²/2`, `v = −gτ` while falling
    /// (`τ ≤ t₁`), and `x = x₀ − g(P − τ)²/2`, `v = g(P − τ)` while rising.
    pub fn elastic_state(&self, x0: f64, t: f64) -> [f64; 2] {
        let t1 = self.first_impact(x0);
        let tau = t % (2.0 * t1);
        if tau <= t1 {
            [x0 - 0.5 * self.g * tau * tau, -self.g * tau]
        } else {
            let u = 2.0 * t1 - tau;
            [x0 - 0.5 * self.g * u * u, self.g * u]
        }
    }

    /// The exact state at `t` of the ball dropped from rest at `x0` (any `e < 1`): bounce `k`
    /// at `t_k` leaves with speed `eᵏ √(2 g x₀)`, `x = v_k (t − t_k) − g (t − t_k)²/2` between
    /// bounces, and the ball rests on the floor after the Zeno time.
    pub fn inelastic_state(&self, x0: f64, t: f64) -> [f64; 2] {
        let t1 = self.first_impact(x0);
        if t <= t1 {
            return [x0 - 0.5 * self.g * t * t, -self.g * t];
        }
        if t >= self.zeno_time(x0) {
            return [0.0, 0.0];
        }
        let (mut tk, mut v) = (t1, self.e * self.g * t1);
        loop {
            let next = tk + 2.0 * v / self.g;
            if t < next {
                let s = t - tk;
                return [v * s - 0.5 * self.g * s * s, v - self.g * s];
            }
            tk = next;
            v *= self.e;
        }
    }

    /// The Zeno time from rest at `x0`.
    pub fn zeno_time(&self, x0: f64) -> f64 {
        self.first_impact(x0) * (1.0 + 2.0 * self.e / (1.0 - self.e))
    }
}
