//! The engine's hand-written test models (`hybrid_models::hand_written`) rewritten with `hybrid::model!` (the
//! bouncing ball is the one of `hybrid-models`): the trajectories must be bit-identical — the
//! macro adds nothing and loses nothing. The one exception by design is the sliding velocity,
//! which the macro computes from the symbolic difference of the fields
//! (`Model::filippov_velocity`) and so rounds differently: there the macro model with the
//! trait's default velocity must be bit-identical, and the macro's own velocity agree to
//! rounding.

use hybrid_models as models;
use hybrid_models::hand_written as common;

use common::*;
use hybrid::nalgebra::vector;
use hybrid::{
    simulate, Direction, FilippovPoint, Model, Options, State, Trajectory, Transition, Watch,
};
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

/// Asserts two trajectories take as many steps, with the same events at times and states equal
/// to `tol` relative (`|a − b| ≤ tol (1 + |a|)`), the same end state to `tol` and the same
/// termination. Step times are not compared: where the local error estimate is itself at
/// rounding level (a sliding motion integrated almost exactly) the controller turns an ulp of
/// difference into a relative difference of 1e-11 in the next step size.
fn assert_close<A, B, const N: usize>(a: &Trajectory<A, N>, b: &Trajectory<B, N>, tol: f64)
where
    A: Copy + Debug,
    B: Copy + Debug,
{
    let close = |p: f64, q: f64| (p - q).abs() <= tol * (1.0 + p.abs());
    let same = |ta: f64, xa: &State<N>, tb: f64, xb: &State<N>| {
        assert!(close(ta, tb), "{ta} vs {tb}");
        for (p, q) in xa.iter().zip(xb.iter()) {
            assert!(close(*p, *q), "{xa} vs {xb} at t = {ta}");
        }
    };
    assert_eq!(a.steps.len(), b.steps.len());
    assert_eq!(a.events.len(), b.events.len());
    for (ea, eb) in a.events.iter().zip(&b.events) {
        assert_eq!(ea.kind, eb.kind);
        assert_eq!(ea.after.to_string(), eb.after.to_string());
        same(ea.t, &ea.x, eb.t, &eb.x);
    }
    same(a.last.t, &a.last.x, b.last.t, &b.last.x);
    assert_eq!(
        format!("{:?}", a.termination),
        format!("{:?}", b.termination)
    );
}

/// A model with the trait's default `filippov_velocity` (from `filippov_point`), everything
/// else delegated.
struct DefaultVelocity<M>(M);

