//! Every error the engine returns, produced and asserted: typed, never a panic, naming the
//! time, mode and state where it happened.

use hybrid_models::hand_written as common;

use common::*;
use hybrid::nalgebra::vector;
use hybrid::{
    simulate, ChainLink, Direction, Error, EventKind, Method, Model, Options, SlidingMethod, State,
    SurfaceRef, Transition, Watch,
};

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Only;

/// A one-mode, one-surface model assembled from closures, for provoking errors.
struct Probe<F, H, R> {
    field: F,
    surface: H,
    reset: R,
}

impl<F, H, R> Model<1, 1> for Probe<F, H, R>
where
    F: Fn(f64, f64) -> f64,
    H: Fn(f64, f64) -> f64,
    R: Fn(f64) -> f64,
{
    type Mode = Only;
    fn field(&self, _m: Only, t: f64, x: &State<1>) -> State<1> {
        vector![(self.field)(t, x[0])]
    }
    fn surface(&self, _i: usize, t: f64, x: &State<1>) -> f64 {
        (self.surface)(t, x[0])
    }
    fn watch(&self, _m: Only, _i: usize) -> Watch {
        Watch::Falling
    }
    fn transition(
        &self,
        _m: Only,
        _i: usize,
        _d: Direction,
        _t: f64,
        x: &State<1>,
    ) -> Transition<Only, 1> {
        Transition::Jump {
            mode: Only,
            state: vector![(self.reset)(x[0])],
        }
    }
}

fn probe<F, H, R>(field: F, surface: H, reset: R) -> Probe<F, H, R>
where
    F: Fn(f64, f64) -> f64,
    H: Fn(f64, f64) -> f64,
    R: Fn(f64) -> f64,
{
    Probe {
        field,
        surface,
        reset,
    }
}

fn no_surface(_t: f64, _x: f64) -> f64 {
    1.0
}

#[test]
fn non_finite_initial_state_and_bad_time_span() {
    let err = simulate(
        &Oscillator,
        Side::Pos,
        0.0,
        vector![f64::NAN, 0.0],
        1.0,
        &Options::default(),
    )
    .unwrap_err()
    .error;
    match err {
        Error::NonFiniteInitialState(at) => {
            assert_eq!(at.t, 0.0);
            assert_eq!(at.mode, "Pos");
            assert!(at.state[0].is_nan());
        }
        e => panic!("{e:?}"),
    }
    for (t0, t1) in [(1.0, 0.0), (0.0, f64::INFINITY), (f64::NAN, 1.0)] {
        let err = simulate(
            &Oscillator,
            Side::Pos,
            t0,
            vector![1.0, 0.0],
            t1,
            &Options::default(),
        )
        .unwrap_err()
        .error;
        assert!(matches!(err, Error::InvalidTimeSpan { .. }), "{err:?}");
    }
}

#[test]
fn non_finite_parameter_is_named() {
    let ball = BouncingBall {
        g: 9.81,
        e: f64::NAN,
        rest: false,
    };
    let err = simulate(
        &ball,
        Ball::Flight,
        0.0,
        vector![1.0, 0.0],
        1.0,
        &Options::default(),
    )
    .unwrap_err()
    .error;
    assert!(
        matches!(err, Error::NonFiniteParameter { name: "e", .. }),
        "{err:?}"
    );
    assert!(err.to_string().contains("`e`"));
}

#[test]
fn invalid_options_are_rejected_by_name() {
    let cases: Vec<(Options, &str)> = vec![
        (Options::default().rtol(0.0), "rtol"),
        (Options::default().rtol(1e-16), "rtol"),
        (Options::default().rtol(f64::NAN), "rtol"),
        (Options::default().atol(-1.0), "atol"),
        (Options::default().h_init(0.0), "h_init"),
        (Options::default().h_max(-1.0), "h_max"),
        (Options::default().h_min_relative(0.5), "h_min_relative"),
        (
            Options::default().method(Method::Euler { step: 0.0 }),
            "method.step",
        ),
        (
            Options::default().method(Method::Rk4 { step: f64::NAN }),
            "method.step",
        ),
        (
            Options::default().sliding(SlidingMethod::SeedBisection {
                step: 0.1,
                halvings: 0,
            }),
            "sliding.halvings",
        ),
        (Options::default().event_tol(0.0), "event_tol"),
        (Options::default().surface_tol(-1.0), "surface_tol"),
        (Options::default().zeno_interval(0.0), "zeno_interval"),
        (
            Options::default().double_crossing_samples(1),
            "double_crossing_samples",
        ),
        (Options::default().max_steps(0), "max_steps"),
        (
            Options::default().output_times(vec![0.5, 0.2]),
            "output_times",
        ),
        (Options::default().output_times(vec![2.0]), "output_times"),
    ];
    for (opts, name) in cases {
        let err = simulate(&Oscillator, Side::Pos, 0.0, vector![1.0, 0.0], 1.0, &opts)
            .unwrap_err()
            .error;
        match err {
            Error::InvalidOptions { option, .. } => assert_eq!(option, name),
            e => panic!("{name}: {e:?}"),
        }
    }
}

