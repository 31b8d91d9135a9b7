//! The entry point: the checks of a problem before its run, the engine built for the method,
//! and the run to the end of the span, which hands back the trajectory or the error with the
//! trajectory up to it.

use super::Engine;
use crate::error::{Error, Fault, SurfaceRef};
use crate::eval::at;
use crate::model::{Model, State};
use crate::motion::Motion;
use crate::options::{Method, Options};
use crate::stepper::{DormandPrince, Euler, Rk4, Stepper};
use crate::trajectory::{Failure, Sample, Stats, Termination, Trajectory};

/// Simulates `model` from mode `mode` and state `x0` at `t0` until `t_end`.
///
/// Returns the trajectory, or a [`Failure`]: a typed error naming time, mode and state, with
/// the trajectory up to it. A Zeno accumulation the model does not continue past ends the run
/// early with [`Termination::Zeno`].
pub fn simulate<Md, const N: usize, const S: usize>(
    model: &Md,
    mode: Md::Mode,
    t0: f64,
    x0: State<N>,
    t_end: f64,
    options: &Options,
) -> Result<Trajectory<Md::Mode, N>, Failure<Md::Mode, N>>
where
    Md: Model<N, S>,
{
    if let Err(error) = check_problem(model, mode, t0, x0, t_end, options) {
        let start = Sample {
            t: t0,
            x: x0,
            motion: Motion::Mode(mode),
        };
        let trajectory = Trajectory {
            steps: if options.save_steps {
                vec![start]
            } else {
                Vec::new()
            },
            outputs: Vec::new(),
            events: Vec::new(),
            stats: Stats::default(),
            last: start,
            termination: Termination::Failed,
        };
        return Err(Failure {
            error: error.into_error(),
            trajectory: Box::new(trajectory),
        });
    }
    match options.method {
        Method::DormandPrince => {
            let stepper = DormandPrince::new(options.atol, options.rtol);
            Engine::new(model, options, stepper, mode, t0, x0, t_end).run()
        }
        Method::Euler { .. } => {
            Engine::new(model, options, Euler::new(), mode, t0, x0, t_end).run()
        }
        Method::Rk4 { .. } => Engine::new(model, options, Rk4::new(), mode, t0, x0, t_end).run(),
    }
}

/// The checks before a run: the time span, the options, the parameters, the initial state.
fn check_problem<Md, const N: usize, const S: usize>(
    model: &Md,
    mode: Md::Mode,
    t0: f64,
    x0: State<N>,
    t_end: f64,
    options: &Options,
) -> Result<(), Fault>
where
    Md: Model<N, S>,
{
    if !(t0.is_finite() && t_end.is_finite() && t_end >= t0) {
        return Err(Fault::from(Error::InvalidTimeSpan { t0, t_end }));
    }
    options.validate(t0, t_end)?;
    let mut bad = None;
    model.visit_parameters(&mut |name, value| {
        if !value.is_finite() && bad.is_none() {
            bad = Some(Error::NonFiniteParameter { name, value });
        }
    });
    if let Some(e) = bad {
        return Err(Fault::from(e));
    }
    if !x0.iter().all(|v| v.is_finite()) {
        return Err(Fault::from(Error::NonFiniteInitialState(at(
            model,
            t0,
            &Motion::Mode(mode),
            &x0,
        ))));
    }
    for i in 0..S {
        if identically_zero(model, i, t0, &x0) {
            return Err(Fault::from(Error::IdenticallyZeroSurface {
                surface: SurfaceRef::of(model, i),
                at: at(model, t0, &Motion::Mode(mode), &x0),
            }));
        }
    }
    Ok(())
}

/// Whether switching function `i` is zero around the initial point: exactly zero at
/// `(t0, x0)`, at the probes `x0 ± δₖ eₖ` in every state component
/// (`δₖ = 10⁻³ (1 + |x0ₖ|)(1 + 0.618 k)`, steps of unequal size) and `t0 ± δt`
/// (`δt = 10⁻³ (1 + |t0|)`) in time, and at the two joint probes `(t0 + δt, x0 ± Σₖ sₖ δₖ eₖ)`
/// with the signs `sₖ` of the Thue–Morse sequence, which functions zero on every axis
/// (`x t`, `x₁ (x₀ − x₂)`, `x₀ x₃ − x₁ x₂`) are not (`2N + 5` evaluations, only where
/// `h_i(t0, x0) = 0` exactly). Such a function separates nothing there: no region is on either
/// side of it and no crossing of it can be located.
fn identically_zero<Md, const N: usize, const S: usize>(
    model: &Md,
    i: usize,
    t0: f64,
    x0: &State<N>,
) -> bool
where
    Md: Model<N, S>,
{
    if model.surface(i, t0, x0) != 0.0 {
        return false;
    }
    let dt = 1e-3 * (1.0 + t0.abs());
    if model.surface(i, t0 + dt, x0) != 0.0 || model.surface(i, t0 - dt, x0) != 0.0 {
        return false;
    }
    let delta = |k: usize| 1e-3 * (1.0 + x0[k].abs()) * (1.0 + 0.618 * k as f64);
    // One copy of the state, moved along each axis and back: a copy per probe costs `O(N²)`
    // per surface, which dominated runs of large models starting on many surfaces.
    let mut x = *x0;
    let axes = (0..N).all(|k| {
        let zero = [delta(k), -delta(k)].iter().all(|&d| {
            x[k] = x0[k] + d;
            model.surface(i, t0, &x) == 0.0
        });
        x[k] = x0[k];
        zero
    });
    // Thue–Morse signs: +1 where k has an even number of set bits.
    let sign = |k: usize| {
        if k.count_ones().is_multiple_of(2) {
            1.0
        } else {
            -1.0
        }
    };
    axes && [1.0, -1.0].iter().all(|&direction: &f64| {
        let mut x = *x0;
        for k in 0..N {
            x[k] += direction * sign(k) * delta(k);
        }
        model.surface(i, t0 + dt, &x) == 0.0
    })
}

impl<'a, Md, St, const N: usize, const S: usize> Engine<'a, Md, St, N, S>
where
    Md: Model<N, S>,
    St: Stepper<N>,
{
    /// Runs to the end of the span (or to a Zeno termination) and returns the trajectory, or the
    /// error with the trajectory up to it.
    fn run(mut self) -> Result<Trajectory<Md::Mode, N>, Failure<Md::Mode, N>> {
        match self.steps_to_end() {
            Ok(()) => Ok(self.into_trajectory()),
            Err(fault) => {
                self.termination = Termination::Failed;
                Err(Failure {
                    error: fault.into_error(),
                    trajectory: Box::new(self.into_trajectory()),
                })
            }
        }
    }

    /// The trajectory so far, ending at the current point.
    fn into_trajectory(mut self) -> Trajectory<Md::Mode, N> {
        let last = Sample {
            t: self.t,
            x: self.x,
            motion: self.motion,
        };
        if self.opt.save_steps && self.steps.last() != Some(&last) {
            self.steps.push(last);
        }
        self.probe.stats.events = self.events.len();
        Trajectory {
            steps: self.steps,
            outputs: self.outputs,
            events: self.events,
            stats: self.probe.stats,
            last,
            termination: self.termination,
        }
    }
}
