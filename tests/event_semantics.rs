//! Event semantics on ordinary models outside the seed: a jump that keeps its mode fires once
//! per crossing, a state at rest on a surface (or moving along it) completes, and nothing
//! crosses inside a step unseen. Each case against a closed form or a physical fact.

use hybrid_models as models;

use hybrid::{simulate, Error, EventKind, Motion, Options};
use std::f64::consts::PI;

hybrid::model! {
    /// `x'' = −x` with a counter of the zero crossings of `x`: a jump that keeps its mode and
    /// moves the state but not the guard.
    pub model Counter {
        state x, v, n;
        surface zero = x;
        mode Run {
            d(x) = v;
            d(v) = -x;
            d(n) = 0.0;
            on zero either => Run { n = n + 1.0; }
        }
    }
}

hybrid::model! {
    /// `x'' = −x` with a Poincaré section at `x = 0` on upward crossings.
    pub model Section {
        state x, v, n;
        surface zero = x;
        mode Run {
            d(x) = v;
            d(v) = -x;
            d(n) = 0.0;
            on zero rising => Run { n = n + 1.0; }
        }
    }
}

hybrid::model! {
    /// `x' = u` with the input held between samples at `t = k Ts` (a clock surface
    /// `sin(π t / Ts)`), where it is set to `u = −g x`: `x_{k+1} = (1 − g Ts) x_k`.
    pub model Sampled {
        param ts: f64 = 0.1;
        param gain: f64 = 2.0;
        state x, u;
        surface clock = (std::f64::consts::PI * t / ts).sin();
        mode Hold {
            d(x) = u;
            d(u) = 0.0;
            on clock either => Hold { u = -gain * x; }
        }
    }
}

fn counts(traj_n: f64, expected: usize) {
    assert_eq!(traj_n, expected as f64, "counter {traj_n} vs {expected}");
}

#[test]
fn a_counter_counts_each_zero_crossing_once() {
    // x = cos t: zeros at π/2 + kπ; five periods hold ten of them.
    let traj = simulate(
        &Counter,
        CounterMode::Run,
        0.0,
        Counter::state(1.0, 0.0, 0.0),
        10.0 * PI,
        &Options::default(),
    )
    .unwrap();
    counts(traj.last.x[Counter::N], 10);
    assert_eq!(traj.events.len(), 10, "{:?}", traj.events);
    for (k, e) in traj.events.iter().enumerate() {
        assert_eq!(e.kind, EventKind::Jump);
        let exact = PI / 2.0 + PI * k as f64;
        // Default tolerances (rtol 1e-8): the global error of the phase grows with t.
        assert!(
            (e.t - exact).abs() < 1e-8 * exact,
            "crossing {k} at {} vs {exact}",
            e.t
        );
    }
}

#[test]
fn a_poincare_section_counts_each_upward_crossing_once() {
    // Upward zeros of cos t at 3π/2 + 2kπ: five in five periods.
    let traj = simulate(
        &Section,
        SectionMode::Run,
        0.0,
        Section::state(1.0, 0.0, 0.0),
        10.0 * PI,
        &Options::default(),
    )
    .unwrap();
    counts(traj.last.x[Section::N], 5);
    assert_eq!(traj.events.len(), 5);
    for (k, e) in traj.events.iter().enumerate() {
        let exact = 1.5 * PI + 2.0 * PI * k as f64;
        assert!(
            (e.t - exact).abs() < 1e-8 * exact,
            "section {k} at {} vs {exact}",
            e.t
        );
    }
}