#[test]
fn non_finite_field_names_time_mode_and_state() {
    let m = probe(
        |t, _x| if t > 0.5 { f64::NAN } else { 1.0 },
        no_surface,
        |x| x,
    );
    let err = simulate(&m, Only, 0.0, vector![0.0], 1.0, &Options::default())
        .unwrap_err()
        .error;
    match err {
        Error::NonFiniteField(at) => {
            assert!(at.t > 0.5 && at.t <= 1.0, "{at}");
            assert_eq!(at.mode, "Only");
            assert_eq!(at.state.len(), 1);
        }
        e => panic!("{e:?}"),
    }
}

#[test]
fn non_finite_switching_function() {
    let m = probe(
        |_, _| 1.0,
        |t, _| if t > 0.5 { f64::INFINITY } else { 1.0 },
        |x| x,
    );
    let err = simulate(&m, Only, 0.0, vector![0.0], 1.0, &Options::default())
        .unwrap_err()
        .error;
    assert!(
        matches!(err, Error::NonFiniteSurface { surface: SurfaceRef { index: 0, .. }, ref at } if at.t > 0.5),
        "{err:?}"
    );
}

hybrid::model! {
    /// Sliding on `x = 0` with `y' = 1` on both sides, until the field below turns `NaN` at
    /// `t = 1.5`: the sliding velocity `(0, 1)` stays finite, only `fαn` or `fβn` does not.
    model Undefined {
        state x, y;
        surface s = x;
        mode Below where s < 0 { d(x) = (1.5 - t).sqrt() + 0.5; d(y) = 1.0; }
        mode Above where s > 0 { d(x) = -1.0; d(y) = 1.0; }
    }
}

#[test]
fn a_field_undefined_during_sliding_is_an_error() {
    let x0 = Undefined::state(-0.1, 0.0);
    let err = simulate(
        &Undefined,
        UndefinedMode::Below,
        0.0,
        x0,
        3.0,
        &Options::default(),
    )
    .unwrap_err()
    .error;
    match err {
        Error::NonFiniteSurface {
            surface: SurfaceRef { index: 0, .. },
            at,
        }
        | Error::NonFiniteField(at) => {
            assert!(at.t > 1.5 && at.t < 1.7, "{at}");
            assert!(at.mode.starts_with("sliding"), "{at}");
        }
        e => panic!("{e:?}"),
    }
}

#[test]
fn non_finite_reset() {
    // x' = −1 from 1 reaches the guard x = 0 at t = 1, whose reset returns NaN.
    let m = probe(|_, _| -1.0, |_, x| x, |_| f64::NAN);
    let err = simulate(&m, Only, 0.0, vector![1.0], 2.0, &Options::default())
        .unwrap_err()
        .error;
    match err {
        Error::NonFiniteReset {
            surface: SurfaceRef { index: 0, .. },
            at,
        } => assert!((at.t - 1.0).abs() < 1e-9, "{at}"),
        e => panic!("{e:?}"),
    }
}

#[test]
fn step_size_underflow_at_a_blow_up() {
    // x' = x² from 1 blows up at t = 1.
    let m = probe(|_, x| x * x, no_surface, |x| x);
    let opts = Options::default().h_min_relative(1e-10);
    let err = simulate(&m, Only, 0.0, vector![1.0], 2.0, &opts)
        .unwrap_err()
        .error;
    match err {
        Error::StepSizeUnderflow { h, at } => {
            assert!(h < 1e-10);
            assert!((at.t - 1.0).abs() < 1e-6, "{at}");
            assert!(at.state[0] > 1e5);
        }
        e => panic!("{e:?}"),
    }
}

