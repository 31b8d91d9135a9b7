//! Filippov sliding on the intersection of two region surfaces: two relays, each pushing its
//! own coordinate onto its surface, with an extra coordinate `z` whose rate `cₖ` in each of the
//! four modes reveals the weights of the sliding field (`z' = Σ w_c cₖ`).
//!
//! Relay `x` pushes with `∓1 + a + ramp·t ± k` (the last sign that of `y`), relay `y` with
//! `∓1 + b ± m` (the last sign that of `x`): `k = m = 0` decouples them, and then the bilinear
//! field of the engine is each relay's own Filippov sliding, `λ₀ = (1 + a + ramp·t)/2`,
//! `λ₁ = (1 + b)/2` (weights of the positive sides).
//!
//! Three and four surfaces use the hand-written `RelayArray` of `hybrid-models` (bitmask
//! modes, a witness coordinate in the same way).

use hybrid_models as models;

use hybrid::{simulate, Error, EventKind, Model, Motion, Options, Slide, State, Trajectory};
use models::relay_array::RelayArray;

hybrid::model! {
    /// Two relays and a witness coordinate.
    model Relays {
        param a: f64 = 0.5;
        param b: f64 = -0.3;
        param ramp: f64 = 0.0;
        param k: f64 = 0.0;
        param m: f64 = 0.0;
        param c0: f64 = 1.0;
        param c1: f64 = 2.0;
        param c2: f64 = 3.0;
        param c3: f64 = 5.0;
        state x, y, z;
        surface sx = x;
        surface sy = y;
        mode NN where sx < 0, sy < 0 {
            d(x) = 1.0 + a + ramp * t - k; d(y) = 1.0 + b - m; d(z) = c0;
        }
        mode PN where sx > 0, sy < 0 {
            d(x) = -1.0 + a + ramp * t - k; d(y) = 1.0 + b + m; d(z) = c1;
        }
        mode NP where sx < 0, sy > 0 {
            d(x) = 1.0 + a + ramp * t + k; d(y) = -1.0 + b - m; d(z) = c2;
        }
        mode PP where sx > 0, sy > 0 {
            d(x) = -1.0 + a + ramp * t + k; d(y) = -1.0 + b + m; d(z) = c3;
        }
    }
}

fn tight() -> Options {
    Options::default().rtol(1e-10).atol(1e-12)
}

/// The relays from `(x, y, 0)` in `PP` at `t = 0` to `t_end`, at tight tolerances.
fn from_pp(r: &Relays, x: f64, y: f64, t_end: f64) -> Trajectory<RelaysMode, 3> {
    simulate(
        r,
        RelaysMode::PP,
        0.0,
        Relays::state(x, y, 0.0),
        t_end,
        &tight(),
    )
    .unwrap()
}

/// `z'` for the bilinear weights `λ` (positive sides of `x` and `y`).
fn witness_rate(r: &Relays, l: [f64; 2]) -> f64 {
    (1.0 - l[1]) * ((1.0 - l[0]) * r.c0 + l[0] * r.c1) + l[1] * ((1.0 - l[0]) * r.c2 + l[0] * r.c3)
}