#[test]
fn a_sampled_controller_jumps_once_per_sample() {
    let m = Sampled::default();
    let (x0, samples) = (1.0, 10);
    let t_end = (samples as f64 + 0.5) * m.ts;
    let traj = simulate(
        &m,
        SampledMode::Hold,
        0.0,
        Sampled::state(x0, 0.0),
        t_end,
        &Options::default(),
    )
    .unwrap();
    // The clock is zero at the start and rising: the first sample is taken at t = 0.
    let times: Vec<f64> = traj.events.iter().map(|e| e.t).collect();
    assert_eq!(times.len(), samples + 1, "{times:?}");
    for (k, t) in times.iter().enumerate() {
        assert!((t - k as f64 * m.ts).abs() < 1e-12, "sample {k} at {t}");
    }
    // x_k = (1 − g Ts)^k x₀ at the samples, and x(t_end) = x_K + (t_end − K Ts) u_K.
    let q = 1.0 - m.gain * m.ts;
    let x_last = q.powi(samples as i32) * x0;
    let exact = x_last - m.gain * x_last * 0.5 * m.ts;
    assert!(
        (traj.last.x[Sampled::X] - exact).abs() < 1e-12,
        "{} vs {exact}",
        traj.last.x[0]
    );
}

hybrid::model! {
    /// `x' = −x` on both sides of `h = x`: an equilibrium on the surface.
    pub model Decay {
        state x;
        surface s = x;
        mode Neg where s < 0 { d(x) = -x; }
        mode Pos where s > 0 { d(x) = -x; }
    }
}

hybrid::model! {
    /// An oscillator with a region surface at `x = 0`, the same field on both sides.
    pub model Oscillator {
        state x, v;
        surface s = x;
        mode Left where s < 0 { d(x) = v; d(v) = -x; }
        mode Right where s > 0 { d(x) = v; d(v) = -x; }
    }
}

hybrid::model! {
    /// The oscillator with a counting guard at `x = 0`.
    pub model GuardedOscillator {
        state x, v, n;
        surface s = x;
        mode Run {
            d(x) = v;
            d(v) = -x;
            d(n) = 0.0;
            on s either => Run { n = n + 1.0; }
        }
    }
}

hybrid::model! {
    /// A flow `(1, 0)` along the surface `h = y` on both sides.
    pub model Along {
        state x, y;
        surface s = y;
        mode Below where s < 0 { d(x) = 1.0; d(y) = 0.0; }
        mode Above where s > 0 { d(x) = 1.0; d(y) = 0.0; }
    }
}

hybrid::model! {
    /// A guard whose function stays 0 along the flow `(1, 0)`.
    pub model FlatGuard {
        state x, y, n;
        surface s = y;
        mode Run {
            d(x) = 1.0;
            d(y) = 0.0;
            d(n) = 0.0;
            on s either => Run { n = n + 1.0; }
        }
    }
}

hybrid::model! {
    /// `+1` below the surface `x = 0`, `0` above: Filippov's solution from 0 stays at 0.
    pub model HalfZero {
        state x;
        surface s = x;
        mode Below where s < 0 { d(x) = 1.0; }
        mode Above where s > 0 { d(x) = 0.0; }
    }
}

/// A run that must complete quickly: few steps, few events.
fn quick<M: Copy + core::fmt::Debug + PartialEq, const N: usize>(traj: &hybrid::Trajectory<M, N>) {
    assert_eq!(traj.termination, hybrid::Termination::Completed);
    assert!(traj.events.len() <= 4, "{:?}", traj.events);
    assert!(traj.stats.steps_accepted < 1000, "{:?}", traj.stats);
}

#[test]
fn an_equilibrium_on_a_surface_stays_there() {
    for x0 in [0.0, 1e-12, -1e-12] {
        for mode in [DecayMode::Neg, DecayMode::Pos] {
            let traj = simulate(
                &Decay,
                mode,
                0.0,
                Decay::state(x0),
                10.0,
                &Options::default(),
            )
            .unwrap_or_else(|e| panic!("x0 = {x0}, {mode:?}: {e}"));
            quick(&traj);
            // x = x₀ e^{−t}, to the absolute tolerance (1e-10), which is above x₀ here.
            let exact = x0 * (-10.0f64).exp();
            assert!(
                (traj.last.x[0] - exact).abs() <= 1e-10,
                "{x0}: {}",
                traj.last.x[0]
            );
            assert_eq!(traj.last.x[0] == 0.0, x0 == 0.0);
        }
    }
}

