//! Step-size control of adaptive steppers: Hairer's starting step and the PI controller of
//! `dopri5`, which the driver applies to the scaled error of each attempt.

use super::scaled_norm;
use crate::error::Fault;
use crate::model::State;
use crate::options::Options;

/// PI step-size controller (Hairer & Wanner, `dopri5`): `h_new = h · fac`,
/// `fac = 0.9 err^{−α} err_prev^{β}`, `α = 1/q − 0.75 β`, `β = 0.04`, `q` the order used for
/// control, `fac` limited to `[0.2, 10]` and to `≤ 1` right after a rejection.
pub(crate) struct Controller {
    alpha: f64,
    beta: f64,
    err_prev: f64,
    rejected: bool,
}

impl Controller {
    pub(crate) fn new(order: u32) -> Self {
        let beta = 0.04;
        Controller {
            alpha: 1.0 / f64::from(order) - 0.75 * beta,
            beta,
            err_prev: 1e-4,
            rejected: false,
        }
    }

    /// Factor for the next step after an accepted step with error `err ≤ 1`.
    pub(crate) fn accept(&mut self, err: f64) -> f64 {
        let err = err.max(1e-10);
        let mut fac = 0.9 * err.powf(-self.alpha) * self.err_prev.powf(self.beta);
        fac = fac.clamp(0.2, 10.0);
        if self.rejected {
            fac = fac.min(1.0);
        }
        self.err_prev = err.max(1e-4);
        self.rejected = false;
        fac
    }

    /// Factor for the retry after a rejected step with error `err > 1`.
    pub(crate) fn reject(&mut self, err: f64) -> f64 {
        self.rejected = true;
        if err.is_finite() {
            (0.9 * err.powf(-self.alpha)).clamp(0.2, 1.0)
        } else {
            0.2
        }
    }
}

/// Hairer's starting step: `h₀ = 0.01 ‖x‖/‖f‖`, refined by an explicit Euler probe so that
/// `h^{p+1} max(‖f‖, ‖f'‖) ≈ 0.01`, in the norm of the error control over `dof` degrees of
/// freedom, for a method of order `order` from `(t, x)` with velocity `f`; `velocity`
/// evaluates the motion at the probe.
pub(crate) fn initial_step<const N: usize>(
    (t, x, f): (f64, &State<N>, &State<N>),
    t_end: f64,
    opt: &Options,
    order: u32,
    dof: usize,
    mut velocity: impl FnMut(f64, &State<N>) -> Result<State<N>, Fault>,
) -> Result<f64, Fault> {
    let (atol, rtol) = (opt.atol, opt.rtol);
    let zero = State::<N>::zeros();
    let d0 = scaled_norm(x, x, &zero, atol, rtol, dof);
    let d1 = scaled_norm(f, x, &zero, atol, rtol, dof);
    let mut h0 = if d0 < 1e-5 || d1 < 1e-5 {
        1e-6
    } else {
        0.01 * d0 / d1
    };
    h0 = h0.min(opt.h_max).min((t_end - t).max(1e-300));
    let x1 = x + f * h0;
    let f1 = velocity(t + h0, &x1)?;
    let d2 = scaled_norm(&(f1 - f), x, &zero, atol, rtol, dof) / h0;
    let order = f64::from(order);
    let h1 = if d1.max(d2) <= 1e-15 {
        (h0 * 1e-3).max(1e-6)
    } else {
        (0.01 / d1.max(d2)).powf(1.0 / order)
    };
    Ok((100.0 * h0).min(h1).min(opt.h_max))
}