#[test]
fn decoupled_relays_slide_on_the_intersection_with_each_relays_own_weights() {
    let r = Relays::default();
    let t_end = 10.0;
    let traj = from_pp(&r, 1.0, 2.0, t_end);
    // y reaches its surface first (y' = −1.3 from 2), then x (x' = −0.5 from 1) at t = 2.
    let t_y = 2.0 / 1.3;
    let kinds: Vec<_> = traj.events.iter().map(|e| (e.kind, e.t)).collect();
    assert_eq!(traj.events.len(), 2, "{kinds:?}");
    assert_eq!(traj.events[0].kind, EventKind::SlidingStart);
    assert!((traj.events[0].t - t_y).abs() < 1e-9, "{kinds:?}");
    assert_eq!(traj.events[1].kind, EventKind::SlidingStart);
    assert!((traj.events[1].t - 2.0).abs() < 1e-9, "{kinds:?}");
    assert!(matches!(
        traj.last.motion,
        Motion::Intersection(i) if i.surfaces() == [0, 1]
            && i.modes() == [RelaysMode::NN, RelaysMode::PN, RelaysMode::NP, RelaysMode::PP]
    ));
    // Held on both surfaces by the projection.
    assert!(
        traj.last.x[0].abs() < 1e-12 && traj.last.x[1].abs() < 1e-12,
        "{}",
        traj.last.x
    );
    // z: c₃ = 5 in PP; on y alone between PP (y' = −1.3) and PN (y' = 0.7) the weight of PP is
    // 0.35; on both, λ = (0.75, 0.35).
    let on_y = 0.35 * r.c3 + 0.65 * r.c1;
    let z = r.c3 * t_y + on_y * (2.0 - t_y) + witness_rate(&r, [0.75, 0.35]) * (t_end - 2.0);
    assert!(
        (traj.last.x[2] - z).abs() < 1e-8 * z,
        "{} vs {z}",
        traj.last.x[2]
    );
}

#[test]
fn sliding_on_the_intersection_takes_large_steps() {
    let r = Relays::default();
    for t_end in [10.0, 1e3, 1e6] {
        let traj = from_pp(&r, 1.0, 2.0, t_end);
        assert_eq!(traj.events.len(), 2);
        assert!(traj.stats.steps_accepted < 60, "{t_end}: {:?}", traj.stats);
    }
}

/// Newton's method on the two bilinear tangency conditions, from the centre of the square:
/// an independent solution of what the engine solves as a quadratic.
fn newton_weights(n: [[f64; 4]; 2]) -> [f64; 2] {
    let g = |n: [f64; 4], l: [f64; 2]| {
        (1.0 - l[1]) * ((1.0 - l[0]) * n[0] + l[0] * n[1])
            + l[1] * ((1.0 - l[0]) * n[2] + l[0] * n[3])
    };
    let grad = |n: [f64; 4], l: [f64; 2]| {
        [
            (1.0 - l[1]) * (n[1] - n[0]) + l[1] * (n[3] - n[2]),
            ((1.0 - l[0]) * n[2] + l[0] * n[3]) - ((1.0 - l[0]) * n[0] + l[0] * n[1]),
        ]
    };
    let mut l = [0.5, 0.5];
    for _ in 0..50 {
        let (g0, g1) = (g(n[0], l), g(n[1], l));
        let (j0, j1) = (grad(n[0], l), grad(n[1], l));
        let det = j0[0] * j1[1] - j0[1] * j1[0];
        l[0] -= (j1[1] * g0 - j0[1] * g1) / det;
        l[1] -= (-j1[0] * g0 + j0[0] * g1) / det;
    }
    l
}

#[test]
fn coupled_relays_slide_with_the_weights_that_make_both_rates_vanish() {
    let r = Relays {
        k: 0.2,
        m: 0.3,
        ..Relays::default()
    };
    let t_end = 6.0;
    let traj = from_pp(&r, 1.0, 2.0, t_end);
    let start = traj
        .events
        .iter()
        .find(|e| matches!(e.after, Motion::Intersection(_)))
        .expect("sliding on the intersection");
    // Normal components in the corners NN, PN, NP, PP.
    let rates = |mode| {
        let f = r.field(mode, 0.0, &State::<3>::zeros());
        (f[0], f[1])
    };
    let corners = Relays::MODES.map(rates);
    let n = [corners.map(|c| c.0), corners.map(|c| c.1)];
    let l = newton_weights(n);
    assert!(l.iter().all(|v| (0.0..=1.0).contains(v)), "{l:?}");
    // The witness grows at the bilinear rate from the start of sliding on the intersection.
    let rate = witness_rate(&r, l);
    let z = start.x[2] + rate * (t_end - start.t);
    assert!(
        (traj.last.x[2] - z).abs() < 1e-8 * z,
        "{} vs {z}",
        traj.last.x[2]
    );
    assert!(traj.last.x[0].abs() < 1e-12 && traj.last.x[1].abs() < 1e-12);
}

