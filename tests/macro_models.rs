//! The engine's hand-written test models (tests/common) rewritten with `hybrid::model!` (the
//! bouncing ball is the one of `examples/models`): the trajectories must be bit-identical — the
//! macro adds nothing and loses nothing.

mod common;
#[path = "../examples/models/mod.rs"]
mod models;

use common::*;
use hybrid::nalgebra::vector;
use hybrid::{simulate, Model, Options, State, Trajectory};
use models::ball::{Ball as BallM, BallMode as BallMMode};
use std::fmt::Debug;

hybrid::model! {
    /// `x' = ±1` towards the surface `x = 0`.
    model AttractingM {
        state x;
        surface s = x;
        mode Neg where s < 0 { d(x) = 1.0; }
        mode Pos where s > 0 { d(x) = -1.0; }
    }
}

hybrid::model! {
    /// The 2-D Filippov system of `common::Filippov2d`.
    model Filippov2dM {
        state x1, x2;
        surface s = x2;
        mode Neg where s < 0 {
            d(x1) = 2.0;
            d(x2) = 1.0 - x1;
        }
        mode Pos where s > 0 {
            d(x1) = 0.0;
            d(x2) = -1.0;
        }
    }
}

hybrid::model! {
    /// The harmonic oscillator split by the plane `x = 0`.
    model OscillatorM {
        state x, v;
        surface plane = x;
        mode Neg where plane < 0 { d(x) = v; d(v) = -x; }
        mode Pos where plane > 0 { d(x) = v; d(v) = -x; }
    }
}

hybrid::model! {
    /// The rod on an oscillating floor of `common::RodOnFloor`.
    model RodM {
        param g: f64 = 9.81;
        param a: f64 = 0.1;
        param omega: f64 = 20.0;
        state y, v;
        surface gap = y - a * (omega * t).sin_cos().0;
        mode Free {
            d(y) = v;
            d(v) = -g;
            on gap falling => Free { v = a * omega * (omega * t).sin_cos().1; }
        }
    }
}

/// Asserts two trajectories are identical to the bit: every step, output and event (time,
/// state, motion by name), the statistics and the termination.
fn assert_identical<A, B, const N: usize>(a: &Trajectory<A, N>, b: &Trajectory<B, N>)
where
    A: Copy + Debug,
    B: Copy + Debug,
{
    let key = |t: f64, x: &State<N>, m: String| (t.to_bits(), x.map(f64::to_bits), m);
    assert_eq!(a.steps.len(), b.steps.len());
    for (sa, sb) in a.steps.iter().zip(&b.steps) {
        assert_eq!(
            key(sa.t, &sa.x, sa.motion.to_string()),
            key(sb.t, &sb.x, sb.motion.to_string())
        );
    }
    assert_eq!(a.events.len(), b.events.len());
    for (ea, eb) in a.events.iter().zip(&b.events) {
        assert_eq!(ea.kind, eb.kind);
        assert_eq!(
            key(ea.t, &ea.x, ea.after.to_string()),
            key(eb.t, &eb.x, eb.after.to_string())
        );
    }
    assert_eq!(a.stats, b.stats);
    assert_eq!(
        format!("{:?}", a.termination),
        format!("{:?}", b.termination)
    );
    assert!(!a.steps.is_empty());
}

fn run<M: Model<N, S>, const N: usize, const S: usize>(
    m: &M,
    mode: M::Mode,
    x0: State<N>,
    t_end: f64,
) -> Trajectory<M::Mode, N> {
    simulate(m, mode, 0.0, x0, t_end, &Options::default()).unwrap()
}

#[test]
fn attracting_surface_is_bit_identical() {
    let a = run(&Attracting, Side::Neg, vector![-1.0], 5.0);
    let b = run(
        &AttractingM,
        AttractingMMode::Neg,
        AttractingM::state(-1.0),
        5.0,
    );
    assert_identical(&a, &b);
}

#[test]
fn filippov_2d_is_bit_identical() {
    let a = run(&Filippov2d, Side::Pos, vector![0.0, 1.0], 3.0);
    let b = run(
        &Filippov2dM,
        Filippov2dMMode::Pos,
        Filippov2dM::state(0.0, 1.0),
        3.0,
    );
    assert_identical(&a, &b);
    assert_eq!(a.events.len(), 2);
}

#[test]
fn oscillator_is_bit_identical() {
    let a = run(&Oscillator, Side::Pos, vector![1.0, 0.0], 20.0);
    let m = OscillatorM;
    let x0 = OscillatorM::state(1.0, 0.0);
    assert_eq!(m.mode_at(0.0, &x0), Some(OscillatorMMode::Pos));
    let b = run(&m, OscillatorMMode::Pos, x0, 20.0);
    assert_identical(&a, &b);
}

#[test]
fn bouncing_ball_is_bit_identical_through_zeno() {
    let hand = BouncingBall {
        g: 9.81,
        e: 0.8,
        rest: true,
    };
    let a = run(&hand, Ball::Flight, vector![1.0, 0.0], 10.0);
    let b = run(
        &BallM::default(),
        BallMMode::Flight,
        BallM::state(1.0, 0.0),
        10.0,
    );
    assert_identical(&a, &b);
    assert_eq!(b.last.motion, hybrid::Motion::Mode(BallMMode::Rest));
}

#[test]
fn rod_on_floor_is_bit_identical_through_constrained_sliding() {
    let hand = RodOnFloor {
        g: 9.81,
        a: 0.1,
        omega: 20.0,
    };
    let a = run(&hand, Free, vector![0.25, 0.0], 0.4);
    let b = run(
        &RodM::default(),
        RodMMode::Free,
        RodM::state(0.25, 0.0),
        0.4,
    );
    assert_identical(&a, &b);
    assert_eq!(a.events.len(), 3);
}

#[test]
fn generated_items_are_usable() {
    assert_eq!(BallM::STATE_NAMES, ["height", "velocity"]);
    assert_eq!(BallM::SURFACE_NAMES, ["floor"]);
    assert_eq!((BallM::HEIGHT, BallM::VELOCITY, BallM::FLOOR), (0, 1, 0));
    assert_eq!(BallM::MODES, [BallMMode::Flight, BallMMode::Rest]);
    assert_eq!(BallMMode::Rest.to_string(), "Rest");
    let m = BallM::default().with_g(1.62).with_e(0.5);
    assert_eq!((m.g, m.e), (1.62, 0.5));
    assert_eq!(
        BallM {
            e: 0.1,
            ..BallM::default()
        }
        .g,
        9.81
    );
    let bad = BallM::default().with_g(f64::INFINITY);
    let err = simulate(
        &bad,
        BallMMode::Flight,
        0.0,
        BallM::state(1.0, 0.0),
        1.0,
        &Options::default(),
    )
    .unwrap_err();
    assert!(matches!(
        err,
        hybrid::Error::NonFiniteParameter { name: "g", .. }
    ));
}