#[test]
fn step_and_event_limits() {
    let opts = Options::default().max_steps(5);
    let err = simulate(&Oscillator, Side::Pos, 0.0, vector![1.0, 0.0], 100.0, &opts)
        .unwrap_err()
        .error;
    assert!(matches!(err, Error::StepLimit { limit: 5, .. }), "{err:?}");

    let opts = Options::default().max_events(3);
    let err = simulate(&Oscillator, Side::Pos, 0.0, vector![1.0, 0.0], 100.0, &opts)
        .unwrap_err()
        .error;
    match err {
        // The fourth crossing, at 7π/2.
        Error::EventLimit {
            limit: 3,
            at,
            chain,
        } => {
            assert!((at.t - 3.5 * std::f64::consts::PI).abs() < 1e-6, "{at}");
            // The last events alternate between the two modes across surface 0 (unnamed).
            let link = |after: &str| ChainLink {
                surface: SurfaceRef {
                    index: 0,
                    name: None,
                },
                kind: EventKind::Crossing,
                after: after.to_string(),
            };
            assert_eq!(chain, [link("Neg"), link("Pos")]);
        }
        e => panic!("{e:?}"),
    }
}

#[test]
fn jumps_that_rearm_their_guard_every_1e11_run_into_the_event_limit() {
    // The reset lifts the state by 1e-11 (beyond the guard's zero band, 4 |x'| event_tol),
    // the field pulls it straight back across the guard: a jump every 1e-11 s from t = 1, each
    // its own instant, until the event limit, which names the time they got to.
    let m = probe(|_, _| -1.0, |_, x| x, |x| x.max(0.0) + 1e-11);
    let opts = Options::default().max_events(1000);
    let err = simulate(&m, Only, 0.0, vector![1.0], 2.0, &opts)
        .unwrap_err()
        .error;
    match err {
        Error::EventLimit {
            limit: 1000,
            at,
            chain,
        } => {
            assert!((at.t - (1.0 + 1000.0 * 1e-11)).abs() < 1e-12, "{at}");
            assert_eq!(chain.len(), 1, "{chain:?}");
            assert_eq!((chain[0].kind, &*chain[0].after), (EventKind::Jump, "Only"));
        }
        e => panic!("{e:?}"),
    }
}

/// The rod of `RodOnFloor` whose reset is only defined up to `t = 0.3`.
struct Fragile(RodOnFloor);

impl Model<2, 1> for Fragile {
    type Mode = Free;
    fn field(&self, m: Free, t: f64, x: &State<2>) -> State<2> {
        self.0.field(m, t, x)
    }
    fn surface(&self, i: usize, t: f64, x: &State<2>) -> f64 {
        self.0.surface(i, t, x)
    }
    fn watch(&self, m: Free, i: usize) -> Watch {
        self.0.watch(m, i)
    }
    fn transition(
        &self,
        m: Free,
        i: usize,
        d: Direction,
        t: f64,
        x: &State<2>,
    ) -> Transition<Free, 2> {
        if t > 0.3 {
            Transition::None
        } else {
            self.0.transition(m, i, d, t, x)
        }
    }
}

#[test]
fn reset_undefined_during_constrained_sliding() {
    let m = Fragile(RodOnFloor {
        g: 9.81,
        a: 0.1,
        omega: 20.0,
    });
    let err = simulate(&m, Free, 0.0, vector![0.25, 0.0], 0.4, &Options::default())
        .unwrap_err()
        .error;
    match err {
        Error::ResetUndefined {
            surface: SurfaceRef { index: 0, .. },
            at,
        } => {
            // Raised at a stage point or probe just past t = 0.3.
            assert!(at.t > 0.29 && at.t < 0.33, "{at}");
            assert!(at.mode.starts_with("constrained(Free"), "{at}");
        }
        e => panic!("{e:?}"),
    }
}

struct Broken;

impl std::io::Write for Broken {
    fn write(&mut self, _buf: &[u8]) -> std::io::Result<usize> {
        Err(std::io::Error::other("disk full"))
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Err(std::io::Error::other("disk full"))
    }
}

#[test]
fn csv_output_errors_are_typed() {
    let traj = simulate(
        &Oscillator,
        Side::Pos,
        0.0,
        vector![1.0, 0.0],
        1.0,
        &Options::default(),
    )
    .unwrap();
    let err = traj.write_steps_csv(Broken).unwrap_err();
    assert!(
        matches!(err, Error::Csv(ref m) if m.to_string().contains("disk full")),
        "{err:?}"
    );
    // The writer's own error is kept as the source, not only its message.
    let source = std::error::Error::source(&err).and_then(std::error::Error::source);
    let io = source.and_then(|e| e.downcast_ref::<std::io::Error>());
    assert_eq!(
        io.map(std::io::Error::kind),
        Some(std::io::ErrorKind::Other),
        "{err:?}"
    );
    assert!(traj.write_events_csv(Broken).is_err());
}

