//! Evaluating the model: the [`Probe`] holds the model and the run's [`Stats`], and every
//! part of the engine evaluates the model through it. Its methods evaluate one thing the
//! model defines, count it, and turn a non-finite value into the typed error that names the
//! time, the motion and the state; the fused evaluations of the sliding stages and the
//! differences of [`crate::geometry`] call `probe.model` directly, count what they evaluate
//! in `probe.stats`, and check the values they combine.

use crate::error::{At, Error, Fault, SurfaceRef};
use crate::factor::HeldFactor;
use crate::model::{Direction, FilippovPoint, Model, State, Transition};
use crate::motion::Contact;
use crate::motion::Motion;
use crate::trajectory::Stats;

/// The model and the counts of its evaluations. Each method evaluates one thing the model
/// defines and adds it to [`Stats`] (a reset is not counted); all but [`Probe::filippov_point`],
/// whose callers check the combination, check the result for finiteness.
pub(crate) struct Probe<'a, Md, const N: usize, const S: usize> {
    /// The model simulated.
    pub model: &'a Md,
    /// Evaluations so far (and the step counts the driver adds).
    pub stats: Stats,
    /// The factorisation of the held switches' gains last computed, reused by the stages of
    /// sliding on them as a preconditioner ([`crate::sliding::held`]); boxed, as a stage
    /// takes it out and puts it back.
    pub held: Option<Box<HeldFactor>>,
}

/// `At` for an error report, the motion's surfaces named by the model.
pub(crate) fn at<Md, const N: usize, const S: usize>(
    model: &Md,
    t: f64,
    motion: &Motion<Md::Mode>,
    x: &State<N>,
) -> At
where
    Md: Model<N, S>,
{
    At {
        t,
        mode: motion.named(|i| model.surface_name(i)).to_string(),
        state: x.iter().copied().collect(),
    }
}

/// Whether every component of `v` and every one of `extra` is finite, in a form that costs a
/// multiply and an add per component: `Σ 0·vᵢ` is `±0` when all are finite and `NaN` as soon as
/// one is infinite or `NaN` (the check runs at every stage of every step).
#[inline(always)]
pub(crate) fn all_finite<const N: usize, const E: usize>(v: &State<N>, extra: [f64; E]) -> bool {
    let mut zero = 0.0;
    for i in 0..N {
        zero += v[i] * 0.0;
    }
    for e in extra {
        zero += e * 0.0;
    }
    zero == 0.0
}

/// `maxᵢ |vᵢ|` (0 for none), over a slice: nalgebra's iterators over a dynamic vector step
/// through its strides element by element, several times the cost in the held motion's loops.
#[inline]
pub(crate) fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |m, x| m.max(x.abs()))
}

/// The error of a non-finite value or rate of `surface` (cold: out of the step loop).
#[cold]
#[inline(never)]
pub(crate) fn non_finite_surface<Md, const N: usize, const S: usize>(
    model: &Md,
    surface: usize,
    motion: &Motion<Md::Mode>,
    t: f64,
    x: &State<N>,
) -> Error
where
    Md: Model<N, S>,
{
    Error::NonFiniteSurface {
        surface: SurfaceRef::of(model, surface),
        at: at(model, t, motion, x),
    }
}

