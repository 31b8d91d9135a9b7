//! Event location: transversal crossings, jumps, Zeno, direction filters, double crossings,
//! simultaneous events, and convergence of the integrators.

use hybrid_models::hand_written as common;

use common::*;
use hybrid::nalgebra::vector;
use hybrid::{
    simulate, Direction, EventKind, Method, Model, Motion, Options, RootFinder, State, Termination,
    Transition, Watch,
};
use std::f64::consts::PI;

#[test]
fn oscillator_crossings_are_located_to_1e10() {
    for root_finder in [RootFinder::Illinois, RootFinder::Bisection] {
        let opts = Options::default()
            .rtol(1e-12)
            .atol(1e-12)
            .root_finder(root_finder);
        let traj = simulate(&Oscillator, Side::Pos, 0.0, vector![1.0, 0.0], 20.0, &opts).unwrap();
        let times: Vec<f64> = traj.events.iter().map(|e| e.t).collect();
        // π/2 + kπ < 20: k = 0..=5.
        assert_eq!(times.len(), 6, "{times:?}");
        for (k, (t, e)) in times.iter().zip(&traj.events).enumerate() {
            let exact = PI / 2.0 + PI * k as f64;
            assert!((t - exact).abs() < 1e-10, "crossing {k}: {t} vs {exact}");
            assert_eq!(e.kind, EventKind::Crossing);
            assert!(e.x[0].abs() < 1e-10);
            let expected = if k % 2 == 0 { Side::Neg } else { Side::Pos };
            assert_eq!(e.after, Motion::Mode(expected));
        }
    }
}

#[test]
fn rk4_and_euler_locate_crossings_at_their_order() {
    // RK4 with cubic Hermite dense output on the oscillator: crossing-time error ~h⁴.
    let rk4 = |step: f64| {
        let opts = Options::default().method(Method::Rk4 { step });
        let traj = simulate(&Oscillator, Side::Pos, 0.0, vector![1.0, 0.0], 5.0, &opts).unwrap();
        assert_eq!(traj.events.len(), 2);
        (traj.events[1].t - 1.5 * PI).abs()
    };
    let (coarse, fine) = (rk4(0.1), rk4(0.05));
    assert!(coarse < 1e-5, "{coarse}");
    let order = (coarse / fine).log2();
    assert!(order > 3.5 && order < 5.0, "RK4 order {order}");
    // Forward Euler on x' = 1 − t: x = t − t²/2 + h t/2 on the grid, so the crossing of
    // x = 0.45 at 1 − √0.1 is off by ≈ h (first order).
    let euler = |step: f64| {
        let opts = Options::default().method(Method::Euler { step });
        let traj = simulate(
            &Dip {
                c: 0.45,
                watch: Watch::Rising,
            },
            Only,
            0.0,
            vector![0.0],
            1.0,
            &opts,
        )
        .unwrap();
        (traj.events[0].t - (1.0 - 0.1f64.sqrt())).abs()
    };
    let (coarse, fine) = (euler(1e-3), euler(1e-4));
    let order = (coarse / fine).log10();
    assert!(
        order > 0.9 && order < 1.1,
        "Euler order {order} ({coarse}, {fine})"
    );
}

/// Exact bounce times and apex heights of a ball dropped from `x0` at rest.
fn ball_schedule(g: f64, e: f64, x0: f64, n: usize) -> Vec<(f64, f64)> {
    let t1 = (2.0 * x0 / g).sqrt();
    let v1 = g * t1;
    let mut t = t1;
    let mut out = Vec::new();
    for k in 0..n {
        let v = v1 * e.powi(k as i32 + 1); // speed after bounce k+1
        out.push((t, v * v / (2.0 * g)));
        t += 2.0 * v / g;
    }
    out
}

#[test]
fn bouncing_ball_bounces_and_apexes_match_closed_form_and_comes_to_rest() {
    let (g, e) = (9.81, 0.8);
    let ball = BouncingBall { g, e, rest: false };
    let opts = Options::default();
    let traj = simulate(&ball, Ball::Flight, 0.0, vector![1.0, 0.0], 10.0, &opts).unwrap();
    let jumps: Vec<_> = traj.events_of(EventKind::Jump).collect();
    let exact = ball_schedule(g, e, 1.0, jumps.len());
    for (k, (ev, (t, apex))) in jumps.iter().zip(&exact).enumerate().take(30) {
        assert!((ev.t - t).abs() < 1e-9, "bounce {k}: {} vs {t}", ev.t);
        // Apex from the post-bounce velocity: v²/2g.
        let apex_sim = ev.x[1] * ev.x[1] / (2.0 * g);
        assert!(
            (apex_sim - apex).abs() < 1e-9,
            "apex {k}: {apex_sim} vs {apex}"
        );
    }
    // Zeno time: t₁ (1 + 2e/(1 − e)), t₁ = √(2x₀/g).
    let t1 = (2.0 / g).sqrt();
    let tz = t1 * (1.0 + 2.0 * e / (1.0 - e));
    // Without a `zeno` clause the impacts accumulate into contact: resting on the floor from
    // the accumulation point on.
    assert_eq!(traj.termination, Termination::Completed);
    let zeno = traj.events_of(EventKind::Zeno).next().unwrap();
    assert!((zeno.t - tz).abs() < 1e-10, "zeno {} vs {tz}", zeno.t);
    assert!(matches!(zeno.after, hybrid::Motion::Constrained(_)));
    assert!(traj.last.x.amax() < 1e-12, "{}", traj.last.x);
    // The sampled apex heights (accepted steps) never exceed the energy bound.
    for s in &traj.steps {
        let energy = 0.5 * s.x[1] * s.x[1] + g * s.x[0];
        assert!(
            energy <= g * 1.0 * (1.0 + 1e-9),
            "energy {energy} at {}",
            s.t
        );
    }
}