#[test]
fn intersection_sliding_ends_when_a_weight_reaches_one() {
    // x' = ∓1 + t/4: λ₀ = (1 + t/4)/2 reaches 1 at t = 4, after which x leaves to x > 0 with
    // x' = −1 + t/4 while y keeps sliding: x(t) = −(t − 4) + (t² − 16)/8.
    let r = Relays {
        a: 0.0,
        ramp: 0.25,
        ..Relays::default()
    };
    let t_end = 6.0;
    let traj = from_pp(&r, 1.0, 2.0, t_end);
    let end = traj
        .events
        .iter()
        .find(|e| e.kind == EventKind::SlidingEnd)
        .expect("the end of sliding on the intersection");
    assert!(matches!(end.before, Motion::Intersection(_)));
    assert!((end.t - 4.0).abs() < 1e-8, "{}", end.t);
    assert_eq!(end.surface, 0);
    assert!(matches!(
        traj.last.motion,
        Motion::Filippov(Slide {
            surface: 1,
            alpha: RelaysMode::PN,
            beta: RelaysMode::PP,
            ..
        })
    ));
    let x = -(t_end - 4.0) + (t_end * t_end - 16.0) / 8.0;
    assert!(
        (traj.last.x[0] - x).abs() < 1e-8,
        "{} vs {x}",
        traj.last.x[0]
    );
    assert!(traj.last.x[1].abs() < 1e-12);
}

/// The witness rate `Σ_c w_c(λ) (c + 1)` of three relays.
fn witness3(l: [f64; 3]) -> f64 {
    (0..8)
        .map(|c: u32| {
            let w: f64 = (0..3)
                .map(|j| if c >> j & 1 == 1 { l[j] } else { 1.0 - l[j] })
                .product();
            w * f64::from(c + 1)
        })
        .sum()
}

fn three(drift: [f64; 3], ramp: f64, coupling: f64) -> RelayArray<3> {
    RelayArray {
        drift,
        ramp,
        coupling,
    }
}

#[test]
fn hand_written_bitmask_modes_slide_on_two_surfaces() {
    // Two relays of three slide together; the third (x₂' = 1.2 from x₂ = −3) does not reach
    // its surface by t = 2.4.
    let m = three([0.5, -0.3, 0.2], 0.0, 0.0);
    let x0 = State::<4>::from([1.0, 2.0, -3.0, 0.0]);
    let traj = simulate(&m, 0b011, 0.0, x0, 2.4, &tight()).unwrap();
    assert!(matches!(
        traj.last.motion,
        Motion::Intersection(i) if i.surfaces() == [0, 1]
            && i.modes() == [0b000, 0b001, 0b010, 0b011]
    ));
    assert!((traj.last.x[2] - (-3.0 + 1.2 * 2.4)).abs() < 1e-10);
}

#[test]
fn three_decoupled_relays_slide_on_the_triple_intersection() {
    // x₁ at 2/1.3, x₀ at 2, x₂ at 3/0.8 = 3.75; then λ = ((1 + dᵢ)/2) = (0.75, 0.35, 0.6).
    let m = three([0.5, -0.3, 0.2], 0.0, 0.0);
    let x0 = State::<4>::from([1.0, 2.0, 3.0, 0.0]);
    let t_end = 6.0;
    let traj = simulate(&m, 0b111, 0.0, x0, t_end, &tight()).unwrap();
    let kinds: Vec<_> = traj.events.iter().map(|e| (e.kind, e.t)).collect();
    assert_eq!(traj.events.len(), 3, "{kinds:?}");
    for (e, t) in traj.events.iter().zip([2.0 / 1.3, 2.0, 3.75]) {
        assert_eq!(e.kind, EventKind::SlidingStart);
        assert!((e.t - t).abs() < 1e-9, "{kinds:?}");
    }
    assert!(matches!(
        traj.last.motion,
        Motion::Intersection(i) if i.surfaces() == [0, 1, 2]
    ));
    assert!(
        (0..3).all(|i| traj.last.x[i].abs() < 1e-12),
        "{}",
        traj.last.x
    );
    let start = &traj.events[2];
    let z = start.x[3] + witness3([0.75, 0.35, 0.6]) * (t_end - start.t);
    assert!(
        (traj.last.x[3] - z).abs() < 1e-8 * z,
        "{} vs {z}",
        traj.last.x[3]
    );
}

