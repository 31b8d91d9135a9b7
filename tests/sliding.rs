//! Sliding motion: Filippov sliding on region surfaces, constrained sliding after a jump,
//! chatter-freedom, and the seed's Algorithm 1.

use hybrid_models::hand_written as common;

use common::*;
use hybrid::nalgebra::vector;
use hybrid::{simulate, EventKind, Motion, Options, SlidingMethod, Termination};

#[test]
fn attracting_surface_is_reached_exactly_and_held_with_o1_events() {
    let opts = Options::default();
    for horizon in [10.0, 1e3, 1e6] {
        let traj = simulate(&Attracting, Side::Neg, 0.0, vector![-1.0], horizon, &opts).unwrap();
        // Exactly one event: the sliding start at t = 1 (x' = +1 from x = −1).
        assert_eq!(traj.events.len(), 1, "{:?}", traj.events);
        let e = &traj.events[0];
        assert_eq!(e.kind, EventKind::SlidingStart);
        assert!((e.t - 1.0).abs() < 1e-12, "entry at {}", e.t);
        // Filippov: r = 1/2, v = 0: the state stays at 0 exactly (projection).
        assert_eq!(traj.last.x[0], 0.0);
        assert!(matches!(traj.last.motion, Motion::Filippov(_)));
        assert!((traj.stats.sliding_time - (horizon - 1.0)).abs() < 1e-9 * horizon);
        // Large steps along the surface: the step count does not grow with the horizon.
        assert!(traj.stats.steps_accepted < 60, "{:?}", traj.stats);
    }
}

#[test]
fn filippov_2d_entry_sliding_and_tangential_exit_match_closed_form() {
    let opts = Options::default()
        .rtol(1e-12)
        .atol(1e-12)
        .output_times((0..=30).map(|k| f64::from(k) * 0.1));
    let traj = simulate(&Filippov2d, Side::Pos, 0.0, vector![0.0, 1.0], 3.0, &opts).unwrap();
    let kinds: Vec<_> = traj.events.iter().map(|e| e.kind).collect();
    assert_eq!(kinds, [EventKind::SlidingStart, EventKind::SlidingEnd]);
    let (entry, exit) = (&traj.events[0], &traj.events[1]);
    assert!((entry.t - FILIPPOV_ENTRY).abs() < 1e-9, "entry {}", entry.t);
    assert!(rel_err(&entry.x, &filippov_exact(FILIPPOV_ENTRY)) < 1e-9);
    assert!((exit.t - FILIPPOV_EXIT).abs() < 1e-9, "exit {}", exit.t);
    assert!(
        rel_err(&exit.x, &filippov_exact(FILIPPOV_EXIT)) < 1e-9,
        "{:?}",
        exit.x
    );
    assert_eq!(exit.after, Motion::Mode(Side::Neg));
    for s in &traj.outputs {
        assert!(
            rel_err(&s.x, &filippov_exact(s.t)) < 1e-9,
            "t = {} x = {:?}",
            s.t,
            s.x
        );
        if s.t > FILIPPOV_ENTRY + 1e-6 && s.t < FILIPPOV_EXIT - 1e-6 {
            // On the surface while sliding: held there by projection.
            assert!(s.x[1].abs() < 1e-12, "drift {} at {}", s.x[1], s.t);
        }
    }
    assert!(rel_err(&traj.last.x, &filippov_exact(3.0)) < 1e-9);
    assert!((traj.stats.sliding_time - 0.75).abs() < 1e-9);
}

hybrid::model! {
    /// The sliding motion of [`Filippov2d`] reduced to its surface `x₂ = 0`: `x₁' = 2/(2 − x₁)`.
    model Filippov2dReduced {
        state x1;
        mode Sliding { d(x1) = 2.0 / (2.0 - x1); }
    }
}

/// The error of a sliding step is the RMS over the motion's degrees of freedom (here one: the
/// normal component of the velocity is exactly 0), so at the same tolerance the engine accepts
/// and rejects the steps that the reduced ODE on the surface does: over the state's two
/// components the norm would be `1/√2` of it and the steps longer.
#[test]
fn sliding_steps_are_those_of_the_reduced_ode_at_the_same_tolerance() {
    let opts = Options::default();
    let full = simulate(&Filippov2d, Side::Pos, 1.0, vector![0.0, 0.0], 1.7, &opts).unwrap();
    let kinds: Vec<_> = full.events.iter().map(|e| e.kind).collect();
    assert_eq!(kinds, [EventKind::SlidingStart]);
    let reduced = simulate(
        &Filippov2dReduced,
        Filippov2dReducedMode::Sliding,
        1.0,
        vector![0.0],
        1.7,
        &opts,
    )
    .unwrap();
    let mut a: Vec<f64> = full.steps.iter().map(|s| s.t).collect();
    let mut b: Vec<f64> = reduced.steps.iter().map(|s| s.t).collect();
    // The engine records the point of the sliding start before and after the event.
    a.dedup();
    b.dedup();
    // The two velocities differ by rounding (Filippov's formula against `2/(2 − x₁)`), which
    // the error estimate — a difference of stages that cancels to `1e-7` of them — and the
    // controller amplify to about `1e-7` in the step times; the norm over both components
    // moves them by `3e-3`.
    assert_eq!(a.len(), b.len(), "{a:?} vs {b:?}");
    for (ta, tb) in a.iter().zip(&b) {
        assert!((ta - tb).abs() < 1e-6, "{a:?} vs {b:?}");
    }
    assert_eq!(full.stats.steps_rejected, reduced.stats.steps_rejected);
    assert!((full.last.x[0] - reduced.last.x[0]).abs() < 1e-9);
}

