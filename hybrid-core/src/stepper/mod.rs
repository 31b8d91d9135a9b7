//! One-step integrators behind one trait, with dense output for event location.
//!
//! A [`Stepper`] advances `x' = f(t, x)` by one attempted step and keeps what it needs to
//! interpolate inside that step. Step-size control (for adaptive methods, in `control`) is
//! applied by the driver, which reads the scaled error estimate of the attempt.

pub(crate) mod control;
mod dopri5;
mod euler;
mod rk4;

pub use dopri5::DormandPrince;
pub use euler::Euler;
pub use rk4::Rk4;

use crate::error::Fault;
use crate::model::State;

/// The right-hand side `x' = f(t, x)` a stepper evaluates at its stages: any closure
/// `FnMut(t, &x) -> Result<f', Fault>`, or a type of the driver's whose `eval` is inlined into
/// every stage (a closure's body is a function of its own, which the compiler may keep out of
/// line when the stepper calls it several times) and which leaves something beside the
/// derivative for the end of the step ([`Rhs::Extra`]).
pub trait Rhs<const N: usize> {
    /// What an evaluation leaves beside the derivative (`()` for a closure). The stepper
    /// returns the one of its last evaluation; the others are dropped, so what only the end
    /// of the step needs costs nothing at the other stages.
    type Extra: Copy;

    /// `f(t, x)` with its extra value, or the error that stops the step.
    fn eval(&mut self, t: f64, x: &State<N>) -> Result<(State<N>, Self::Extra), Fault>;

    /// The degrees of freedom of the motion `f` describes, over which an adaptive stepper takes
    /// the RMS of its error estimate: `N` (the default) for a field on the whole state space,
    /// fewer for a motion kept on a surface, whose component along the normal is fixed by the
    /// surface rather than free to err. Best a constant of the type: the stepper divides by it
    /// on the way from one step to the next, and a constant folds.
    fn degrees_of_freedom(&self) -> usize {
        N
    }
}

impl<F, const N: usize> Rhs<N> for F
where
    F: FnMut(f64, &State<N>) -> Result<State<N>, Fault>,
{
    type Extra = ();

    #[inline(always)]
    fn eval(&mut self, t: f64, x: &State<N>) -> Result<(State<N>, ()), Fault> {
        Ok((self(t, x)?, ()))
    }
}

/// The result of one attempted step from `(t, x)` with step `h`.
#[derive(Clone, Copy, Debug)]
pub struct Attempt<const N: usize, E = ()> {
    /// The state at `t + h`.
    pub x: State<N>,
    /// The field at `(t + h, x)` with its extra value, when the method computed it
    /// (first-same-as-last).
    pub f: Option<(State<N>, E)>,
    /// Scaled RMS norm of the local error estimate (`≤ 1` accepts); `0` for fixed-step methods.
    pub error: f64,
}

/// A one-step method.
pub trait Stepper<const N: usize> {
    /// Order of the propagated solution.
    fn order(&self) -> u32;

    /// Whether the method estimates its local error (and so wants step-size control).
    fn adaptive(&self) -> bool;

    /// Attempts one step of size `h` from `(t, x)`, where `f0 = f(t, x)`. Afterwards
    /// [`Stepper::interpolate`] gives the dense output over `[t, t + h]`.
    fn attempt<F>(
        &mut self,
        field: &mut F,
        t: f64,
        x: &State<N>,
        f0: &State<N>,
        h: f64,
    ) -> Result<Attempt<N, F::Extra>, Fault>
    where
        F: Rhs<N>;

    /// Dense output of the last attempt at `t + θ h`, `θ ∈ [0, 1]`.
    fn interpolate(&self, theta: f64) -> State<N>;
}

/// Scaled RMS norm over `dof` degrees of freedom,
/// `sqrt(Σ (e_i / (atol + rtol max(|a_i|, |b_i|)))² / dof)`, used by error control: `dof = N`
/// is the mean over the components; a motion on a surface of codimension `k` has `N − k`
/// (see [`Rhs::degrees_of_freedom`]).
pub fn scaled_norm<const N: usize>(
    e: &State<N>,
    a: &State<N>,
    b: &State<N>,
    atol: f64,
    rtol: f64,
    dof: usize,
) -> f64 {
    let mut sum = 0.0;
    for i in 0..N {
        let scale = atol + rtol * a[i].abs().max(b[i].abs());
        let r = e[i] / scale;
        sum += r * r;
    }
    (sum / dof.max(1) as f64).sqrt()
}
