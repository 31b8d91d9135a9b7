//! A relay feedback system with a sliding mode: plant `x₁' = x₂ + u`, `x₂' = a x₂` (an unstable
//! internal state), relay `u = −sign(x₁)`, output surface `x₁ = 0`.
//!
//! On `x₁ = 0` both relay positions push into the surface while `|x₂| < 1`; the equivalent
//! control is `u = −x₂` and the internal state grows, `x₂ = x₂(0) e^{a t}`. Sliding ends where
//! `x₂ = 1` (the relay can no longer hold the output: the field of `u = −1` turns tangent), at
//! `t = ln(1/x₂(0))/a`; afterwards `x₁ = (e^{aτ} − 1)/a − τ`, `τ` the time since the exit.

hybrid::model! {
    /// Relay feedback around a plant of relative degree one.
    pub model Relay {
        /// Growth rate of the internal state.
        param a: f64 = 0.5;
        state x1, x2;
        surface output = x1;
        /// Relay at `u = +1`.
        mode Up where output < 0 {
            d(x1) = x2 + 1.0;
            d(x2) = a * x2;
        }
        /// Relay at `u = −1`.
        mode Down where output > 0 {
            d(x1) = x2 - 1.0;
            d(x2) = a * x2;
        }
    }
}