/// Newton's method on the three multilinear tangency conditions of `m` with a numerical
/// Jacobian: an independent solution for the coupled relays.
fn newton3(m: &RelayArray<3>) -> [f64; 3] {
    let f = |c: u8| <RelayArray<3> as Model<4, 3>>::field(m, c, 0.0, &State::<4>::zeros());
    let g = |l: [f64; 3]| {
        let mut g = [0.0; 3];
        for c in 0..8u8 {
            let w: f64 = (0..3)
                .map(|j| if c >> j & 1 == 1 { l[j] } else { 1.0 - l[j] })
                .product();
            for (j, gj) in g.iter_mut().enumerate() {
                *gj += w * f(c)[j];
            }
        }
        g
    };
    let mut l = [0.5; 3];
    for _ in 0..40 {
        let g0 = g(l);
        let mut jac = hybrid::nalgebra::Matrix3::zeros();
        for i in 0..3 {
            let mut lp = l;
            lp[i] += 1e-7;
            let gp = g(lp);
            for j in 0..3 {
                jac[(j, i)] = (gp[j] - g0[j]) / 1e-7;
            }
        }
        let step = jac
            .lu()
            .solve(&hybrid::nalgebra::Vector3::from(g0))
            .unwrap();
        for i in 0..3 {
            l[i] -= step[i];
        }
    }
    l
}

#[test]
fn three_coupled_relays_slide_with_weights_that_make_every_rate_vanish() {
    let m = three([0.3, -0.2, 0.1], 0.0, 0.2);
    let x0 = State::<4>::from([1.0, 2.0, 3.0, 0.0]);
    let t_end = 12.0;
    let traj = simulate(&m, 0b111, 0.0, x0, t_end, &tight()).unwrap();
    let start = traj
        .events
        .iter()
        .find(|e| matches!(e.after, Motion::Intersection(i) if i.surfaces().len() == 3))
        .expect("sliding on the triple intersection");
    assert!(
        (0..3).all(|i| traj.last.x[i].abs() < 1e-12),
        "{}",
        traj.last.x
    );
    let l = newton3(&m);
    assert!(l.iter().all(|v| (0.0..=1.0).contains(v)), "{l:?}");
    // The decoupled weights would be (0.65, 0.4, 0.55): the coupling moves them.
    assert!((l[0] - 0.65).abs() > 1e-3, "{l:?}");
    let z = start.x[3] + witness3(l) * (t_end - start.t);
    assert!(
        (traj.last.x[3] - z).abs() < 1e-7 * z,
        "{} vs {z}",
        traj.last.x[3]
    );
}

