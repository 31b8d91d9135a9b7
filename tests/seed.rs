//! The seed paper's claims, held on its own examples: chatter-free, accurate against an
//! independent reference, cheaper than fixed-step Euler at equal error, and sliding that ends
//! where the physics says.
//!
//! The references (`hybrid-models/src/`) are computed without the engine: closed forms where they
//! exist, the matrix exponential for the linear phases, bisection on closed forms for event
//! times, and a classic RK4 at a step of 1e-4 for the one nonlinear phase (the evaporator's
//! sliding motion under a rising inflow).

use hybrid_models as models;

use hybrid::{simulate, EventKind, Motion, Options, Termination};
use models::ball::{Ball, BallMode};
use models::cam::{CamEvent, CamFollower, CamFollowerMode, Reference as CamReference};
use models::evaporator::{exit_reference, Evaporator, EvaporatorMode, Reference};
use models::roots::first_fall;

fn tight() -> Options {
    Options::default().rtol(1e-12).atol(1e-12)
}

// ---------------------------------------------------------------------------------------------
// Evaporator

#[test]
fn evaporator_slides_onto_the_closed_form_motion() {
    let m = Evaporator::default();
    let r = Reference::new(&m);
    assert!(
        r.p_slide > m.sliding_threshold(r.t_slide),
        "the open field pushes down"
    );
    let t_end = 60.0;
    let opts = tight().output_times((0..=120).map(|k| f64::from(k) * 0.5));
    let x0 = Evaporator::state(0.0, 0.0);
    let traj = simulate(&m, EvaporatorMode::Closed, 0.0, x0, t_end, &opts).unwrap();
    let kinds: Vec<_> = traj.events.iter().map(|e| e.kind).collect();
    assert_eq!(kinds, [EventKind::Crossing, EventKind::SlidingStart]);
    assert!((traj.events[0].t - r.t_cross).abs() < 1e-9);
    assert!(
        (traj.events[1].t - r.t_slide).abs() < 1e-9,
        "{} vs {}",
        traj.events[1].t,
        r.t_slide
    );
    assert!((traj.events[1].x[1] - r.p_slide).abs() < 1e-9);
    for s in traj.steps.iter().filter(|s| s.t > r.t_slide) {
        // Accepted steps are projected onto the surface.
        assert!(
            (s.x[0] - m.lth).abs() < 1e-15,
            "off the surface by {}",
            s.x[0] - m.lth
        );
    }
    for s in traj.outputs.iter().filter(|s| s.t > r.t_slide) {
        // Dense output between projected steps: within the tolerance.
        assert!(
            (s.x[0] - m.lth).abs() < 1e-10,
            "off the surface by {}",
            s.x[0] - m.lth
        );
        let p = r.sliding_momentum(&m, s.t);
        assert!((s.x[1] - p).abs() < 1e-9, "t {}: p {} vs {p}", s.t, s.x[1]);
    }
    // The rest point on the surface.
    assert!((traj.last.x[1] - m.rest_momentum()).abs() < 1e-9);
}

#[test]
fn evaporator_with_the_overflow_below_the_open_steady_level_settles_open() {
    // Seed Fig. 8: Lth = 0.08 < fin/(1/Rb + 1/Rpipe) = 0.0833. One crossing at the closed-form
    // time, then the open mode's rest point (L, p) = (0.0833, (I/Rpipe) L).
    let m = Evaporator {
        lth: 0.08,
        ..Evaporator::default()
    };
    let traj = simulate(
        &m,
        EvaporatorMode::Closed,
        0.0,
        Evaporator::state(0.0, 0.0),
        400.0,
        &tight(),
    )
    .unwrap();
    assert_eq!(traj.events.len(), 1);
    assert_eq!(traj.events[0].kind, EventKind::Crossing);
    let t_cross = -m.rb * m.c * (1.0 - m.lth / (m.fin * m.rb)).ln();
    assert!((traj.events[0].t - t_cross).abs() < 1e-9);
    let level = m.fin / (1.0 / m.rb + 1.0 / m.rpipe);
    assert!((traj.last.x[0] - level).abs() < 1e-6, "{:?}", traj.last.x);
    assert!((traj.last.x[1] - m.inertia / m.rpipe * level).abs() < 1e-6);
    assert_eq!(traj.last.motion, Motion::Mode(EvaporatorMode::Open));
}

#[test]
fn evaporator_is_chatter_free_while_fixed_step_euler_chatters() {
    let m = Evaporator::default();
    let x0 = Evaporator::state(0.0, 0.0);
    let switches = |opts: &Options, t_end: f64| {
        simulate(&m, EvaporatorMode::Closed, 0.0, x0, t_end, opts)
            .unwrap()
            .stats
            .mode_switches
    };
    let engine = Options::default();
    let euler = Options::naive_euler(0.025); // the seed's Fig. 10 step
                                             // Sliding from t ≈ 14.6: horizons with 10 and 100 time units of sliding.
    let (e1, e2) = (switches(&engine, 24.6), switches(&engine, 114.6));
    let (n1, n2) = (switches(&euler, 24.6), switches(&euler, 114.6));
    assert_eq!((e1, e2), (2, 2));
    assert!(n1 > 100, "Euler switches {n1}");
    assert!(n2 > 8 * n1, "Euler switches {n1} → {n2}");
}