#[test]
fn an_oscillator_at_rest_on_its_surfaces_stays_at_rest() {
    let traj = simulate(
        &Oscillator,
        OscillatorMode::Right,
        0.0,
        Oscillator::state(0.0, 0.0),
        10.0,
        &Options::default(),
    )
    .unwrap();
    quick(&traj);
    assert_eq!(traj.last.x, Oscillator::state(0.0, 0.0));
    let traj = simulate(
        &GuardedOscillator,
        GuardedOscillatorMode::Run,
        0.0,
        GuardedOscillator::state(0.0, 0.0, 0.0),
        10.0,
        &Options::default(),
    )
    .unwrap();
    quick(&traj);
    assert_eq!(traj.last.x, GuardedOscillator::state(0.0, 0.0, 0.0));
    assert!(traj.events.is_empty(), "{:?}", traj.events);
}

#[test]
fn an_empty_evaporator_without_inflow_stays_empty() {
    use models::evaporator::{Evaporator, EvaporatorMode};
    let m = Evaporator {
        lth: 0.0,
        fin: 0.0,
        ..Evaporator::default()
    };
    for mode in [EvaporatorMode::Closed, EvaporatorMode::Open] {
        let traj = simulate(
            &m,
            mode,
            0.0,
            Evaporator::state(0.0, 0.0),
            60.0,
            &Options::default(),
        )
        .unwrap();
        quick(&traj);
        assert_eq!(traj.last.x, Evaporator::state(0.0, 0.0));
    }
}

#[test]
fn a_flow_along_a_surface_moves_along_it() {
    let traj = simulate(
        &Along,
        AlongMode::Above,
        0.0,
        Along::state(0.0, 0.0),
        10.0,
        &Options::default(),
    )
    .unwrap();
    quick(&traj);
    assert!((traj.last.x[0] - 10.0).abs() < 1e-12);
    assert_eq!(traj.last.x[1], 0.0);
    let traj = simulate(
        &FlatGuard,
        FlatGuardMode::Run,
        0.0,
        FlatGuard::state(0.0, 0.0, 0.0),
        10.0,
        &Options::default(),
    )
    .unwrap();
    quick(&traj);
    assert!(traj.events.is_empty(), "{:?}", traj.events);
    assert_eq!(traj.last.x[FlatGuard::N], 0.0);
    assert!((traj.last.x[0] - 10.0).abs() < 1e-12);
}

#[test]
fn a_field_that_vanishes_on_the_surface_holds_the_state_there() {
    for mode in [HalfZeroMode::Below, HalfZeroMode::Above] {
        let traj = simulate(
            &HalfZero,
            mode,
            0.0,
            HalfZero::state(0.0),
            10.0,
            &Options::default(),
        )
        .unwrap();
        quick(&traj);
        assert_eq!(traj.last.x[0], 0.0);
    }
    // From below it reaches the surface at t = 1 and stays.
    let traj = simulate(
        &HalfZero,
        HalfZeroMode::Below,
        0.0,
        HalfZero::state(-1.0),
        10.0,
        &Options::default(),
    )
    .unwrap();
    quick(&traj);
    assert!(traj.last.x[0].abs() < 1e-9, "{}", traj.last.x[0]);
}

hybrid::model! {
    /// A straight-line flow through a narrow bump `h = w − (x − 5)² > 0`, where it also rises.
    pub model Bump {
        param w: f64 = 0.01;
        state x, y;
        surface bump = w - (x - 5.0) * (x - 5.0);
        mode Out where bump < 0 { d(x) = 1.0; d(y) = 0.0; }
        mode In where bump > 0 { d(x) = 1.0; d(y) = 1.0; }
    }
}

#[test]
fn a_narrow_bump_inside_one_step_is_not_missed() {
    for w in [1e-6, 1e-4, 1e-3, 1e-2, 0.1, 1.0] {
        let m = Bump { w };
        let traj = simulate(
            &m,
            BumpMode::Out,
            0.0,
            Bump::state(0.0, 0.0),
            10.0,
            &Options::default(),
        )
        .unwrap();
        // y rises while |x − 5| < √w: y(10) = 2√w.
        let exact = 2.0 * w.sqrt();
        assert_eq!(traj.events.len(), 2, "w = {w}: {:?}", traj.events);
        assert!(
            (traj.last.x[1] - exact).abs() < 1e-9 * exact.max(1.0),
            "w = {w}: {} vs {exact}",
            traj.last.x[1]
        );
    }
}