#[test]
fn bouncing_ball_continues_at_rest_past_the_zeno_point() {
    let (g, e) = (9.81, 0.5);
    let ball = BouncingBall { g, e, rest: true };
    let traj = simulate(
        &ball,
        Ball::Flight,
        0.0,
        vector![1.0, 0.0],
        5.0,
        &Options::default(),
    )
    .unwrap();
    assert_eq!(traj.termination, Termination::Completed);
    let t1 = (2.0 / g).sqrt();
    let tz = t1 * (1.0 + 2.0 * e / (1.0 - e));
    let zeno = traj
        .events_of(EventKind::Zeno)
        .next()
        .expect("a Zeno event");
    assert!((zeno.t - tz).abs() < 1e-8, "{} vs {tz}", zeno.t);
    assert_eq!(zeno.after, Motion::Mode(Ball::Rest));
    assert_eq!(traj.last.x, vector![0.0, 0.0]);
    assert_eq!(traj.last.t, 5.0);
}

#[test]
fn elastic_ball_conserves_energy_and_keeps_period() {
    let ball = BouncingBall {
        g: 9.81,
        e: 1.0,
        rest: false,
    };
    let opts = Options::default().rtol(1e-12).atol(1e-12);
    let traj = simulate(&ball, Ball::Flight, 0.0, vector![1.0, 0.0], 50.0, &opts).unwrap();
    let t1 = (2.0 / 9.81f64).sqrt();
    let jumps: Vec<_> = traj.events_of(EventKind::Jump).collect();
    assert_eq!(jumps.len(), ((50.0 - t1) / (2.0 * t1)) as usize + 1);
    for (k, ev) in jumps.iter().enumerate() {
        let exact = t1 * (1.0 + 2.0 * k as f64);
        assert!(
            (ev.t - exact).abs() < 1e-9,
            "bounce {k}: {} vs {exact}",
            ev.t
        );
    }
    assert_eq!(traj.termination, Termination::Completed);
}

/// `x' = 1 − t` (so `x = t − t²/2` from 0, peak ½ at `t = 1`) and the surface `h = x − c`,
/// watched in the given directions: with `c = 0.45` it is crossed at `1 ∓ √0.1`. Every method
/// here integrates this polynomial exactly, so the test isolates event detection.
struct Dip {
    c: f64,
    watch: Watch,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Only;

impl Model<1, 1> for Dip {
    type Mode = Only;
    fn field(&self, _m: Only, t: f64, _x: &State<1>) -> State<1> {
        vector![1.0 - t]
    }
    fn surface(&self, _i: usize, _t: f64, x: &State<1>) -> f64 {
        x[0] - self.c
    }
    fn watch(&self, _m: Only, _i: usize) -> Watch {
        self.watch
    }
    fn transition(
        &self,
        _m: Only,
        _i: usize,
        _d: Direction,
        _t: f64,
        x: &State<1>,
    ) -> Transition<Only, 1> {
        // A jump that changes nothing but is logged.
        Transition::Jump {
            mode: Only,
            state: *x,
        }
    }
}

#[test]
fn direction_filters_and_double_crossings_inside_one_step() {
    // One RK4 step of 2 spans both crossings; both ends are below the surface.
    let opts = Options::default().method(Method::Rk4 { step: 2.0 });
    let up = 1.0 - 0.1f64.sqrt();
    let down = 1.0 + 0.1f64.sqrt();
    let run = |watch| {
        simulate(&Dip { c: 0.45, watch }, Only, 0.0, vector![0.0], 2.0, &opts)
            .unwrap()
            .events
            .iter()
            .map(|e| e.t)
            .collect::<Vec<_>>()
    };
    let rising = run(Watch::Rising);
    let falling = run(Watch::Falling);
    let either = run(Watch::Either);
    assert_eq!(rising.len(), 1, "{rising:?}");
    assert_eq!(falling.len(), 1, "{falling:?}");
    assert_eq!(either.len(), 2, "{either:?}");
    assert!((rising[0] - up).abs() < 1e-12, "{rising:?}");
    assert!((falling[0] - down).abs() < 1e-12, "{falling:?}");
    assert!((either[0] - up).abs() < 1e-12 && (either[1] - down).abs() < 1e-12);
    assert!(run(Watch::Ignore).is_empty());
}

/// Two surfaces crossed at the same instant: `h₀ = x − 1`, `h₁ = 1 − x`, with `x' = 1`.
struct Twin;

impl Model<1, 2> for Twin {
    type Mode = Only;
    fn field(&self, _m: Only, _t: f64, _x: &State<1>) -> State<1> {
        vector![1.0]
    }
    fn surface(&self, i: usize, _t: f64, x: &State<1>) -> f64 {
        if i == 0 {
            x[0] - 1.0
        } else {
            1.0 - x[0]
        }
    }
    fn watch(&self, _m: Only, _i: usize) -> Watch {
        Watch::Either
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
            state: *x + vector![0.5],
        }
    }
}