impl<'a, Md, const N: usize, const S: usize> Probe<'a, Md, N, S>
where
    Md: Model<N, S>,
{
    /// A probe of `model` with all counts zero.
    pub(crate) fn new(model: &'a Md) -> Self {
        Probe {
            model,
            stats: Stats::default(),
            held: None,
        }
    }

    /// A mode's field, counted and checked for finiteness.
    #[inline]
    pub(crate) fn field(
        &mut self,
        mode: Md::Mode,
        t: f64,
        x: &State<N>,
    ) -> Result<State<N>, Fault> {
        self.stats.field_evaluations += 1;
        let f = self.model.field(mode, t, x);
        if all_finite(&f, []) {
            Ok(f)
        } else {
            Err(Fault::from(Error::NonFiniteField(at(
                self.model,
                t,
                &Motion::Mode(mode),
                x,
            ))))
        }
    }

    /// A switching function's rate along `f`, counted and checked.
    #[inline]
    pub(crate) fn rate(
        &mut self,
        mode: Md::Mode,
        i: usize,
        t: f64,
        x: &State<N>,
        f: &State<N>,
    ) -> Result<f64, Fault> {
        self.stats.surface_evaluations += 1;
        let r = self.model.surface_rate(i, t, x, f);
        if r.is_finite() {
            Ok(r)
        } else {
            Err(Fault::from(non_finite_surface(
                self.model,
                i,
                &Motion::Mode(mode),
                t,
                x,
            )))
        }
    }

    /// Both fields and normal components for Filippov sliding on `surface` ([`Model::filippov_point`]),
    /// counted as two field and two rate evaluations. Finiteness is checked by the caller on the
    /// velocity and the normal components, which every non-finite input reaches.
    #[inline]
    pub(crate) fn filippov_point(
        &mut self,
        surface: usize,
        alpha: Md::Mode,
        beta: Md::Mode,
        t: f64,
        x: &State<N>,
    ) -> FilippovPoint<N> {
        self.stats.field_evaluations += 2;
        self.stats.surface_evaluations += 2;
        self.model.filippov_point(surface, alpha, beta, t, x)
    }

    /// The Filippov point on `surface` between `alpha` and `beta` at `(t, x)` where sliding is not
    /// yet established (its velocity may be undefined), with the fields and normal components
    /// checked for finiteness; a non-finite field names its mode.
    pub(crate) fn filippov_point_checked(
        &mut self,
        surface: usize,
        alpha: Md::Mode,
        beta: Md::Mode,
        t: f64,
        x: &State<N>,
    ) -> Result<FilippovPoint<N>, Fault> {
        let p = self.filippov_point(surface, alpha, beta, t, x);
        for (f, n, mode) in [(&p.fa, p.na, alpha), (&p.fb, p.nb, beta)] {
            if !f.iter().all(|c| c.is_finite()) {
                return Err(Fault::from(Error::NonFiniteField(at(
                    self.model,
                    t,
                    &Motion::Mode(mode),
                    x,
                ))));
            }
            if !n.is_finite() {
                return Err(Fault::from(non_finite_surface(
                    self.model,
                    surface,
                    &Motion::Mode(mode),
                    t,
                    x,
                )));
            }
        }
        Ok(p)
    }

    /// The reset of the jump of `mode` on `surface` in `direction`, at `(t, x)`.
    #[inline]
    pub(crate) fn reset(
        &self,
        mode: Md::Mode,
        surface: usize,
        direction: Direction,
        t: f64,
        x: &State<N>,
    ) -> Result<State<N>, Fault> {
        let motion = Motion::Constrained(Contact {
            surface,
            mode,
            direction,
            order: 0,
        });
        match self.model.transition(mode, surface, direction, t, x) {
            Transition::Jump { state, .. } if state.iter().all(|v| v.is_finite()) => Ok(state),
            Transition::Jump { .. } => Err(Fault::from(Error::NonFiniteReset {
                surface: SurfaceRef::of(self.model, surface),
                at: at(self.model, t, &motion, x),
            })),
            _ => Err(Fault::from(Error::ResetUndefined {
                surface: SurfaceRef::of(self.model, surface),
                at: at(self.model, t, &motion, x),
            })),
        }
    }

    /// `h_i(t, x)`, counted and checked for finiteness (the error names `motion`).
    #[inline]
    pub(crate) fn surface(
        &mut self,
        motion: &Motion<Md::Mode>,
        i: usize,
        t: f64,
        x: &State<N>,
    ) -> Result<f64, Fault> {
        self.stats.surface_evaluations += 1;
        let h = self.model.surface(i, t, x);
        if h.is_finite() {
            Ok(h)
        } else {
            Err(Fault::from(non_finite_surface(self.model, i, motion, t, x)))
        }
    }
}