#[test]
fn filippov_2d_exit_towards_the_mode_it_came_from() {
    // From (0, −0.1) below: x₂ = −0.1 + t − t², x₁ = 2t reach the surface at
    // tₑ = (1 − √0.6)/2; sliding x₁ = 2 − √((2 − x₁ₑ)² − 4(t − tₑ)) until x₁ = 1, where the
    // field below turns tangent (r = 1) and the motion goes back below.
    let te = (1.0 - 0.6f64.sqrt()) / 2.0;
    let x1e = 2.0 * te;
    let tx = te + ((2.0 - x1e).powi(2) - 1.0) / 4.0;
    let opts = Options::default().rtol(1e-12).atol(1e-12);
    let traj = simulate(&Filippov2d, Side::Neg, 0.0, vector![0.0, -0.1], 2.0, &opts).unwrap();
    let kinds: Vec<_> = traj.events.iter().map(|e| e.kind).collect();
    assert_eq!(kinds, [EventKind::SlidingStart, EventKind::SlidingEnd]);
    assert!((traj.events[0].t - te).abs() < 1e-9);
    assert!(
        (traj.events[1].t - tx).abs() < 1e-9,
        "{} vs {tx}",
        traj.events[1].t
    );
    assert!((traj.events[1].x[0] - 1.0).abs() < 1e-9);
    assert_eq!(traj.events[1].after, Motion::Mode(Side::Neg));
    let s = 2.0 - tx;
    let exact = vector![1.0 + 2.0 * s, -s * s];
    assert!(rel_err(&traj.last.x, &exact) < 1e-9);
}

/// `x' = −1` for `x < 0`, `+1` for `x > 0`: both fields push away from `x = 0`.
struct Repeller;

impl hybrid::Model<1, 1> for Repeller {
    type Mode = Side;
    fn field(&self, mode: Side, _t: f64, _x: &hybrid::State<1>) -> hybrid::State<1> {
        match mode {
            Side::Neg => vector![-1.0],
            Side::Pos => vector![1.0],
        }
    }
    fn surface(&self, _i: usize, _t: f64, x: &hybrid::State<1>) -> f64 {
        x[0]
    }
    fn watch(&self, _mode: Side, _i: usize) -> hybrid::Watch {
        hybrid::Watch::Either
    }
    fn transition(
        &self,
        mode: Side,
        _i: usize,
        d: hybrid::Direction,
        _t: f64,
        _x: &hybrid::State<1>,
    ) -> hybrid::Transition<Side, 1> {
        region_switch(mode, d)
    }
}

#[test]
fn repelling_surface_is_reported_and_resolved_to_the_positive_side() {
    for start in [Side::Neg, Side::Pos] {
        let traj = simulate(
            &Repeller,
            start,
            0.0,
            vector![0.0],
            1.0,
            &Options::default(),
        )
        .unwrap();
        assert_eq!(traj.events.len(), 1);
        assert_eq!(traj.events[0].kind, EventKind::Repelling);
        assert_eq!(traj.events[0].after, Motion::Mode(Side::Pos));
        assert!((traj.last.x[0] - 1.0).abs() < 1e-12);
    }
}

