//! Solver options and their validation.

use crate::error::Error;

/// The integration method.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Method {
    /// Adaptive Dormand–Prince 5(4) with PI step control and 4th-order dense output (default).
    DormandPrince,
    /// Forward Euler with steps of at most `step` (shortened only to land on located events and
    /// the final time): the seed paper's method. Dense output is linear.
    Euler {
        /// The (maximum) step `ΔT`.
        step: f64,
    },
    /// Classic fourth-order Runge–Kutta at a fixed step, with cubic Hermite dense output.
    Rk4 {
        /// The step.
        step: f64,
    },
}

/// How the engine treats a region surface where both fields push into the surface.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SlidingMethod {
    /// Filippov's equivalent dynamics integrated by the chosen stepper, state projected back
    /// onto the surface after each step, exit located as an event (default).
    Filippov,
    /// The seed paper's Algorithm 1: from a point on the surface take one forward-Euler step of
    /// `step` with each field (or, after a jump, one step followed by the reset) and
    /// binary-search the segment between the two predictions for the surface, `halvings` times.
    /// Sliding ends when the two predictions no longer straddle the surface. Crossings of
    /// other surfaces take effect at the end of the sliding step in which they happen (the
    /// algorithm has no dense output to locate them). It slides on one surface at a time:
    /// where sliding reaches a second region surface whose modes push back into it (the state
    /// would slide on their intersection), the run ends with
    /// [`Error::IntersectionSliding`] rather than alternate between the surfaces, which drifts
    /// off the intersection.
    SeedBisection {
        /// The step `ΔT` along the surface.
        step: f64,
        /// Number of halvings of the segment.
        halvings: u32,
    },
    /// No sliding handling: every crossing simply switches the mode (the naive simulation that
    /// chatters). Only useful as a baseline.
    Off,
}

/// Root finder for locating events on the dense output.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RootFinder {
    /// Illinois variant of regula falsi (superlinear, bracket kept throughout). Default.
    Illinois,
    /// Plain bisection, the seed paper's binary search.
    Bisection,
}