hybrid::model! {
    /// A ball whose bounce puts it 1 mm below the floor it bounced on.
    pub model SunkenBall {
        param g: f64 = 9.81;
        param e: f64 = 0.8;
        state height, velocity;
        surface floor = height;
        mode Flight {
            d(height) = velocity;
            d(velocity) = -g;
            on floor falling => Flight { height = -1e-3; velocity = -e * velocity; }
        }
    }
}

#[test]
fn a_reset_behind_its_own_guard_is_an_error() {
    let m = SunkenBall::default();
    let err = simulate(
        &m,
        SunkenBallMode::Flight,
        0.0,
        SunkenBall::state(1.0, 0.0),
        10.0,
        &Options::default(),
    )
    .unwrap_err()
    .error;
    assert!(
        err.to_string().contains("reset on `floor` (surface 0)"),
        "{err}"
    );
    match err {
        Error::ResetPastGuard { surface, value, .. } => {
            assert_eq!(surface.index, SunkenBall::FLOOR);
            assert_eq!(surface.name, Some("floor"));
            assert_eq!(value, -1e-3);
        }
        e => panic!("{e}"),
    }
}

hybrid::model! {
    /// A buck converter driven by a PWM comparator: the switch is on while the carrier
    /// `sin(2π f t)` is below the duty level, `carrier = duty − sin(2π f t) > 0`. With the switch
    /// off the diode carries the inductor current down to zero and blocks (discontinuous
    /// conduction): Filippov sliding on `i = 0` between `Off` and `Block`, whose field pushes
    /// back up, so that `i' = 0` there.
    pub model Buck {
        param vin: f64 = 12.0;
        param l: f64 = 0.02;
        param c: f64 = 4.0;
        param r: f64 = 4.0;
        param f: f64 = 1.0;
        param duty: f64 = 0.2;
        state i, v;
        surface carrier = duty - (2.0 * std::f64::consts::PI * f * t).sin();
        surface current = i;
        mode On where carrier > 0, current > 0 { d(i) = (vin - v) / l; d(v) = (i - v / r) / c; }
        mode OnBack where carrier > 0, current < 0 { d(i) = (vin - v) / l; d(v) = (i - v / r) / c; }
        mode Off where carrier < 0, current > 0 { d(i) = -v / l; d(v) = (i - v / r) / c; }
        mode Block where carrier < 0, current < 0 { d(i) = v / l; d(v) = (i - v / r) / c; }
    }
}

#[test]
fn a_pwm_comparator_switches_at_every_carrier_crossing_while_the_converter_slides() {
    let m = Buck::default();
    let periods = 200;
    let traj = simulate(
        &m,
        BuckMode::On,
        0.0,
        Buck::state(0.0, 0.0),
        f64::from(periods) / m.f,
        &Options::default(),
    )
    .unwrap();
    // sin(2π f t) = duty at t = (a + k)/f (rising: the switch opens) and (½ − a + k)/f
    // (falling: it closes), a = asin(duty)/2π.
    let a = m.duty.asin() / (2.0 * PI);
    let carrier: Vec<_> = traj
        .events
        .iter()
        .filter(|e| e.surface == Buck::CARRIER)
        .collect();
    assert_eq!(carrier.len(), 2 * periods as usize);
    for (k, e) in carrier.iter().enumerate() {
        let period = (k / 2) as f64;
        let exact = (period + if k % 2 == 0 { a } else { 0.5 - a }) / m.f;
        assert!(
            (e.t - exact).abs() < 1e-9,
            "carrier crossing {k} at {} vs {exact}",
            e.t
        );
    }
    // Discontinuous conduction: every period slides on i = 0 once.
    assert_eq!(
        traj.events_of(EventKind::SlidingStart).count(),
        periods as usize
    );
    // Every step lies on the sides of both surfaces that its motion claims.
    use hybrid::Model;
    for s in &traj.steps {
        let h = |k| m.surface(k, s.t, &s.x);
        let (carrier, current) = (h(Buck::CARRIER), h(Buck::CURRENT));
        let ok = match s.motion {
            Motion::Mode(BuckMode::On) => carrier > -1e-9 && current > -1e-9,
            Motion::Mode(BuckMode::OnBack) => carrier > -1e-9 && current < 1e-9,
            Motion::Mode(BuckMode::Off) => carrier < 1e-9 && current > -1e-9,
            Motion::Mode(BuckMode::Block) => carrier < 1e-9 && current < 1e-9,
            _ => current.abs() < 1e-9 && carrier < 1e-9,
        };
        assert!(ok, "{s:?}: carrier {carrier:e}, current {current:e}");
    }
}

