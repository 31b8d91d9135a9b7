//! Classic fourth-order Runge–Kutta with cubic Hermite dense output.
//!
//! `k₁ = f(t, x)`, `k₂ = f(t + h/2, x + h k₁/2)`, `k₃ = f(t + h/2, x + h k₂/2)`,
//! `k₄ = f(t + h, x + h k₃)`, `x₁ = x + h (k₁ + 2k₂ + 2k₃ + k₄)/6`. The dense output is the cubic
//! Hermite interpolant of `(x₀, f₀)` and `(x₁, f₁)`, with `f₁ = f(t + h, x₁)` (reused as the
//! first stage of the next step).

use super::{Attempt, Rhs, Stepper};
use crate::error::Fault;
use crate::model::State;

/// Classic RK4 (order 4, no error estimate).
#[derive(Clone, Debug)]
pub struct Rk4<const N: usize> {
    h: f64,
    x0: State<N>,
    f0: State<N>,
    x1: State<N>,
    f1: State<N>,
}

impl<const N: usize> Default for Rk4<N> {
    fn default() -> Self {
        Self::new()
    }
}

impl<const N: usize> Rk4<N> {
    /// A new stepper.
    pub fn new() -> Self {
        Rk4 {
            h: 0.0,
            x0: State::zeros(),
            f0: State::zeros(),
            x1: State::zeros(),
            f1: State::zeros(),
        }
    }
}

impl<const N: usize> Stepper<N> for Rk4<N> {
    fn order(&self) -> u32 {
        4
    }

    fn adaptive(&self) -> bool {
        false
    }

    fn attempt<F>(
        &mut self,
        field: &mut F,
        t: f64,
        x: &State<N>,
        f0: &State<N>,
        h: f64,
    ) -> Result<Attempt<N, F::Extra>, Fault>
    where
        F: Rhs<N>,
    {
        let k1 = *f0;
        let (k2, _) = field.eval(t + 0.5 * h, &(x + k1 * (0.5 * h)))?;
        let (k3, _) = field.eval(t + 0.5 * h, &(x + k2 * (0.5 * h)))?;
        let (k4, _) = field.eval(t + h, &(x + k3 * h))?;
        let x1 = x + (k1 + (k2 + k3) * 2.0 + k4) * (h / 6.0);
        let (f1, extra) = field.eval(t + h, &x1)?;
        self.h = h;
        self.x0 = *x;
        self.f0 = k1;
        self.x1 = x1;
        self.f1 = f1;
        Ok(Attempt {
            x: x1,
            f: Some((f1, extra)),
            error: 0.0,
        })
    }

    fn interpolate(&self, s: f64) -> State<N> {
        let s2 = s * s;
        let s3 = s2 * s;
        let h00 = 2.0 * s3 - 3.0 * s2 + 1.0;
        let h10 = s3 - 2.0 * s2 + s;
        let h01 = -2.0 * s3 + 3.0 * s2;
        let h11 = s3 - s2;
        self.x0 * h00 + self.f0 * (h10 * self.h) + self.x1 * h01 + self.f1 * (h11 * self.h)
    }
}