#[test]
fn simultaneous_crossings_fire_lowest_index_first_then_settle() {
    let traj = simulate(&Twin, Only, 0.0, vector![0.0], 2.0, &Options::default()).unwrap();
    // Both surfaces cross at t = 1; surface 0 fires (x jumps to 1.5, past surface 1 too),
    // so surface 1 never fires a second jump: deterministic and no re-trigger.
    assert_eq!(traj.events.len(), 1, "{:?}", traj.events);
    assert_eq!(traj.events[0].surface, 0);
    assert!((traj.events[0].t - 1.0).abs() < 1e-12);
    assert!((traj.last.x[0] - 2.5).abs() < 1e-9);
}

#[test]
fn dormand_prince_error_falls_at_fifth_order() {
    // Fixed steps (h_init = h_max = h, tolerance loose enough that no step is rejected) on the
    // oscillator through six located crossings: halving h divides the final error by about
    // 2⁵ = 32.
    let mut errors = Vec::new();
    for h in [0.2, 0.1, 0.05, 0.025] {
        let opts = Options::default().h_init(h).h_max(h).rtol(0.9).atol(1.0);
        let traj = simulate(&Oscillator, Side::Pos, 0.0, vector![1.0, 0.0], 20.0, &opts).unwrap();
        assert_eq!(traj.stats.steps_rejected, 0);
        assert_eq!(traj.events.len(), 6);
        errors.push(rel_err(&traj.last.x, &vector![20f64.cos(), -20f64.sin()]));
    }
    for w in errors.windows(2) {
        let order = (w[0] / w[1]).log2();
        assert!(
            order > 4.5 && order < 5.5,
            "observed order {order}, errors {errors:?}"
        );
    }
}

#[test]
fn adaptive_error_follows_the_tolerance() {
    // Global error tracks the tolerance: tightening it 100-fold shrinks the error by more than
    // 30 and the error stays within a small multiple of the tolerance.
    let mut last = f64::INFINITY;
    for tol in [1e-5, 1e-7, 1e-9, 1e-11] {
        let opts = Options::default().rtol(tol).atol(tol);
        let traj = simulate(&Oscillator, Side::Pos, 0.0, vector![1.0, 0.0], 10.0, &opts).unwrap();
        let exact = vector![10f64.cos(), -10f64.sin()];
        let err = rel_err(&traj.last.x, &exact);
        assert!(err < 50.0 * tol, "tol {tol}: error {err}");
        assert!(err * 30.0 < last, "tol {tol}: error {err} after {last}");
        last = err;
    }
}

#[test]
fn output_times_sample_the_dense_output_and_csv_round_trips() {
    let opts = Options::default()
        .rtol(1e-10)
        .atol(1e-12)
        .output_times(vec![0.0, 0.5, 1.0, 2.0, 3.0]);
    let traj = simulate(&Oscillator, Side::Pos, 0.0, vector![1.0, 0.0], 3.0, &opts).unwrap();
    assert_eq!(traj.outputs.len(), 5);
    for s in &traj.outputs {
        assert!((s.x[0] - s.t.cos()).abs() < 1e-8, "{s:?}");
    }
    assert_eq!(traj.outputs[3].motion, Motion::Mode(Side::Neg));
    let mut buf = Vec::new();
    traj.write_outputs_csv(&mut buf).unwrap();
    let text = String::from_utf8(buf).unwrap();
    let lines: Vec<_> = text.lines().collect();
    assert_eq!(lines[0], "t,motion,x0,x1");
    assert_eq!(lines.len(), 6);
    assert!(lines[4].starts_with("2e0,Neg,"));
    let mut buf = Vec::new();
    traj.write_events_csv(&mut buf).unwrap();
    let text = String::from_utf8(buf).unwrap();
    assert!(text.starts_with("t,surface,kind,before,after,x0,x1\n"));
    assert_eq!(text.lines().count(), 1 + traj.events.len());
    assert!(text.contains(",0,crossing,Pos,Neg,"));
    let mut buf = Vec::new();
    traj.write_steps_csv(&mut buf).unwrap();
    assert_eq!(
        String::from_utf8(buf).unwrap().lines().count(),
        1 + traj.steps.len()
    );
}