/// Options of a simulation. `Options::default()` is a good start; change what a run needs
/// with the builder methods named after the fields, which consume and return the options:
///
/// ```
/// use hybrid_core::{Method, Options};
/// let opts = Options::default().rtol(1e-10).atol(1e-12).save_steps(false);
/// assert_eq!(opts.rtol, 1e-10);
/// let euler = Options::default().method(Method::Euler { step: 1e-3 });
/// assert_eq!(euler.method, Method::Euler { step: 1e-3 });
/// ```
///
/// Every field is public to read and to assign, and checked by [`Options::validate`] when a
/// run starts. The struct is `#[non_exhaustive]`: later versions add options, so code outside
/// the crate builds it from `Options::default()` rather than from a struct literal.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct Options {
    /// Integration method.
    pub method: Method,
    /// Relative tolerance of the adaptive method (`1e-13 ≤ rtol < 1`). A step is accepted when
    /// the RMS of its error estimate scaled by `atol + rtol |x|` is at most 1, the mean taken
    /// over the motion's degrees of freedom: the `N` components in a mode, `N − k` while
    /// sliding on `k` surfaces ([`crate::Motion::degrees_of_freedom`]), so that a sliding
    /// motion is held to the accuracy its reduced ODE on the surface would be.
    pub rtol: f64,
    /// Absolute tolerance of the adaptive method (`atol ≥ 0`, `atol + rtol > 0`).
    pub atol: f64,
    /// First step of the adaptive method; `None` chooses it (Hairer's `hinit`).
    pub h_init: Option<f64>,
    /// Largest step of the adaptive method.
    pub h_max: f64,
    /// Smallest step, relative to `|t|` ([`Options::smallest_step`]); a smaller required step
    /// is an error. Relative to the time itself, not to an absolute unit, so that a problem
    /// whose own time scale is short (`x' = 10¹⁵` from `x = 1` at `t = 0`) can take the steps
    /// it needs.
    pub h_min_relative: f64,
    /// Treatment of sliding on region surfaces.
    pub sliding: SlidingMethod,
    /// Whether crossings are located (`true`, default) or only noticed at the end of the step
    /// in which they happen (`false`: the naive fixed-step simulation).
    pub locate_events: bool,
    /// Root finder for event location.
    pub root_finder: RootFinder,
    /// The time resolution of events, `τ(t) = event_tol · max(1, |t|)`. Event times are
    /// located to within `τ`; crossings closer than `τ` in one step are simultaneous (the
    /// lower surface index goes first); events within `τ` of an instant's first count towards
    /// [`Self::max_events_per_instant`]; a step that would end within `τ` of `t_end` takes the
    /// rest of the span; a state that reaches a surface within a few `τ` at its rate is on it,
    /// and a rate that changes by more than itself over `τ` counts as zero; an event further
    /// than `100 τ` into a step is located again on the step retried to end past it; a step
    /// the event search cannot resolve is halved down to `10³ τ`, as steps towards a fold of
    /// an intersection's weights are bounded down to it. (One method per job in the engine's
    /// `engine/tolerance.rs`.)
    pub event_tol: f64,
    /// A jump keeps a sliding motion when its reset leaves the state within `surface_tol` of
    /// the sliding surface, and a region crossing within `surface_tol` of another region
    /// surface tries sliding on their intersection. (Whether a state is on a surface for a
    /// crossing at once is decided by the field: `|h| ≤ 4 |dh/dt| event_tol max(1, |t|)`
    /// plus rounding.)
    pub surface_tol: f64,
    /// Number of equally spaced samples of the dense output searched for the first point on a
    /// surface's side when a step starts on the surface (on its wrong side by rounding) and
    /// ends past it.
    pub double_crossing_samples: usize,
    /// Events on one surface whose spacing falls below `zeno_interval · max(1, |t|)` while
    /// shrinking geometrically are taken as a Zeno accumulation.
    pub zeno_interval: f64,
    /// Largest number of accepted steps.
    pub max_steps: usize,
    /// Largest number of events.
    pub max_events: usize,
    /// Largest number of events at one instant (a chain of jumps that makes no progress).
    pub max_events_per_instant: usize,
    /// Record every accepted step in [`crate::Trajectory::steps`].
    pub save_steps: bool,
    /// Times at which to sample the dense output (sorted, inside the time span).
    pub output_times: Vec<f64>,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            method: Method::DormandPrince,
            rtol: 1e-8,
            atol: 1e-10,
            h_init: None,
            h_max: f64::INFINITY,
            h_min_relative: 1e-14,
            sliding: SlidingMethod::Filippov,
            locate_events: true,
            root_finder: RootFinder::Illinois,
            event_tol: 1e-13,
            surface_tol: 1e-9,
            double_crossing_samples: 8,
            zeno_interval: 1e-9,
            max_steps: 10_000_000,
            max_events: 1_000_000,
            max_events_per_instant: 100,
            save_steps: true,
            output_times: Vec::new(),
        }
    }
}

/// Builder methods `fn name(self, value) -> Self`, one per field, each documented as setting
/// that field.
macro_rules! setters {
    ($($field:ident: $ty:ty),* $(,)?) => {
        impl Options {
            $(
                #[doc = concat!("The options with [`Options::", stringify!($field), "`] set to `value`.")]
                #[must_use]
                pub fn $field(mut self, value: $ty) -> Self {
                    self.$field = value;
                    self
                }
            )*
        }
    };
}

setters! {
    method: Method,
    rtol: f64,
    atol: f64,
    h_max: f64,
    h_min_relative: f64,
    sliding: SlidingMethod,
    locate_events: bool,
    root_finder: RootFinder,
    event_tol: f64,
    surface_tol: f64,
    double_crossing_samples: usize,
    zeno_interval: f64,
    max_steps: usize,
    max_events: usize,
    max_events_per_instant: usize,
    save_steps: bool,
}

impl Options {
    /// The options with [`Options::h_init`] set: `h_init(1e-3)` or `h_init(Some(1e-3))` fixes
    /// the first step, `h_init(None)` lets the engine choose it.
    #[must_use]
    pub fn h_init(mut self, value: impl Into<Option<f64>>) -> Self {
        self.h_init = value.into();
        self
    }

    /// The options with [`Options::output_times`] set to the times `times` yields, in order.
    #[must_use]
    pub fn output_times(mut self, times: impl IntoIterator<Item = f64>) -> Self {
        self.output_times = times.into_iter().collect();
        self
    }
}

fn invalid(option: &'static str, reason: impl Into<String>) -> Error {
    Error::InvalidOptions {
        option,
        reason: reason.into(),
    }
}

fn positive_finite(option: &'static str, value: f64) -> Result<(), Error> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(invalid(
            option,
            format!("must be positive and finite, got {value}"),
        ))
    }
}

