//! Filippov sliding on a region surface `h = 0` between modes α and β: with the normal
//! components `fαn = dh/dt|fα`, `fβn = dh/dt|fβ` (seed eqs. 5–6)
//!
//! ```text
//! v = r fα + (1 − r) fβ,   r = fβn / (fβn − fαn)
//! ```
//!
//! is the convex combination of the two fields that is tangent to the surface. It is defined
//! while both fields push into the surface; `r` reaches 1 where `fαn = 0` (α becomes tangent
//! and the motion continues in α) and 0 where `fβn = 0` (it continues in β).

use crate::error::{Error, Fault, SurfaceRef};
use crate::eval::{all_finite, at, non_finite_surface, Probe};
use crate::geometry::gradient;
use crate::model::Side;
use crate::model::{Model, State};
use crate::motion::Slide;
use crate::motion::{Exits, Motion, MAX_SURFACES};
use crate::stepper::Rhs;

/// What the driver keeps of a Filippov point: the normal components (the exit values) and the
/// difference of the fields `fα − fβ` (the direction of the projection), without the fields.
#[derive(Clone, Copy, Debug)]
pub(crate) struct FilippovEnd<const N: usize> {
    pub diff: State<N>,
    pub na: f64,
    pub nb: f64,
}

/// The velocity `v = fβ + (fα − fβ) r` of `slide` (on its surface between its modes α and β)
/// at `(t, x)` as a stage of a step evaluates it, with what the driver keeps of the point: `v` and
/// `fβn` checked for finiteness (a non-finite field makes `v` non-finite), `fαn` left to
/// [`FilippovEnd::na_error`] where the end of the step reads it — the stages before the last
/// need neither it nor `fα − fβ`, and then the compiler does not compute them there.
#[inline(always)]
pub(crate) fn filippov_stage<Md, const N: usize, const S: usize>(
    probe: &mut Probe<'_, Md, N, S>,
    slide: Slide<Md::Mode>,
    t: f64,
    x: &State<N>,
) -> Result<(State<N>, FilippovEnd<N>), Fault>
where
    Md: Model<N, S>,
{
    probe.stats.field_evaluations += 2;
    probe.stats.surface_evaluations += 2;
    let p = probe
        .model
        .filippov_velocity(slide.surface, slide.alpha, slide.beta, t, x);
    let v = p.velocity;
    if all_finite(&v, [p.nb]) {
        let end = FilippovEnd {
            diff: p.diff,
            na: p.na,
            nb: p.nb,
        };
        Ok((v, end))
    } else {
        Err(Fault::from(filippov_error(probe, slide, t, x)))
    }
}

/// [`filippov_stage`] with `fαn` checked too: the velocity and the point at `(t, x)`.
pub(crate) fn filippov_eval<Md, const N: usize, const S: usize>(
    probe: &mut Probe<'_, Md, N, S>,
    slide: Slide<Md::Mode>,
    t: f64,
    x: &State<N>,
) -> Result<(State<N>, FilippovEnd<N>), Fault>
where
    Md: Model<N, S>,
{
    let (v, end) = filippov_stage(probe, slide, t, x)?;
    let motion = Motion::Filippov(slide);
    match end.na_error(probe.model, slide.surface, &motion, t, x) {
        None => Ok((v, end)),
        Some(e) => Err(Fault::from(e)),
    }
}

impl<const N: usize> FilippovEnd<N> {
    /// The error of a non-finite `fαn` (which [`filippov_stage`] leaves to the end of the
    /// step) on `surface`, naming `motion` at `(t, x)`; `None` when `fαn` is finite. An
    /// `Option` rather than a `Result` carrying the point: the caller branches on it without
    /// the point making a round trip through memory.
    #[inline]
    pub(crate) fn na_error<Md, const S: usize>(
        &self,
        model: &Md,
        surface: usize,
        motion: &Motion<Md::Mode>,
        t: f64,
        x: &State<N>,
    ) -> Option<Error>
    where
        Md: Model<N, S>,
    {
        if self.na.is_finite() {
            None
        } else {
            Some(non_finite_surface(model, surface, motion, t, x))
        }
    }
}

/// The error of a non-finite Filippov velocity (cold: out of the stage loop): at a two-fold,
/// where `fβn − fαn` vanishes with both, [`Error::TwoFold`]; otherwise a non-finite field.
#[cold]
#[inline(never)]
fn filippov_error<Md, const N: usize, const S: usize>(
    probe: &mut Probe<'_, Md, N, S>,
    slide: Slide<Md::Mode>,
    t: f64,
    x: &State<N>,
) -> Error
where
    Md: Model<N, S>,
{
    let Slide {
        surface,
        alpha,
        beta,
        ..
    } = slide;
    let here = at(probe.model, t, &Motion::Filippov(slide), x);
    match two_fold(probe, surface, alpha, beta, t, x, TWO_FOLD) {
        Ok(true) => Error::TwoFold {
            surface: SurfaceRef::of(probe.model, surface),
            at: here,
        },
        // A non-finite field or normal component: the velocity's own error.
        Ok(false) | Err(_) => Error::NonFiniteField(here),
    }
}