hybrid::model! {
    /// Sliding on `wall` (`x = 0`) with a drift along it whose field turns NaN at `t = 1`.
    pub model Wedge {
        state x, y;
        surface wall = x;
        mode Left where wall < 0 { d(x) = 1.0; d(y) = (1.0 - t).sqrt(); }
        mode Right where wall > 0 { d(x) = -1.0; d(y) = (1.0 - t).sqrt(); }
    }
}

#[test]
fn errors_of_a_macro_model_name_its_surfaces_and_modes_and_keep_the_trajectory() {
    let failure = simulate(
        &Wedge,
        WedgeMode::Left,
        0.0,
        Wedge::state(-0.25, 0.0),
        2.0,
        &Options::default(),
    )
    .unwrap_err();
    match &failure.error {
        Error::NonFiniteField(at) => {
            assert_eq!(at.mode, "sliding(Left|Right on wall)");
            // At the first stage past t = 1.
            assert!(at.t > 1.0 && at.t < 1.01, "{at}");
        }
        e => panic!("{e}"),
    }
    // The run so far: the slide from t = 1/4, y(t) = ∫ √(1 − s) ds up to the last step.
    let traj = &failure.trajectory;
    let start: Vec<f64> = traj
        .events_of(EventKind::SlidingStart)
        .map(|e| e.t)
        .collect();
    assert_eq!(start.len(), 1);
    assert!((start[0] - 0.25).abs() < 1e-12, "{start:?}");
    let y = |t: f64| 2.0 / 3.0 * (1.0 - (1.0 - t).powf(1.5));
    assert!(traj.last.t > 0.99 && traj.last.t <= 1.0, "{}", traj.last.t);
    assert!(
        (traj.last.x[1] - y(traj.last.t)).abs() < 1e-5,
        "{:?}",
        traj.last
    );
    assert!(failure.to_string().contains("after"), "{failure}");

    // An error found before the run comes with the initial point.
    let err = simulate(
        &Wedge,
        WedgeMode::Left,
        0.0,
        Wedge::state(f64::NAN, 0.0),
        2.0,
        &Options::default(),
    )
    .unwrap_err();
    assert!(matches!(err.error, Error::NonFiniteInitialState(_)));
    assert_eq!(err.trajectory.last.t, 0.0);
    assert!(err.trajectory.events.is_empty());
}

#[test]
fn a_surface_identically_zero_is_an_error_and_one_merely_zero_at_the_start_is_not() {
    // `h = 0·x`, as a parameter that happens to be 0 makes it: zero at every probe around the
    // start, in x and in t.
    let flat = probe(|_, _| 1.0, |_, x| 0.0 * x, |x| x);
    let err = simulate(&flat, Only, 0.0, vector![0.0], 1.0, &Options::default())
        .unwrap_err()
        .error;
    match &err {
        Error::IdenticallyZeroSurface { surface, at } => {
            assert_eq!(
                *surface,
                SurfaceRef {
                    index: 0,
                    name: None
                }
            );
            assert_eq!(at.t, 0.0);
        }
        e => panic!("{e}"),
    }
    assert!(err.to_string().contains("identically zero"), "{err}");
    // `h = x t` is zero at t = 0 for every x and zero at x = 0 for every t, but not identically.
    let product = probe(|_, _| 1.0, |t, x| x * t, |x| x);
    let traj = simulate(&product, Only, 0.0, vector![0.0], 1.0, &Options::default()).unwrap();
    assert!((traj.last.x[0] - 1.0).abs() < 1e-12);
}

hybrid::model! {
    /// Two switching functions that vanish on every axis through the origin but are not zero:
    /// `x₁ (x₀ − x₂)` and the angular momentum `x₀ x₃ − x₁ x₂`.
    pub model Products {
        state p, q, r, s;
        surface skew = q * (p - r);
        surface momentum = p * s - q * r;
        mode Drift {
            d(p) = 1.0;
            d(q) = 1.0;
            d(r) = 0.0;
            d(s) = 1.0;
        }
    }
}

#[test]
fn functions_zero_on_the_axes_are_not_taken_for_identically_zero() {
    let x0 = Products::state(0.0, 0.0, 0.0, 0.0);
    let traj = simulate(
        &Products,
        ProductsMode::Drift,
        0.0,
        x0,
        1.0,
        &Options::default(),
    )
    .unwrap();
    assert!((traj.last.x - Products::state(1.0, 1.0, 0.0, 1.0)).amax() < 1e-12);
}