#[test]
fn evaporator_engine_needs_far_fewer_evaluations_than_euler_at_equal_error() {
    let m = Evaporator::default();
    let r = Reference::new(&m);
    let t_end = 30.0;
    let exact_p = r.sliding_momentum(&m, t_end);
    let x0 = Evaporator::state(0.0, 0.0);
    let run = |opts: &Options| {
        let traj = simulate(&m, EvaporatorMode::Closed, 0.0, x0, t_end, opts).unwrap();
        let err = (traj.last.x[0] - m.lth)
            .abs()
            .max((traj.last.x[1] - exact_p).abs());
        (err, traj.stats.field_evaluations)
    };
    let (euler_err, euler_evals) = run(&Options::naive_euler(0.025));
    // A loose engine tolerance already beats the seed's Euler step.
    let loose = Options::default().rtol(1e-3).atol(1e-5);
    let (engine_err, engine_evals) = run(&loose);
    assert!(
        engine_err < euler_err,
        "engine {engine_err} vs Euler {euler_err}"
    );
    assert!(engine_evals < euler_evals);
    // Euler needs a much smaller step to match the engine's error: halve it until it does.
    let mut step = 0.025;
    let (mut err, mut evals) = (euler_err, euler_evals);
    while err > engine_err {
        step /= 2.0;
        (err, evals) = run(&Options::naive_euler(step));
        assert!(step > 1e-6, "Euler does not converge");
    }
    eprintln!(
        "engine: {engine_evals} evaluations, error {engine_err:.2e}; Euler at T = 0.025: \
         {euler_evals}, {euler_err:.2e}; Euler at T = {step:.2e}: {evals}, {err:.2e}"
    );
    // Measured: the engine spends 300 evaluations for an error of 8.9e-6; Euler needs
    // T = 1.95e-4 and 2.9e5 evaluations to match it (2240 at the seed's T = 0.025, error
    // 1.4e-3): about 950 times more. Asserted with margin: 100 times.
    assert!(
        100 * engine_evals < evals,
        "engine {engine_evals} vs Euler {evals}"
    );
}

#[test]
fn evaporator_sliding_ends_where_the_open_field_turns() {
    let m = Evaporator {
        fin_ramp: 0.01,
        t_ramp: 30.0,
        ..Evaporator::default()
    };
    let x0 = Evaporator::state(0.0, 0.0);
    let traj = simulate(&m, EvaporatorMode::Closed, 0.0, x0, 80.0, &tight()).unwrap();
    let kinds: Vec<_> = traj.events.iter().map(|e| e.kind).collect();
    assert_eq!(
        kinds,
        [
            EventKind::Crossing,
            EventKind::SlidingStart,
            EventKind::SlidingEnd
        ]
    );
    let (start, end) = (&traj.events[1], &traj.events[2]);
    let t_exit = exit_reference(&m, start.t, start.x[1]);
    assert!(
        (end.t - t_exit).abs() < 1e-7,
        "exit {} vs reference {t_exit}",
        end.t
    );
    // r → 0: the open mode's normal component vanishes and the motion continues open.
    assert_eq!(end.after, Motion::Mode(EvaporatorMode::Open));
    assert!((end.x[1] - m.sliding_threshold(end.t)).abs() < 1e-8);
    assert!(traj.last.x[0] > m.lth);
}

// ---------------------------------------------------------------------------------------------
// Cam-follower

fn cam_events(traj: &hybrid::Trajectory<CamFollowerMode, 2>) -> Vec<CamEvent> {
    traj.events
        .iter()
        .filter_map(|e| match e.kind {
            EventKind::SlidingEnd => Some(CamEvent::LiftOff(e.t)),
            EventKind::Jump => Some(CamEvent::Bounce(e.t)),
            EventKind::SlidingStart if e.t > 0.0 => Some(CamEvent::Lands(e.t)),
            _ => None,
        })
        .collect()
}