#[test]
fn sliding_on_three_surfaces_ends_on_two_when_a_weight_reaches_one() {
    // x₀' = ∓1 + t/10: λ₀ = (1 + t/10)/2 reaches 1 at t = 10, where x₀ leaves to x₀ > 0
    // (x₀ = −(t − 10) + (t² − 100)/20) and the other two go on sliding together.
    let m = three([0.0, -0.3, 0.2], 0.1, 0.0);
    let x0 = State::<4>::from([1.0, 2.0, 3.0, 0.0]);
    let t_end = 12.0;
    let traj = simulate(&m, 0b111, 0.0, x0, t_end, &tight()).unwrap();
    let end = traj
        .events
        .iter()
        .find(|e| e.kind == EventKind::SlidingEnd)
        .expect("the end of sliding on three surfaces");
    assert!(matches!(end.before, Motion::Intersection(i) if i.surfaces().len() == 3));
    assert!((end.t - 10.0).abs() < 1e-8, "{}", end.t);
    assert_eq!(end.surface, 0);
    assert!(
        matches!(
            traj.last.motion,
            Motion::Intersection(i) if i.surfaces() == [1, 2]
                && i.modes() == [0b001, 0b011, 0b101, 0b111]
        ),
        "{}",
        traj.last.motion
    );
    let x = -(t_end - 10.0) + (t_end * t_end - 100.0) / 20.0;
    assert!(
        (traj.last.x[0] - x).abs() < 1e-8,
        "{} vs {x}",
        traj.last.x[0]
    );
    assert!(traj.last.x[1].abs() < 1e-12 && traj.last.x[2].abs() < 1e-12);
}

#[test]
fn a_fourth_surface_reached_while_sliding_on_three_is_an_error() {
    let m = RelayArray {
        drift: [0.5, -0.3, 0.2, 0.1],
        ramp: 0.0,
        coupling: 0.0,
    };
    // x₁ at 2/1.3, x₀ at 2, x₂ at 3.75, x₃ at 4/0.9 = 4.444…, where the engine stops.
    let x0 = State::<5>::from([1.0, 2.0, 3.0, 4.0, 0.0]);
    let failure = simulate(&m, 0b1111, 0.0, x0, 10.0, &tight()).unwrap_err();
    match &failure.error {
        Error::IntersectionSliding { surfaces, at, .. } => {
            let indices: Vec<usize> = surfaces.iter().map(|s| s.index).collect();
            assert_eq!(indices, [0, 1, 2]);
            assert!((at.t - 4.0 / 0.9).abs() < 1e-8, "{at}");
        }
        e => panic!("{e}"),
    }
    // The trajectory up to the error: the three slides that began, steps up to t = 4/0.9.
    let traj = &failure.trajectory;
    assert_eq!(traj.termination, hybrid::Termination::Failed);
    let starts: Vec<f64> = traj
        .events_of(hybrid::EventKind::SlidingStart)
        .map(|e| e.t)
        .collect();
    assert_eq!(starts.len(), 3, "{starts:?}");
    for (t, expected) in starts.iter().zip([2.0 / 1.3, 2.0, 3.75]) {
        assert!((t - expected).abs() < 1e-8, "{t} vs {expected}");
    }
    assert!((traj.last.t - 4.0 / 0.9).abs() < 1e-8, "{}", traj.last.t);
    assert_eq!(traj.steps.last().map(|s| s.t), Some(traj.last.t));
}

#[test]
fn both_surfaces_reached_at_the_same_instant() {
    // x' = y' = −1 from (1, 1): both relays arrive at t = 1; the engine takes one surface,
    // then the other at the same instant, and slides on the intersection.
    let r = Relays {
        a: 0.0,
        b: 0.0,
        ..Relays::default()
    };
    let traj = from_pp(&r, 1.0, 1.0, 3.0);
    assert!(
        traj.events.iter().all(|e| (e.t - 1.0).abs() < 1e-9),
        "{:?}",
        traj.events
    );
    assert!(matches!(traj.last.motion, Motion::Intersection(_)));
    // λ = (1/2, 1/2): z' = (c₀ + c₁ + c₂ + c₃)/4 = 2.75 after t = 1.
    let z = r.c3 + 2.75 * 2.0;
    assert!(
        (traj.last.x[2] - z).abs() < 1e-8 * z,
        "{} vs {z}",
        traj.last.x[2]
    );
}

