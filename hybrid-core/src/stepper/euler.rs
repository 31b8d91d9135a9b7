//! Forward Euler, `x₁ = x₀ + h f(t₀, x₀)`, with linear dense output.

use super::{Attempt, Rhs, Stepper};
use crate::error::Fault;
use crate::model::State;

/// Forward Euler (order 1, no error estimate).
#[derive(Clone, Debug)]
pub struct Euler<const N: usize> {
    x0: State<N>,
    x1: State<N>,
}

impl<const N: usize> Default for Euler<N> {
    fn default() -> Self {
        Self::new()
    }
}

impl<const N: usize> Euler<N> {
    /// A new stepper.
    pub fn new() -> Self {
        Euler {
            x0: State::zeros(),
            x1: State::zeros(),
        }
    }
}

impl<const N: usize> Stepper<N> for Euler<N> {
    fn order(&self) -> u32 {
        1
    }

    fn adaptive(&self) -> bool {
        false
    }

    fn attempt<F>(
        &mut self,
        _field: &mut F,
        _t: f64,
        x: &State<N>,
        f0: &State<N>,
        h: f64,
    ) -> Result<Attempt<N, F::Extra>, Fault>
    where
        F: Rhs<N>,
    {
        self.x0 = *x;
        self.x1 = x + f0 * h;
        Ok(Attempt {
            x: self.x1,
            f: None,
            error: 0.0,
        })
    }

    fn interpolate(&self, theta: f64) -> State<N> {
        self.x0 + (self.x1 - self.x0) * theta
    }
}