#[test]
fn cam_follower_matches_the_reference_lift_offs_bounces_and_landings() {
    for c in [0.02, 0.01] {
        let m = CamFollower {
            c,
            ..CamFollower::default()
        };
        let t_end = 1.0;
        let reference = CamReference::new(&m, t_end);
        let z_end = reference.state(t_end);
        let reference = reference.events;
        let traj = simulate(
            &m,
            CamFollowerMode::Free,
            0.0,
            CamFollower::state(0.0, 0.0),
            t_end,
            &tight(),
        )
        .unwrap();
        assert_eq!(traj.termination, Termination::Completed);
        assert_eq!(
            traj.events[0].kind,
            EventKind::SlidingStart,
            "starts riding the cam"
        );
        let got = cam_events(&traj);
        // Landings are preceded by an inelastic impact the engine logs as a jump.
        let got: Vec<_> = got
            .iter()
            .enumerate()
            .filter(|(i, e)| {
                !matches!(e, CamEvent::Bounce(t) if matches!(got.get(i + 1), Some(CamEvent::Lands(t2)) if t2 == t))
            })
            .map(|(_, e)| *e)
            .collect();
        assert_eq!(
            got.len(),
            reference.len(),
            "C = {c}:\n{got:?}\n{reference:?}"
        );
        if c == 0.01 {
            // The softer spring: the rod bounces, lands, rides the cam and lifts off again.
            assert!(reference.iter().any(|e| matches!(e, CamEvent::Lands(_))));
        }
        for (g, r) in got.iter().zip(&reference) {
            let (tg, tr) = match (g, r) {
                (CamEvent::LiftOff(a), CamEvent::LiftOff(b))
                | (CamEvent::Bounce(a), CamEvent::Bounce(b))
                | (CamEvent::Lands(a), CamEvent::Lands(b)) => (*a, *b),
                _ => panic!("C = {c}: {g:?} vs {r:?}"),
            };
            assert!((tg - tr).abs() < 1e-8, "C = {c}: {g:?} vs {r:?}");
        }
        let err = (traj.last.x[0] - z_end[0])
            .abs()
            .max((traj.last.x[1] - z_end[1]).abs());
        assert!(err < 1e-7, "C = {c}: final state off by {err}");
    }
}

#[test]
fn cam_follower_rides_the_cam_without_chattering() {
    let m = CamFollower::default();
    let x0 = CamFollower::state(0.0, 0.0);
    // The first contact lasts until the contact force falls, ≈ 0.0988 s.
    let t_lift = first_fall(|s| m.normal_force_on_cam(s), 1e-9, 1.0, 1e-4).unwrap();
    let switches = |opts: &Options, t_end: f64| {
        simulate(&m, CamFollowerMode::Free, 0.0, x0, t_end, opts)
            .unwrap()
            .stats
            .mode_switches
    };
    let engine = tight();
    let euler = Options::naive_euler(1e-3);
    let (short, long) = (0.05 * t_lift, 0.5 * t_lift);
    assert_eq!(switches(&engine, short), 1);
    assert_eq!(switches(&engine, long), 1);
    // Fixed-step Euler re-collides with the cam at about every step while the contact force is
    // large (it stops short of lift-off, where the force is small).
    let (n1, n2) = (switches(&euler, short), switches(&euler, long));
    eprintln!("Euler re-collisions: {n1} → {n2}");
    assert!(n1 >= 4 && n2 >= 8 * n1, "Euler {n1} → {n2}");
    // And while riding, the engine's rod stays on the cam to the tolerance.
    let opts = tight().output_times((1..50).map(|k| t_lift * f64::from(k) / 50.0));
    let traj = simulate(&m, CamFollowerMode::Free, 0.0, x0, t_lift, &opts).unwrap();
    for s in &traj.outputs {
        let (x, v, _) = m.cam(s.t);
        assert!(
            (m.c * s.x[1] - x).abs() < 1e-10 && (s.x[0] - v).abs() < 1e-10,
            "{s:?}"
        );
    }
}

// ---------------------------------------------------------------------------------------------
// Bouncing ball

#[test]
fn ball_reaches_rest_at_the_zeno_time_and_elastic_ball_keeps_its_energy() {
    let x0 = 1.0;
    let ball = Ball::default();
    let traj = simulate(
        &ball,
        BallMode::Flight,
        0.0,
        Ball::state(x0, 0.0),
        5.0,
        &Options::default(),
    )
    .unwrap();
    let zeno = traj
        .events
        .iter()
        .find(|e| e.kind == EventKind::Zeno)
        .unwrap();
    assert!((zeno.t - ball.zeno_time(x0)).abs() < 1e-8);
    assert_eq!(traj.last.motion, Motion::Mode(BallMode::Rest));

    let elastic = Ball {
        e: 1.0,
        ..Ball::default()
    };
    let traj = simulate(
        &elastic,
        BallMode::Flight,
        0.0,
        Ball::state(x0, 0.0),
        20.0,
        &tight(),
    )
    .unwrap();
    let energy = |x: &hybrid::State<2>| 0.5 * x[1] * x[1] + elastic.g * x[0];
    for s in &traj.steps {
        assert!((energy(&s.x) - elastic.g * x0).abs() < 1e-9, "{s:?}");
    }
    // Fixed-step Euler gains energy at every bounce.
    let naive = simulate(
        &elastic,
        BallMode::Flight,
        0.0,
        Ball::state(x0, 0.0),
        20.0,
        &Options::naive_euler(0.01),
    )
    .unwrap();
    assert!(energy(&naive.last.x) > 1.05 * elastic.g * x0);
}