#[test]
fn crossing_a_second_surface_while_sliding_on_the_first() {
    // y' = −3 above its surface and −1 below (b = −2): y crosses at t = 8/3 while x slides
    // (from t = 2). The sliding on x goes on below y with the weights of the modes there.
    let r = Relays {
        b: -2.0,
        ..Relays::default()
    };
    let t_end = 4.0;
    let traj = from_pp(&r, 1.0, 8.0, t_end);
    assert!(
        matches!(traj.last.motion, Motion::Filippov(s) if s.surface == 0),
        "{:?}",
        traj.events
    );
    assert!(
        traj.events
            .iter()
            .all(|e| !matches!(e.after, Motion::Intersection(_))),
        "{:?}",
        traj.events
    );
    let t_cross = 8.0 / 3.0;
    assert!(traj.last.x[0].abs() < 1e-12);
    assert!(
        (traj.last.x[1] - (-(t_end - t_cross))).abs() < 1e-9,
        "{}",
        traj.last.x[1]
    );
    // z: 5 in PP up to t = 2, then 0.25 c₂ + 0.75 c₃ = 4.5 above y, 0.25 c₀ + 0.75 c₁ = 1.75
    // below.
    let z = 5.0 * 2.0 + 4.5 * (t_cross - 2.0) + 1.75 * (t_end - t_cross);
    assert!(
        (traj.last.x[2] - z).abs() < 1e-8 * z,
        "{} vs {z}",
        traj.last.x[2]
    );
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig { cases: 100, ..Default::default() })]

    /// From random starts, with random drifts and couplings that keep both surfaces
    /// attracting (`|a| + |k| < 1`, `|b| + |m| < 1`), the relays end on the intersection, held
    /// there, and the witness grows at the bilinear rate of the weights Newton's method finds.
    #[test]
    fn random_relays_slide_with_the_bilinear_weights(
        a in -0.6f64..0.6, b in -0.6f64..0.6, k in -0.3f64..0.3, m in -0.3f64..0.3,
        x in 0.2f64..2.0, y in 0.2f64..2.0,
    ) {
        let r = Relays { a, b, k, m, ..Relays::default() };
        let t_end = 3.0 * (x + y) / 0.1;
        let traj = from_pp(&r, x, y, t_end);
        let start = traj
            .events
            .iter()
            .find(|e| matches!(e.after, Motion::Intersection(_)))
            .expect("sliding on the intersection");
        let held = matches!(traj.last.motion, Motion::Intersection(_));
        proptest::prop_assert!(held, "{:?}", traj.events);
        proptest::prop_assert!(traj.last.x[0].abs() < 1e-12 && traj.last.x[1].abs() < 1e-12);
        let corners = Relays::MODES.map(|mode| {
            let f = r.field(mode, 0.0, &State::<3>::zeros());
            (f[0], f[1])
        });
        let l = newton_weights([corners.map(|c| c.0), corners.map(|c| c.1)]);
        proptest::prop_assert!(l.iter().all(|v| (0.0..=1.0).contains(v)), "{:?}", l);
        let z = start.x[2] + witness_rate(&r, l) * (t_end - start.t);
        proptest::prop_assert!((traj.last.x[2] - z).abs() < 1e-8 * z, "{} vs {}", traj.last.x[2], z);
    }
}

#[test]
fn naive_switching_applies_every_crossing_of_a_step() {
    // Forward Euler without sliding handling chatters across both surfaces, often across both
    // in one step: after every step the mode is the one of the region the state is in.
    let r = Relays::default();
    let traj = simulate(
        &r,
        RelaysMode::PP,
        0.0,
        Relays::state(0.013, 0.017, 0.0),
        1.0,
        &Options::naive_euler(0.01),
    )
    .unwrap();
    assert!(traj.stats.mode_switches > 50, "{:?}", traj.stats);
    // The last sample at each time (a step with an event also records the state before it).
    let after_events = traj
        .steps
        .windows(2)
        .filter(|w| w[1].t > w[0].t)
        .map(|w| &w[0]);
    for s in after_events.filter(|s| s.x[0] != 0.0 && s.x[1] != 0.0) {
        assert_eq!(
            Motion::Mode(r.mode_at(s.t, &s.x).unwrap()),
            s.motion,
            "at {}",
            s.t
        );
    }
}