/// The least relative size [`two_fold`] takes a normal component for (`10⁻⁶`).
pub(crate) const TWO_FOLD: f64 = 1e-6;

/// Whether `(t, x)` is a two-fold of `surface` between `alpha` and `beta`: both normal
/// components vanish, `|∇h · f| ≤ rel ‖∇h‖ ‖f‖` (∞-norms, `∇h` by central differences) for
/// both fields.
pub(crate) fn two_fold<Md, const N: usize, const S: usize>(
    probe: &mut Probe<'_, Md, N, S>,
    surface: usize,
    alpha: Md::Mode,
    beta: Md::Mode,
    t: f64,
    x: &State<N>,
    rel: f64,
) -> Result<bool, Fault>
where
    Md: Model<N, S>,
{
    let p = probe.filippov_point_checked(surface, alpha, beta, t, x)?;
    let g = gradient(probe, surface, t, x).amax();
    let tangent = |n: f64, f: &State<N>| n.abs() <= rel * g * f.amax();
    Ok(tangent(p.na, &p.fa) && tangent(p.nb, &p.fb))
}

/// The exit values `[−s fαn, s fβn, +∞, +∞]` of Filippov sliding from an evaluated point.
pub(crate) fn filippov_exits<const N: usize>(alpha_side: Side, p: &FilippovEnd<N>) -> Exits {
    let s = alpha_side.sign();
    let mut e = [f64::INFINITY; 2 * MAX_SURFACES];
    (e[0], e[1]) = (-s * p.na, s * p.nb);
    e
}

/// The stages of a Filippov sliding step: [`filippov_stage`] inlined into every stage of the
/// stepper, with what it keeps of the Filippov point ([`FilippovEnd`]) as the stage's extra
/// value.
pub(crate) struct FilippovStage<'a, 'm, Md, const N: usize, const S: usize>
where
    Md: Model<N, S>,
{
    pub probe: &'a mut Probe<'m, Md, N, S>,
    pub slide: Slide<Md::Mode>,
}

impl<Md, const N: usize, const S: usize> Rhs<N> for FilippovStage<'_, '_, Md, N, S>
where
    Md: Model<N, S>,
{
    type Extra = FilippovEnd<N>;

    #[inline(always)]
    fn eval(&mut self, t: f64, x: &State<N>) -> Result<(State<N>, FilippovEnd<N>), Fault> {
        filippov_stage(self.probe, self.slide, t, x)
    }

    /// `N − 1`: the motion keeps the state on the surface.
    fn degrees_of_freedom(&self) -> usize {
        N.saturating_sub(1).max(1)
    }
}

/// Projects a state sliding on `slide`'s surface back onto it, by Newton steps along
/// `fα − fβ` (`x ← x − h (fα − fβ)/(fαn − fβn)`), and says whether it moved. A step is skipped
/// while its correction is below a thousandth of the tolerance (the scaled norm with
/// `(atol, rtol)`; the state then keeps its velocity, first-same-as-last); the Newton step
/// converges quadratically, so a second one is taken only if the first leaves the correction
/// above that threshold. `known`, when given, is the surface value and the Filippov point
/// already evaluated at `x`.
#[inline(always)]
pub(crate) fn onto_slide<Md, const N: usize, const S: usize>(
    probe: &mut Probe<'_, Md, N, S>,
    slide: Slide<Md::Mode>,
    t: f64,
    x: &mut State<N>,
    (atol, rtol): (f64, f64),
    mut known: Option<(f64, FilippovEnd<N>)>,
) -> Result<bool, Fault>
where
    Md: Model<N, S>,
{
    let motion = Motion::Filippov(slide);
    let mut moved = false;
    for _ in 0..2 {
        let (hv, point) = match known.take() {
            Some((hv, p)) => (hv, Some(p)),
            None => (probe.surface(&motion, slide.surface, t, x)?, None),
        };
        if hv == 0.0 {
            break;
        }
        let p = match point {
            Some(p) => p,
            None => filippov_eval(probe, slide, t, x)?.1,
        };
        // dx = c (fα − fβ): its scaled norm against the threshold, squared, as
        // c² Σ((fα − fβ)ᵢ/scaleᵢ)² ≤ 1e-6 N, so that the divisions by the scales run beside
        // the one by fαn − fβn and no square root follows them (this runs after every sliding
        // step).
        let c = hv / (p.na - p.nb);
        let mut sum = 0.0;
        for (d, x) in p.diff.iter().zip(x.iter()) {
            let r = d / (atol + rtol * x.abs());
            sum += r * r;
        }
        if c * c * sum <= 1e-6 * N as f64 {
            break;
        }
        *x -= p.diff * c;
        moved = true;
    }
    Ok(moved)
}