#[test]
fn mode_switches_stay_bounded_while_naive_euler_chatters() {
    let engine = Options::default();
    let naive = Options::naive_euler(0.01);
    let run = |opts: &Options, horizon: f64| {
        simulate(
            &Filippov2d,
            Side::Pos,
            0.0,
            vector![0.0, 1.0],
            horizon,
            opts,
        )
        .unwrap()
        .stats
        .mode_switches
    };
    // Horizons inside the sliding interval (entry at 1, exit at 1.75): 1.05 → 1.5 is a tenfold
    // longer sliding phase (0.05 → 0.5).
    let (e_short, e_long) = (run(&engine, 1.05), run(&engine, 1.5));
    let (n_short, n_long) = (run(&naive, 1.05), run(&naive, 1.5));
    assert_eq!(e_short, 1);
    assert_eq!(e_long, 1);
    // Naive Euler switches at about every step while "sliding": ~5 vs ~50 switches.
    assert!(n_short >= 4, "naive short {n_short}");
    assert!(n_long >= 5 * n_short, "naive {n_short} → {n_long}");

    // The 1-D attracting surface over a tenfold horizon: same picture.
    let run1 = |opts: &Options, horizon: f64| {
        simulate(&Attracting, Side::Neg, 0.0, vector![-1.0], horizon, opts)
            .unwrap()
            .stats
            .mode_switches
    };
    assert_eq!(run1(&engine, 10.0), run1(&engine, 100.0));
    let (a, b) = (run1(&naive, 10.0), run1(&naive, 100.0));
    assert!(a > 100 && b > 9 * a, "naive {a} → {b}");
}

#[test]
fn seed_algorithm_follows_the_sliding_motion_to_first_order() {
    let opts = Options::default().sliding(SlidingMethod::SeedBisection {
        step: 1e-3,
        halvings: 30,
    });
    let traj = simulate(&Filippov2d, Side::Pos, 0.0, vector![0.0, 1.0], 3.0, &opts).unwrap();
    let kinds: Vec<_> = traj.events.iter().map(|e| e.kind).collect();
    assert_eq!(kinds, [EventKind::SlidingStart, EventKind::SlidingEnd]);
    // Forward Euler along the surface: first-order accurate, so the exit time is off by about
    // the step.
    let exit = &traj.events[1];
    assert!((exit.t - FILIPPOV_EXIT).abs() < 3e-3, "exit {}", exit.t);
    assert!(exit.x[1].abs() < 1e-6);
    assert!(rel_err(&traj.last.x, &filippov_exact(3.0)) < 1e-2);
}

/// Closed-form landing time of the rod dropped from `y0` at rest: root of
/// `y0 − g t²/2 − A sin ωt` on `[lo, hi]` by bisection to machine precision.
fn landing_time(m: &RodOnFloor, y0: f64, lo: f64, hi: f64) -> f64 {
    let gap = |t: f64| y0 - 0.5 * m.g * t * t - m.floor(t).0;
    let (mut a, mut b) = (lo, hi);
    assert!(gap(a) > 0.0 && gap(b) < 0.0);
    for _ in 0..200 {
        let c = 0.5 * (a + b);
        if gap(c) > 0.0 {
            a = c
        } else {
            b = c
        }
    }
    0.5 * (a + b)
}

#[test]
fn inelastic_impact_rides_the_floor_and_leaves_where_gravity_loses() {
    let m = RodOnFloor {
        g: 9.81,
        a: 0.1,
        omega: 20.0,
    };
    let y0 = 0.25;
    let t_land = landing_time(&m, y0, 0.2, 0.29);
    // Contact ends where sin ωt rises through g/(Aω²) in the next period.
    let ratio = m.g / (m.a * m.omega * m.omega);
    let t_leave = (2.0 * std::f64::consts::PI + ratio.asin()) / m.omega;
    assert!(t_land < t_leave);
    let opts = Options::default()
        .rtol(1e-11)
        .atol(1e-12)
        .output_times((0..=40).map(|k| t_land + (t_leave - t_land) * f64::from(k) / 40.0));
    let t_end = t_leave + 0.05;
    let traj = simulate(&m, Free, 0.0, vector![y0, 0.0], t_end, &opts).unwrap();
    assert_eq!(traj.termination, Termination::Completed);
    let kinds: Vec<_> = traj.events.iter().map(|e| e.kind).collect();
    assert_eq!(
        kinds,
        [
            EventKind::Jump,
            EventKind::SlidingStart,
            EventKind::SlidingEnd
        ],
        "{:#?}",
        traj.events
    );
    let (impact, ride, leave) = (&traj.events[0], &traj.events[1], &traj.events[2]);
    assert!(
        (impact.t - t_land).abs() < 1e-10,
        "impact {} vs {}",
        impact.t,
        t_land
    );
    assert_eq!(ride.t, impact.t);
    assert_eq!(ride.surface, 0);
    assert!(
        (leave.t - t_leave).abs() < 1e-9,
        "leave {} vs {}",
        leave.t,
        t_leave
    );
    // While riding, the rod moves with the floor.
    for s in traj.outputs.iter().skip(1) {
        let (yf, vf, _) = m.floor(s.t);
        assert!((s.x[0] - yf).abs() < 1e-9, "t {} gap {}", s.t, s.x[0] - yf);
        assert!((s.x[1] - vf).abs() < 1e-9, "t {} rel {}", s.t, s.x[1] - vf);
    }
    // After leaving: free flight from the floor's state at t_leave.
    let (yl, vl, _) = m.floor(t_leave);
    let dt = t_end - t_leave;
    let exact = vector![yl + vl * dt - 0.5 * m.g * dt * dt, vl - m.g * dt];
    assert!(
        rel_err(&traj.last.x, &exact) < 1e-8,
        "{:?} vs {:?}",
        traj.last.x,
        exact
    );
}