hybrid::model! {
    /// `x' = 10¹⁵`: a problem whose own time scale is far below one time unit.
    pub model Fast {
        state x;
        mode Run { d(x) = 1e15; }
    }
}

#[test]
fn a_problem_on_a_short_time_scale_takes_the_steps_it_needs() {
    let traj = simulate(
        &Fast,
        FastMode::Run,
        0.0,
        Fast::state(1.0),
        1e-9,
        &Options::default(),
    )
    .unwrap();
    // x = 1 + 10¹⁵ t.
    assert!(
        (traj.last.x[0] - 1e6 - 1.0).abs() < 1e-8 * 1e6,
        "{}",
        traj.last.x[0]
    );
    // A first step or a largest step below the floor h_min_relative |t| is an option error.
    for opts in [
        Options::default().h_init(1e-16),
        Options::default().h_max(1e-16),
    ] {
        let err = simulate(&Fast, FastMode::Run, 10.0, Fast::state(1.0), 11.0, &opts)
            .unwrap_err()
            .error;
        assert!(matches!(err, Error::InvalidOptions { .. }), "{err}");
    }
}

hybrid::model! {
    /// Two oscillators `x = cos t`, `y = 2 cos t` whose guards `x = 1/2` and `y = 1` are
    /// reached at the same instants `t = ±π/3 + 2πk` (with different rounding), each counted by
    /// its own jump.
    pub model Twins {
        state x, v, y, w, n;
        surface a = x - 0.5;
        surface b = y - 1.0;
        mode Run {
            d(x) = v;
            d(v) = -x;
            d(y) = w;
            d(w) = -y;
            d(n) = 0.0;
            on a either => Run { n = n + 1.0; }
            on b either => Run { n = n + 10.0; }
        }
    }
}

hybrid::model! {
    /// The same pair as four region modes (one field): the region crossings of both surfaces
    /// fall on the same instants.
    pub model TwinRegions {
        state x, v, y, w;
        surface a = x - 0.5;
        surface b = y - 1.0;
        mode P where a > 0, b > 0 { d(x) = v; d(v) = -x; d(y) = w; d(w) = -y; }
        mode Q where a < 0, b > 0 { d(x) = v; d(v) = -x; d(y) = w; d(w) = -y; }
        mode R where a < 0, b < 0 { d(x) = v; d(v) = -x; d(y) = w; d(w) = -y; }
        mode T where a > 0, b < 0 { d(x) = v; d(v) = -x; d(y) = w; d(w) = -y; }
    }
}

/// The events come in pairs at one instant each: both the same `t`, surface 0 first, at the
/// closed-form times `π/3, 5π/3, 7π/3, …` (to the located accuracy).
fn paired<M, const N: usize>(events: &[hybrid::Event<M, N>], rtol: f64) {
    let closed = [1.0, 5.0, 7.0, 11.0, 13.0, 17.0, 19.0].map(|k| k * PI / 3.0);
    assert_eq!(events.len(), 2 * closed.len(), "rtol {rtol}");
    for (pair, t) in events.chunks(2).zip(closed) {
        assert_eq!(pair[0].t, pair[1].t, "rtol {rtol}: one instant");
        assert_eq!((pair[0].surface, pair[1].surface), (0, 1), "rtol {rtol}");
        assert!(
            (pair[0].t - t).abs() < 1e3 * rtol,
            "rtol {rtol}: {} vs {t}",
            pair[0].t
        );
    }
}

