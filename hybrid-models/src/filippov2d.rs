//! The 2-D Filippov system with a closed-form sliding motion (the engine's tests use a
//! hand-written copy in `hybrid_models::hand_written`): below `x₂ = 0` the field is `(2, 1 − x₁)`, above it
//! `(0, −1)`. On the surface both push into it while `x₁ < 1`; Filippov's construction gives
//! `r = 1/(2 − x₁)` and `x₁' = 2/(2 − x₁)`, so from `(0, 0)` at `t = 1`,
//! `x₁(t) = 2 − 2√(2 − t)`, until the tangency `x₁ = 1` at `t = 7/4`.

hybrid::model! {
    /// Below `f = (2, 1 − x₁)`, above `(0, −1)`.
    pub model Filippov2d {
        state x1, x2;
        surface s = x2;
        mode Below where s < 0 { d(x1) = 2.0; d(x2) = 1.0 - x1; }
        mode Above where s > 0 { d(x1) = 0.0; d(x2) = -1.0; }
    }
}

hybrid::model! {
    /// Its sliding motion in the full state space: `x₁' = 2/(2 − x₁)`, `x₂' = 0`.
    pub model Filippov2dSlidingField {
        state x1, x2;
        mode Sliding { d(x1) = 2.0 / (2.0 - x1); d(x2) = 0.0; }
    }
}

hybrid::model! {
    /// Its sliding motion on `x₂ = 0`: `x₁' = 2r = 2/(2 − x₁)`.
    pub model Filippov2dOnSurface {
        state x1;
        mode Sliding { d(x1) = 2.0 / (2.0 - x1); }
    }
}