#[test]
fn seed_algorithm_follows_a_constrained_motion_after_an_impact() {
    // The rod on the oscillating floor with the seed's Algorithm 1 at ΔT = 1e-4: flow-then-reset
    // steps along the floor, first order, leaving within a few steps of the exact time.
    let m = RodOnFloor {
        g: 9.81,
        a: 0.1,
        omega: 20.0,
    };
    let step = 1e-4;
    let opts = Options::seed_algorithm(step, 20);
    let traj = simulate(&m, Free, 0.0, vector![0.25, 0.0], 0.4, &opts).unwrap();
    let ratio = m.g / (m.a * m.omega * m.omega);
    let t_leave = (2.0 * std::f64::consts::PI + ratio.asin()) / m.omega;
    let leave = traj
        .events_of(EventKind::SlidingEnd)
        .next()
        .expect("the rod leaves the floor");
    assert!(
        (leave.t - t_leave).abs() < 5.0 * step,
        "{} vs {t_leave}",
        leave.t
    );
    // While riding, the rod is on the floor (the reset restores the velocity; Euler drifts the
    // position by O(ΔT) at most).
    let (yf, vf, _) = m.floor(leave.t);
    assert!((leave.x[1] - vf).abs() < 1e-2 && (leave.x[0] - yf).abs() < 1e-3);
}

#[test]
fn an_empty_time_span_returns_the_initial_point() {
    let traj = simulate(
        &Filippov2d,
        Side::Pos,
        2.0,
        vector![0.0, 1.0],
        2.0,
        &Options::default().output_times(vec![2.0]),
    )
    .unwrap();
    assert_eq!(traj.last.t, 2.0);
    assert_eq!(traj.last.x, vector![0.0, 1.0]);
    assert_eq!(traj.outputs.len(), 1);
    assert_eq!(traj.stats.steps_accepted, 0);
}

/// A relay `x₀' = −sign(x₀) + 1/2` (mode: the sign of `x₀`) beside a sawtooth `x₁' = 1` whose
/// guard `x₁ = 1` resets it to −1.
struct RelayBesideSawtooth;

impl hybrid::Model<2, 2> for RelayBesideSawtooth {
    type Mode = bool;
    fn field(&self, positive: bool, _t: f64, _x: &hybrid::State<2>) -> hybrid::State<2> {
        vector![if positive { -0.5 } else { 1.5 }, 1.0]
    }
    fn surface(&self, i: usize, _t: f64, x: &hybrid::State<2>) -> f64 {
        if i == 0 {
            x[0]
        } else {
            x[1] - 1.0
        }
    }
    fn watch(&self, _m: bool, i: usize) -> hybrid::Watch {
        if i == 0 {
            hybrid::Watch::Either
        } else {
            hybrid::Watch::Rising
        }
    }
    fn transition(
        &self,
        positive: bool,
        i: usize,
        d: hybrid::Direction,
        _t: f64,
        x: &hybrid::State<2>,
    ) -> hybrid::Transition<bool, 2> {
        if i == 0 {
            hybrid::Transition::Switch(d == hybrid::Direction::Rising)
        } else {
            hybrid::Transition::Jump {
                mode: positive,
                state: vector![x[0], -1.0],
            }
        }
    }
}

#[test]
fn a_jump_elsewhere_keeps_the_sliding_going() {
    // x₀ reaches 0 at t = 0.5 and slides; x₁ jumps at t = 2, 4, 6.
    let traj = simulate(
        &RelayBesideSawtooth,
        true,
        0.0,
        vector![0.25, -1.0],
        7.0,
        &Options::default(),
    )
    .unwrap();
    let log: Vec<_> = traj.events.iter().map(|e| (e.kind, e.t)).collect();
    assert_eq!(traj.events.len(), 4, "{log:?}");
    assert_eq!(traj.events[0].kind, EventKind::SlidingStart);
    for (e, t) in traj.events[1..].iter().zip([2.0, 4.0, 6.0]) {
        assert_eq!(e.kind, EventKind::Jump);
        assert!((e.t - t).abs() < 1e-9, "{log:?}");
        assert_eq!(e.before, e.after);
        assert!(matches!(e.after, Motion::Filippov(s) if s.surface == 0));
    }
    assert_eq!(traj.last.x[0], 0.0);
    assert!(traj.last.x[1].abs() < 1e-9, "{}", traj.last.x);
}