#[test]
fn events_reached_together_are_logged_at_one_instant_in_surface_order() {
    for rtol in [1e-3, 1e-6, 1e-9] {
        let opts = Options::default().rtol(rtol).atol(1e-3 * rtol);
        let x0 = Twins::state(1.0, 0.0, 2.0, 0.0, 0.0);
        let traj = simulate(&Twins, TwinsMode::Run, 0.0, x0, 20.0, &opts).unwrap();
        paired(&traj.events, rtol);
        assert_eq!(traj.last.x[Twins::N], 77.0);
        let x0 = TwinRegions::state(1.0, 0.0, 2.0, 0.0);
        let traj = simulate(&TwinRegions, TwinRegionsMode::P, 0.0, x0, 20.0, &opts).unwrap();
        paired(&traj.events, rtol);
    }
}

hybrid::model! {
    /// Sliding on the unit circle: outside, a rotation with a pull inwards; inside, a rotation
    /// with a push outwards `(0.3 − y)` that stops at `y = 0.3`, where sliding ends.
    pub model Circle {
        state x, y;
        surface s = x * x + y * y - 1.0;
        mode Out where s > 0 { d(x) = -y - 0.5 * x; d(y) = x - 0.5 * y; }
        mode In where s < 0 { d(x) = -y + (0.3 - y) * x; d(y) = x + (0.3 - y) * y; }
    }
}

/// The Newton correction `h (fα − fβ)/(fαn − fβn)` that would put `(x, y)` on the circle, in
/// the scaled RMS norm of the error control.
fn circle_correction(x: f64, y: f64, atol: f64, rtol: f64) -> f64 {
    let h = x * x + y * y - 1.0;
    let (fa, fb) = (
        [-y - 0.5 * x, x - 0.5 * y],
        [-y + (0.3 - y) * x, x + (0.3 - y) * y],
    );
    let normal = |f: [f64; 2]| 2.0 * x * f[0] + 2.0 * y * f[1];
    let c = h / (normal(fa) - normal(fb));
    let dx = (fa[0] - fb[0]) * c / (atol + rtol * x.abs());
    let dy = (fa[1] - fb[1]) * c / (atol + rtol * y.abs());
    ((dx * dx + dy * dy) / 2.0).sqrt()
}

#[test]
fn every_sliding_sample_is_on_the_surface_to_the_projection_threshold() {
    // The README promises a sliding state within a thousandth of the tolerance of its
    // surface. The samples at events (a sliding exit, located on the dense output) were up to
    // 30 times further off before they were projected too.
    for (rtol, atol) in [(1e-3, 1e-3), (1e-3, 1e-6), (1e-4, 1e-4), (1e-4, 1e-7)] {
        let opts = Options::default().rtol(rtol).atol(atol);
        let mut exits = 0;
        for k in 0..20 {
            let x0 = Circle::state(0.0, -1.05 - 0.05 * f64::from(k));
            let traj = simulate(&Circle, CircleMode::Out, 0.0, x0, 10.0, &opts).unwrap();
            exits += traj.events_of(EventKind::SlidingEnd).count();
            for s in traj.steps.iter().filter(|s| s.motion.is_sliding()) {
                let c = circle_correction(s.x[0], s.x[1], atol, rtol);
                assert!(c <= 1e-3, "rtol {rtol} atol {atol}: t = {}, {c:e}", s.t);
            }
            for e in traj.events_of(EventKind::SlidingEnd) {
                // Sliding ends where the inner field is tangent: y = 0.3.
                assert!((e.x[1] - 0.3).abs() < 1e2 * rtol, "{}", e.x[1]);
            }
        }
        assert!(exits >= 20, "{exits}");
    }
}