impl Options {
    /// Options for fixed-step forward Euler with the naive treatment of surfaces (no event
    /// location, no sliding): the chattering simulation of the seed's figures.
    pub fn naive_euler(step: f64) -> Options {
        Options::default()
            .method(Method::Euler { step })
            .sliding(SlidingMethod::Off)
            .locate_events(false)
    }

    /// Options for the seed paper's Algorithm 1: forward Euler with steps of at most `step`,
    /// events located by the root finder, and sliding followed by `halvings` bisections of the
    /// segment between the two one-step predictions ([`SlidingMethod::SeedBisection`]).
    pub fn seed_algorithm(step: f64, halvings: u32) -> Options {
        Options::default()
            .method(Method::Euler { step })
            .sliding(SlidingMethod::SeedBisection { step, halvings })
    }

    /// The smallest step allowed at time `t`: `h_min_relative · |t|`, and at least the
    /// smallest positive normal number (at `t = 0`).
    pub fn smallest_step(&self, t: f64) -> f64 {
        (self.h_min_relative * t.abs()).max(f64::MIN_POSITIVE)
    }

    /// Checks every option; called at the start of each run.
    pub fn validate(&self, t0: f64, t_end: f64) -> Result<(), Error> {
        match self.method {
            Method::DormandPrince => {}
            Method::Euler { step } => positive_finite("method.step", step)?,
            Method::Rk4 { step } => positive_finite("method.step", step)?,
        }
        if !(self.rtol.is_finite() && (1e-13..1.0).contains(&self.rtol)) {
            return Err(invalid(
                "rtol",
                format!("must lie in [1e-13, 1), got {}", self.rtol),
            ));
        }
        if !(self.atol.is_finite() && self.atol >= 0.0) {
            return Err(invalid(
                "atol",
                format!("must be finite and non-negative, got {}", self.atol),
            ));
        }
        if let Some(h) = self.h_init {
            positive_finite("h_init", h)?;
        }
        if self.h_max.is_nan() || self.h_max <= 0.0 {
            return Err(invalid(
                "h_max",
                format!("must be positive, got {}", self.h_max),
            ));
        }
        if !(self.h_min_relative.is_finite()
            && self.h_min_relative >= 0.0
            && self.h_min_relative < 1e-3)
        {
            return Err(invalid(
                "h_min_relative",
                format!("must lie in [0, 1e-3), got {}", self.h_min_relative),
            ));
        }
        let floor = self.smallest_step(t0).max(self.smallest_step(t_end));
        if let Some(h) = self.h_init {
            if h < self.smallest_step(t0) {
                return Err(invalid(
                    "h_init",
                    format!("{h:e} is below the smallest step at t0, h_min_relative |t0|"),
                ));
            }
        }
        if self.h_max < floor {
            return Err(invalid(
                "h_max",
                format!(
                    "{:e} is below the smallest step of the span, {floor:e}",
                    self.h_max
                ),
            ));
        }
        if let SlidingMethod::SeedBisection { step, halvings } = self.sliding {
            positive_finite("sliding.step", step)?;
            if !(1..=60).contains(&halvings) {
                return Err(invalid(
                    "sliding.halvings",
                    format!("must lie in 1..=60, got {halvings}"),
                ));
            }
        }
        if !(self.event_tol.is_finite() && self.event_tol >= 1e-16 && self.event_tol < 1e-3) {
            return Err(invalid(
                "event_tol",
                format!("must lie in [1e-16, 1e-3), got {}", self.event_tol),
            ));
        }
        positive_finite("surface_tol", self.surface_tol)?;
        positive_finite("zeno_interval", self.zeno_interval)?;
        if self.double_crossing_samples < 2 {
            return Err(invalid("double_crossing_samples", "must be at least 2"));
        }
        for (name, value) in [
            ("max_steps", self.max_steps),
            ("max_events", self.max_events),
            ("max_events_per_instant", self.max_events_per_instant),
        ] {
            if value == 0 {
                return Err(invalid(name, "must be at least 1"));
            }
        }
        let mut previous = t0;
        for &t in &self.output_times {
            if !(t.is_finite() && t >= previous && t <= t_end) {
                return Err(invalid(
                    "output_times",
                    format!("must be sorted and inside [{t0}, {t_end}], found {t}"),
                ));
            }
            previous = t;
        }
        Ok(())
    }
}
