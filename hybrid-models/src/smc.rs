//! A first-order sliding-mode controller driving a double integrator to a surface:
//! `x₁' = x₂`, `x₂' = u`, `u = −M sign(σ)`, `σ = x₂ + λ x₁`.
//!
//! From `(x₀, 0)` with `σ > 0`: `x₂ = −M t`, `x₁ = x₀ − M t²/2` until `σ = 0` at
//! `t_r = (−M + √(M² + 2λ² M x₀))/(λ M)`; there the surface attracts from both sides while
//! `|λ x₂| < M`, and the state slides with `x₂ = −λ x₁`: `x₁ = x₁(t_r) e^{−λ(t − t_r)}` — the
//! designed first-order decay, reached in finite time and kept without chattering.

hybrid::model! {
    /// Double integrator under first-order sliding-mode control.
    pub model SlidingModeControl {
        /// Control authority `M`.
        param u_max: f64 = 2.0;
        /// Slope `λ` of the sliding surface.
        param lambda: f64 = 1.0;
        state x1, x2;
        surface sigma = x2 + lambda * x1;
        mode Pushing where sigma < 0 {
            d(x1) = x2;
            d(x2) = u_max;
        }
        mode Pulling where sigma > 0 {
            d(x1) = x2;
            d(x2) = -u_max;
        }
    }
}

impl SlidingModeControl {
    /// The reaching time from `(x0, 0)`, `x0 > 0`.
    pub fn reaching_time(&self, x0: f64) -> f64 {
        let (m, l) = (self.u_max, self.lambda);
        (-m + (m * m + 2.0 * l * l * m * x0).sqrt()) / (l * m)
    }

    /// The exact state from `(x0, 0)`.
    pub fn exact(&self, x0: f64, t: f64) -> [f64; 2] {
        let tr = self.reaching_time(x0);
        if t <= tr {
            [x0 - 0.5 * self.u_max * t * t, -self.u_max * t]
        } else {
            let x1r = x0 - 0.5 * self.u_max * tr * tr;
            let x1 = x1r * (-self.lambda * (t - tr)).exp();
            [x1, -self.lambda * x1]
        }
    }
}