impl<M: Model<N, S>, const N: usize, const S: usize> Model<N, S> for DefaultVelocity<M> {
    type Mode = M::Mode;
    fn field(&self, mode: M::Mode, t: f64, x: &State<N>) -> State<N> {
        self.0.field(mode, t, x)
    }
    fn surface(&self, i: usize, t: f64, x: &State<N>) -> f64 {
        self.0.surface(i, t, x)
    }
    fn surface_rate(&self, i: usize, t: f64, x: &State<N>, f: &State<N>) -> f64 {
        self.0.surface_rate(i, t, x, f)
    }
    fn filippov_point(
        &self,
        i: usize,
        alpha: M::Mode,
        beta: M::Mode,
        t: f64,
        x: &State<N>,
    ) -> FilippovPoint<N> {
        self.0.filippov_point(i, alpha, beta, t, x)
    }
    fn watch(&self, mode: M::Mode, i: usize) -> Watch {
        self.0.watch(mode, i)
    }
    fn transition(
        &self,
        mode: M::Mode,
        i: usize,
        direction: Direction,
        t: f64,
        x: &State<N>,
    ) -> Transition<M::Mode, N> {
        self.0.transition(mode, i, direction, t, x)
    }
    fn at_zeno(
        &self,
        mode: M::Mode,
        i: usize,
        t: f64,
        x: &State<N>,
    ) -> Option<(M::Mode, State<N>)> {
        self.0.at_zeno(mode, i, t, x)
    }
    fn visit_parameters(&self, visit: &mut dyn FnMut(&'static str, f64)) {
        self.0.visit_parameters(visit)
    }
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
    let x0 = Filippov2dM::state(0.0, 1.0);
    let b = run(&DefaultVelocity(Filippov2dM), Filippov2dMMode::Pos, x0, 3.0);
    assert_identical(&a, &b);
    assert_eq!(a.events.len(), 2);
    // The macro's symbolic sliding velocity rounds differently; events and the end state stay
    // within 1e-14 (measured: event times equal, end states 9e-16 apart).
    let c = run(&Filippov2dM, Filippov2dMMode::Pos, x0, 3.0);
    assert_close(&a, &c, 1e-14);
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
    .unwrap_err()
    .error;
    assert!(matches!(
        err,
        hybrid::Error::NonFiniteParameter { name: "g", .. }
    ));
}

hybrid::model! {
    /// `hybrid_models::two_contacts` with the spring forces written once, as model-level
    /// `let`s that every mode shares.
    model TwoContactsShared {
        param k1: f64 = 1.0;
        param k12: f64 = 0.5;
        param k2: f64 = 0.8;
        param f1: f64 = 0.6;
        param f2: f64 = 0.9;
        param vb: f64 = 0.3;
        state x1, v1, x2, v2;
        surface slip1 = v1 - vb;
        surface slip2 = v2 - vb;
        let spring1 = -k1 * x1 + k12 * (x2 - x1);
        let spring2 = -k2 * x2 - k12 * (x2 - x1);
        mode BehindBehind where slip1 < 0, slip2 < 0 {
            d(x1) = v1; d(v1) = spring1 + f1;
            d(x2) = v2; d(v2) = spring2 + f2;
        }
        mode AheadBehind where slip1 > 0, slip2 < 0 {
            d(x1) = v1; d(v1) = spring1 - f1;
            d(x2) = v2; d(v2) = spring2 + f2;
        }
        mode BehindAhead where slip1 < 0, slip2 > 0 {
            d(x1) = v1; d(v1) = spring1 + f1;
            d(x2) = v2; d(v2) = spring2 - f2;
        }
        mode AheadAhead where slip1 > 0, slip2 > 0 {
            d(x1) = v1; d(v1) = spring1 - f1;
            d(x2) = v2; d(v2) = spring2 - f2;
        }
    }
}

/// Model-level `let`s are the modes' own: with the trait's default sliding velocity the model
/// that shares its spring forces runs bit-identically to the one that writes them out in every
/// mode (the same operations in the same order), through both masses sticking at once; with
/// the macro's symbolic velocities it agrees to rounding.
#[test]
fn shared_lets_are_every_modes_own() {
    use models::two_contacts::{TwoContacts, TwoContactsMode};
    let x0 = TwoContacts::state(0.0, 0.0, 0.0, 0.0);
    let a = run(
        &DefaultVelocity(TwoContacts::default()),
        TwoContactsMode::BehindBehind,
        x0,
        3.0,
    );
    let b = run(
        &DefaultVelocity(TwoContactsShared::default()),
        TwoContactsSharedMode::BehindBehind,
        x0,
        3.0,
    );
    assert!(a.events.iter().any(|e| e.after.codimension() == 2));
    assert_identical(&a, &b);
    let c = run(
        &TwoContactsShared::default(),
        TwoContactsSharedMode::BehindBehind,
        x0,
        3.0,
    );
    assert_close(&a, &c, 1e-12);
}

hybrid::model! {
    /// A ball that bounces with restitution `e` while it hits the floor faster than `vmin`,
    /// and comes to rest on the first slower impact. The impact speed is a model-level `let`
    /// that the guards and the reset read.
    model SlowingBall {
        param g: f64 = 9.81;
        param e: f64 = 0.5;
        param vmin: f64 = 1.5;
        state height, velocity;
        surface floor = height;
        let impact = -velocity;
        mode Flight {
            d(height) = velocity;
            d(velocity) = -g;
            on floor falling if impact > vmin => Flight { velocity = e * impact; }
            on floor falling => Rest { height = 0.0; velocity = 0.0; }
        }
        mode Rest {
            d(height) = 0.0;
            d(velocity) = 0.0;
        }
    }
}

/// Dropped from `h₀`, the ball hits at `v₀ = √(2 g h₀)`, `eᵏ v₀` at impact `k`, flying
/// `2 eᵏ v₀ / g` after it. With `v₀ = 4`, `e = ½`, `vmin = 1.5` it bounces at 4 and 2 and
/// comes to rest at the impact at speed 1: the impacts are at `v₀/g = 4/g`, `4/g + 2·2/g`
/// and `8/g + 2·1/g = 10/g`.
#[test]
fn a_shared_let_reaches_the_guards_and_resets() {
    let ball = SlowingBall::default();
    let v0: f64 = 4.0;
    let h0 = v0 * v0 / (2.0 * ball.g);
    let opts = Options::default().rtol(1e-12).atol(1e-12);
    let traj = simulate(
        &ball,
        SlowingBallMode::Flight,
        0.0,
        SlowingBall::state(h0, 0.0),
        2.0,
        &opts,
    )
    .unwrap();
    let jumps: Vec<(f64, String)> = traj
        .events_of(hybrid::EventKind::Jump)
        .map(|e| (e.t, e.after.to_string()))
        .collect();
    assert_eq!(jumps.len(), 3, "{jumps:?}");
    let g = ball.g;
    for ((t, after), (t_exact, mode)) in
        jumps
            .iter()
            .zip([(4.0 / g, "Flight"), (8.0 / g, "Flight"), (10.0 / g, "Rest")])
    {
        assert!((t - t_exact).abs() < 1e-9, "{t} vs {t_exact}");
        assert_eq!(after, mode);
    }
    // The bounce after the first impact leaves at e·v₀ = 2 (the reset read the shared let).
    let first = traj.events_of(hybrid::EventKind::Jump).next().unwrap();
    assert!((first.x[1] - 2.0).abs() < 1e-9, "{}", first.x);
    assert_eq!(traj.last.x, SlowingBall::state(0.0, 0.0));
}

hybrid::model! {
    /// `hybrid_models::two_contacts` as one mode with two independent switches: each
    /// friction force is `−Fᵢ sign(sᵢ)`, so the four sign patterns need no four modes.
    model TwoContactsSigned {
        param k1: f64 = 1.0;
        param k12: f64 = 0.5;
        param k2: f64 = 0.8;
        param f1: f64 = 0.6;
        param f2: f64 = 0.9;
        param vb: f64 = 0.3;
        state x1, v1, x2, v2;
        surface slip1 = v1 - vb;
        surface slip2 = v2 - vb;
        let spring1 = -k1 * x1 + k12 * (x2 - x1);
        let spring2 = -k2 * x2 - k12 * (x2 - x1);
        mode Belt {
            d(x1) = v1; d(v1) = spring1 - f1 * sign(slip1);
            d(x2) = v2; d(v2) = spring2 - f2 * sign(slip2);
        }
    }
}

/// The four modes of `two_contacts` by their sign patterns, as `TwoContactsSigned` shows
/// them.
fn signed_names(text: &str) -> String {
    [
        ("BehindBehind", "Belt[slip1- slip2-]"),
        ("AheadBehind", "Belt[slip1+ slip2-]"),
        ("BehindAhead", "Belt[slip1- slip2+]"),
        ("AheadAhead", "Belt[slip1+ slip2+]"),
    ]
    .iter()
    .fold(text.to_string(), |t, (a, b)| t.replace(a, b))
}

/// Switches are the regions of their sign patterns: the model with `sign(sᵢ)` runs
/// bit-identically to the one that declares the four modes (the same field values: `a − F·(±1)`
/// is `a ∓ F` exactly), through both masses sticking at once, with the same motions by name.
#[test]
fn sign_switches_are_the_regions_of_their_sign_patterns() {
    use models::two_contacts::{TwoContacts, TwoContactsMode};
    let x0 = TwoContacts::state(0.0, 0.0, 0.0, 0.0);
    let a = run(
        &DefaultVelocity(TwoContacts::default()),
        TwoContactsMode::BehindBehind,
        x0,
        3.0,
    );
    let signed = TwoContactsSigned::default();
    let start = signed.start(TwoContactsSignedMode::Belt, 0.0, &x0);
    assert_eq!(format!("{start:?}"), "Belt[slip1- slip2-]");
    let b = run(&DefaultVelocity(signed), start, x0, 3.0);
    assert!(a.events.iter().any(|e| e.after.codimension() == 2));
    assert_eq!(a.steps.len(), b.steps.len());
    for (sa, sb) in a.steps.iter().zip(&b.steps) {
        assert_eq!(
            (sa.t.to_bits(), sa.x.map(f64::to_bits)),
            (sb.t.to_bits(), sb.x.map(f64::to_bits))
        );
        assert_eq!(signed_names(&sa.motion.to_string()), sb.motion.to_string());
    }
    assert_eq!(a.events.len(), b.events.len());
    for (ea, eb) in a.events.iter().zip(&b.events) {
        assert_eq!(
            (ea.kind, ea.surface, ea.t.to_bits()),
            (eb.kind, eb.surface, eb.t.to_bits())
        );
        assert_eq!(ea.x.map(f64::to_bits), eb.x.map(f64::to_bits));
        assert_eq!(signed_names(&ea.after.to_string()), eb.after.to_string());
    }
    assert_eq!(a.stats, b.stats);
}

hybrid::model! {
    /// A relay against a bounded disturbance: `x' = −sign(x) + a sin t`, `|a| < 1`.
    model DisturbedRelay {
        param a: f64 = 0.5;
        state x;
        surface s = x;
        mode Relay {
            d(x) = -sign(s) + a * t.sin();
        }
    }
}

/// From `x = 1` the relay pulls down, `x = 1 − t + a (1 − cos t)`, to `x = 0` at the root
/// `t*` of `1 + a − t − a cos t` (found by bisection here), and holds it there ever after
/// (the disturbance never exceeds the relay), with one sliding start and no other event.
#[test]
fn a_sign_switch_slides_where_the_relay_holds() {
    let m = DisturbedRelay::default();
    let x0 = DisturbedRelay::state(1.0);
    let mode = m.start(DisturbedRelayMode::Relay, 0.0, &x0);
    assert_eq!(format!("{mode:?}"), "Relay[s+]");
    assert_eq!(mode.to_string(), "Relay[s+]");
    assert_eq!(mode.side(DisturbedRelay::S), Some(hybrid::Side::Positive));
    let opts = Options::default().rtol(1e-12).atol(1e-12);
    let traj = simulate(&m, mode, 0.0, x0, 20.0, &opts).unwrap();
    let reach = |t: f64| 1.0 + m.a - t - m.a * t.cos();
    let (mut lo, mut hi) = (0.0, 3.0);
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if reach(mid) > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    assert_eq!(traj.events.len(), 1, "{:?}", traj.events);
    let e = &traj.events[0];
    assert_eq!(e.kind, hybrid::EventKind::SlidingStart);
    assert!((e.t - lo).abs() < 1e-9, "{} vs {lo}", e.t);
    assert_eq!(e.after.to_string(), "sliding(Relay[s+]|Relay[s-] on 0)");
    for s in traj.steps.iter().filter(|s| s.t > lo + 1e-9) {
        assert!(s.x[0].abs() < 1e-12, "{s:?}");
    }
}

hybrid::model! {
    /// Four decoupled relays `xᵢ' = −sign(xᵢ) + cᵢ`.
    model FourRelays {
        state x0, x1, x2, x3;
        surface s0 = x0;
        surface s1 = x1;
        surface s2 = x2;
        surface s3 = x3;
        mode Relays {
            d(x0) = -sign(s0) + 0.1;
            d(x1) = -sign(s1) - 0.2;
            d(x2) = -sign(s2) + 0.3;
            d(x3) = -sign(s3) - 0.4;
        }
    }
}

/// The relays reach their surfaces at `xᵢ(0)/(1 − cᵢ)` (from above) and hold them, the
/// first alone by Filippov's combination, then two, three and four with the equivalent
/// control (`uᵢ = cᵢ`), one sliding start each at its closed-form time and the state on all four
/// surfaces to the end.
#[test]
fn four_sign_switches_hold_at_once() {
    let m = FourRelays;
    let x0 = FourRelays::state(1.0, 1.0, 1.0, 1.0);
    let mode = m.start(FourRelaysMode::Relays, 0.0, &x0);
    let traj = simulate(&m, mode, 0.0, x0, 5.0, &Options::default()).unwrap();
    let reached = [1.0 / 0.9, 1.0 / 1.2, 1.0 / 0.7, 1.0 / 1.4];
    let starts: Vec<(f64, usize)> = traj
        .events_of(hybrid::EventKind::SlidingStart)
        .map(|e| (e.t, e.surface))
        .collect();
    assert_eq!(starts.len(), 4, "{:?}", traj.events);
    assert_eq!(traj.events.len(), 4, "{:?}", traj.events);
    for (t, s) in &starts {
        assert!((t - reached[*s]).abs() < 1e-8, "{t} vs {}", reached[*s]);
    }
    let last = reached.iter().copied().fold(0.0, f64::max);
    assert_eq!(traj.last.motion.codimension(), 4, "{}", traj.last.motion);
    assert_eq!(
        traj.last.motion.to_string(),
        "sliding(Relays[s0+ s1+ s2+ s3+] on 0&1&2&3)"
    );
    for s in traj.steps.iter().filter(|s| s.t > last + 1e-9) {
        assert!(s.x.amax() < 1e-12, "{s:?}");
    }
    let mut expected = reached.to_vec();
    expected.sort_by(f64::total_cmp);
    // The seed's algorithm slides on one surface at a time: sliding on x₃ = 0 (from 1/1.4),
    // the second relay to hold (x₁ at 1/1.2) ends its run, within its two steps, naming both.
    let step = 1e-3;
    let seed = simulate(&m, mode, 0.0, x0, 5.0, &Options::seed_algorithm(step, 20)).unwrap_err();
    match &seed.error {
        hybrid::Error::IntersectionSliding { surfaces, at, .. } => {
            let indices: Vec<usize> = surfaces.iter().map(|s| s.index).collect();
            assert_eq!(indices, [1, 3], "{}", seed.error);
            assert!(
                at.t >= expected[1] && at.t <= expected[1] + 2.0 * step,
                "{at}"
            );
        }
        e => panic!("{e}"),
    }
}

hybrid::model! {
    /// A block pushed towards a wall at `x = 2` (`v' = 1 − fs sign(v − vb)`), with a region
    /// surface at `x = 0` between two modes and a jump whose guard reads the switch: every
    /// generated path of a model with switches (region switch, jump, impact, `zeno`).
    model Shelf {
        param fs: f64 = 0.5;
        param vb: f64 = 0.2;
        state x, v;
        surface slip = v - vb;
        surface half = x;
        surface wall = x - 2.0;
        mode Near where half < 0 {
            d(x) = v;
            d(v) = 1.0 - fs * sign(slip);
        }
        mode Far where half > 0 {
            d(x) = v;
            d(v) = 1.0 - fs * sign(slip);
            on wall rising if sign(slip) > 0.0 => Far { v = -0.5 * v; } impact { v = 1.0; }
            zeno wall => Far { v = 0.0; }
        }
    }
}

/// From rest at `x = −1` the belt drags the block at `v' = 1.5` up to `v = vb` (`t₁ = vb/1.5`),
/// past which its friction turns (`v' = 0.5`, a crossing of the switch); it crosses `x = 0`
/// into `Far` (the switch's side carried over) and hits the wall faster than the belt, so the
/// guard's `sign(slip) > 0` holds and it bounces at half its speed, the switch's side taken
/// from the state after the jump.
#[test]
fn switches_carry_through_region_crossings_and_jumps() {
    let m = Shelf::default();
    let x0 = Shelf::state(-1.0, 0.0);
    let mode = m.start(ShelfMode::Near, 0.0, &x0);
    let t1 = m.vb / 1.5;
    let x1 = -1.0 + 0.75 * t1 * t1;
    // x = x₁ + vb τ + τ²/4 after t₁.
    let tau = |x: f64| (-m.vb + (m.vb * m.vb + (x - x1)).sqrt()) / 0.5;
    let (th, tw) = (t1 + tau(0.0), t1 + tau(2.0));
    let vw = m.vb + 0.5 * tau(2.0);
    let opts = Options::default().rtol(1e-12).atol(1e-12);
    let traj = simulate(&m, mode, 0.0, x0, tw + 0.5, &opts).unwrap();
    let events: Vec<(hybrid::EventKind, usize, f64, String)> = traj
        .events
        .iter()
        .map(|e| (e.kind, e.surface, e.t, e.after.to_string()))
        .collect();
    assert_eq!(events.len(), 3, "{events:?}");
    let expected = [
        (hybrid::EventKind::Crossing, Shelf::SLIP, t1, "Near[slip+]"),
        (hybrid::EventKind::Crossing, Shelf::HALF, th, "Far[slip+]"),
        (hybrid::EventKind::Jump, Shelf::WALL, tw, "Far[slip-]"),
    ];
    for ((kind, surface, t, after), (k, s, t_exact, a)) in events.iter().zip(expected) {
        assert_eq!((*kind, *surface, after.as_str()), (k, s, a));
        assert!((t - t_exact).abs() < 1e-9, "{t} vs {t_exact}");
    }
    assert!(
        (traj.events[2].x[1] + 0.5 * vw).abs() < 1e-9,
        "{}",
        traj.events[2].x
    );
}

hybrid::model! {
    /// A block on a belt that speeds up (`slip = v − t`), thrown back by a wall at `x = 1`
    /// whose reset binds a `let t` of its own.
    model Speeding {
        state x, v;
        surface slip = v - t;
        surface wall = x - 1.0;
        mode Belt {
            d(x) = v;
            d(v) = -0.1 * sign(slip);
            on wall rising => Belt { let t = -100.0; v = -v + 0.0 * t; }
        }
    }
}

/// From `x = 0` at `v = 2` (ahead of the belt, `v' = −0.1`) the block reaches the wall at
/// `t_w`, where `x = 2t − t²/20 = 1`; the reset sends it back at `−v`, behind the belt, so the
/// switch is on its negative side after the jump: taken at the jump's time, not at the `t`
/// the reset binds for itself (at `t = −100` the slip `v − t` would be positive).
#[test]
fn the_sides_after_a_jump_are_taken_at_the_jump_time() {
    let m = Speeding;
    let x0 = Speeding::state(0.0, 2.0);
    let mode = m.start(SpeedingMode::Belt, 0.0, &x0);
    assert_eq!(format!("{mode:?}"), "Belt[slip+]");
    let tw = 20.0 - (400.0f64 - 20.0).sqrt();
    let traj = simulate(&m, mode, 0.0, x0, tw + 0.1, &Options::default()).unwrap();
    let jump = traj.events_of(hybrid::EventKind::Jump).next().unwrap();
    assert!((jump.t - tw).abs() < 1e-9, "{} vs {tw}", jump.t);
    assert_eq!(jump.after.to_string(), "Belt[slip-]");
}