#[test]
fn the_seed_algorithm_stops_with_a_typed_error_where_a_second_surface_holds() {
    // Sliding on y with the seed's Algorithm 1, the state reaches x = 0 (t = 2): the crossing
    // takes effect at the end of that sliding step instead of being missed. The relays then
    // hold the state on both surfaces, which the algorithm cannot follow (it slides on one
    // surface at a time; alternating between them is no solution: on four friction contacts
    // it drifted the masses to −14..−24 where they stick at 2..3), so the run ends with a
    // typed error there, the trajectory up to it still on y.
    let r = Relays::default();
    let step = 1e-3;
    let failure = simulate(
        &r,
        RelaysMode::PP,
        0.0,
        Relays::state(1.0, 2.0, 0.0),
        3.0,
        &Options::seed_algorithm(step, 20),
    )
    .unwrap_err();
    match &failure.error {
        Error::IntersectionSliding { surfaces, at, .. } => {
            let indices: Vec<usize> = surfaces.iter().map(|s| s.index).collect();
            assert_eq!(indices, [0, 1]);
            // x = 2 − t reaches 0 at t = 2, noticed at the end of the step past it.
            assert!(at.t >= 2.0 && at.t <= 2.0 + 2.0 * step, "{at}");
        }
        e => panic!("{e}"),
    }
    let last = &failure.trajectory.last;
    assert!(
        last.x[0].abs() < 2.0 * step && last.x[1].abs() < 2.0 * step,
        "{last:?}"
    );
}

hybrid::model! {
    /// A bead held on a ring `x² + y² = 1` in the plane `z = 0` by two relays, and turning
    /// about the axis at the rate `wi` inside the ring and `wo` outside.
    model Ring {
        param wi: f64 = 3.0;
        param wo: f64 = 2.0;
        param k: f64 = 1.0;
        state x, y, z;
        surface ring = x * x + y * y - 1.0;
        surface plane = z;
        mode InBelow where ring < 0, plane < 0 {
            d(x) = -wi * y + k * x; d(y) = wi * x + k * y; d(z) = k;
        }
        mode OutBelow where ring > 0, plane < 0 {
            d(x) = -wo * y - k * x; d(y) = wo * x - k * y; d(z) = k;
        }
        mode InAbove where ring < 0, plane > 0 {
            d(x) = -wi * y + k * x; d(y) = wi * x + k * y; d(z) = -k;
        }
        mode OutAbove where ring > 0, plane > 0 {
            d(x) = -wo * y - k * x; d(y) = wo * x - k * y; d(z) = -k;
        }
    }
}

/// From `(2, 0, ½)` the bead falls to the plane (`z = ½ − t`, at `t = ½`), slides on it
/// inwards (`r = 2e⁻ᵗ`, the ring at `t = ln 2`), turning at `wo`, and then on the ring's
/// intersection with the plane, where both relays hold (`λ = (½, ½)`) and the turning is the
/// mean `(wi + wo)/2`. So at `t = 20` the angle is `wo ln 2 + (wi + wo)/2 (20 − ln 2)`: the
/// sliding on a curved intersection, its weights and its projection keep the phase over ten
/// turns.
#[test]
fn a_bead_held_on_a_ring_by_two_relays_keeps_its_phase() {
    let ring = Ring::default();
    let x0 = State::<3>::new(2.0, 0.0, 0.5);
    let traj = simulate(&ring, RingMode::OutAbove, 0.0, x0, 20.0, &tight()).unwrap();
    let starts: Vec<_> = traj
        .events
        .iter()
        .map(|e| (e.kind, e.surface, e.t))
        .collect();
    assert_eq!(starts.len(), 2, "{starts:?}");
    let ln2 = 2f64.ln();
    assert!((starts[0].2 - 0.5).abs() < 1e-9 && (starts[1].2 - ln2).abs() < 1e-9);
    assert!(matches!(
        traj.last.motion,
        Motion::Intersection(i) if i.surfaces().len() == 2
    ));
    let phase = ring.wo * ln2 + 0.5 * (ring.wi + ring.wo) * (20.0 - ln2);
    let expected = State::<3>::new(phase.cos(), phase.sin(), 0.0);
    assert!(
        (traj.last.x - expected).amax() < 1e-7,
        "{} vs {expected}",
        traj.last.x
    );
}

