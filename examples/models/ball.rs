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

    /// The Zeno time from rest at `x0`.
    pub fn zeno_time(&self, x0: f64) -> f64 {
        self.first_impact(x0) * (1.0 + 2.0 * self.e / (1.0 - self.e))
    }
}