hybrid::model! {
    /// Two relays whose drifts ramp up, `x' = −sign(x) + ax t`, `y' = −sign(y) + ay t`, and a
    /// clock `z`.
    model Ramps {
        param ax: f64 = 1.0;
        param ay: f64 = 0.5;
        state x, y, z;
        surface sx = x;
        surface sy = y;
        mode NN where sx < 0, sy < 0 { d(x) = 1.0 + ax * t; d(y) = 1.0 + ay * t; d(z) = 1.0; }
        mode PN where sx > 0, sy < 0 { d(x) = -1.0 + ax * t; d(y) = 1.0 + ay * t; d(z) = 1.0; }
        mode NP where sx < 0, sy > 0 { d(x) = 1.0 + ax * t; d(y) = -1.0 + ay * t; d(z) = 1.0; }
        mode PP where sx > 0, sy > 0 { d(x) = -1.0 + ax * t; d(y) = -1.0 + ay * t; d(z) = 1.0; }
    }
}

/// Two relays with ramping drifts from `(0.3, −0.2)`: `y` reaches its surface at
/// `−1/ay + √(1/ay² + 0.4/ay)`, `x` at `1 − √0.4`, and each holds while its drift stays below 1,
/// then leaves tangentially, `x = ax (t − 1/ax)²/2` after `1/ax`, likewise `y`. With
/// `ay = ½` the relays let go at `t = 1` and `2`, one after the other; with `ay = 1` both at
/// `t = 1`, a tangential exit from the corner in which every leaving field's normal
/// components vanish at the exit itself (before, `Error::IntersectionSliding`: the
/// first-order signs showed no way out; now the fields a probe step on decide). At `t = 3`:
/// `(2, (3 − 1/ay)² ay/2)`.
#[test]
fn relays_that_let_go_together_or_in_turn_leave_the_corner_tangentially() {
    for (ay, ends) in [(0.5, vec![1.0, 2.0]), (1.0, vec![1.0, 1.0])] {
        let r = Ramps {
            ay,
            ..Ramps::default()
        };
        for tol in [1e-6, 1e-10] {
            let opts = Options::default().rtol(tol).atol(tol);
            let x0 = State::<3>::new(0.3, -0.2, 0.0);
            let traj = simulate(&r, RampsMode::PN, 0.0, x0, 3.0, &opts).unwrap();
            let kinds: Vec<_> = traj.events.iter().map(|e| (e.kind, e.surface)).collect();
            use EventKind::{SlidingEnd as End, SlidingStart as Start};
            assert_eq!(kinds, [(Start, 1), (Start, 0), (End, 0), (End, 1)]);
            let times: Vec<f64> = traj.events.iter().map(|e| e.t).collect();
            let y_on = -1.0 / ay + (1.0 / (ay * ay) + 0.4 / ay).sqrt();
            let expected = [y_on, 1.0 - 0.4f64.sqrt(), ends[0], ends[1]];
            for (t, e) in times.iter().zip(expected) {
                assert!((t - e).abs() < 1e-8, "{times:?} vs {expected:?}");
            }
            let y3 = ay * (3.0 - 1.0 / ay).powi(2) / 2.0;
            assert_eq!(traj.last.motion, Motion::Mode(RampsMode::PP));
            let want = State::<3>::new(2.0, y3, 3.0);
            assert!((traj.last.x - want).amax() < 1e-9, "{}", traj.last.x);
        }
    }
}
