//! Contact after impacts, for any restitution (issue 12): a ball lying on a floor, a mass
//! riding a platform and lifting off, impacts accumulating into contact on an offset floor, and
//! followers on a cam that never pass through it. Every reference is a closed form.
//!
//! The contact motion is `f + μ d` on `{h = 0, dh/dt = 0}` (`d` the impact direction, `μ` the
//! multiplier that keeps `d²h/dt² = 0`): for a body on a guard `y = c(t)` under gravity it is
//! `v = c'(t)`, whatever the restitution of the impact law `v⁺ = c' − e (v⁻ − c')`, and it ends
//! where the free acceleration `−g` stops pressing into the guard, `c''(t) = −g`.

use hybrid_models as models;

use hybrid::{simulate, EventKind, Motion, Options, State, Termination};
use models::rider::{Rider, RiderMode};
use proptest::prelude::*;

hybrid::model! {
    /// A ball over a floor at height `floor_at`, Newton's impact law with restitution `e`.
    model Ball {
        param g: f64 = 9.81;
        param e: f64 = 0.5;
        param floor_at: f64 = 0.0;
        state y, v;
        surface floor = y - floor_at;
        mode Flight {
            d(y) = v;
            d(v) = -g;
            on floor falling => Flight { v = -e * v; }
        }
    }
}

hybrid::model! {
    /// A follower under gravity over a cam `a (1 − cos ωt)`, restitution `e`.
    model Follower {
        param g: f64 = 9.81;
        param e: f64 = 0.5;
        param a: f64 = 0.1;
        param w: f64 = 10.0;
        state y, v;
        surface gap = y - a * (1.0 - (w * t).cos());
        mode Free {
            d(y) = v;
            d(v) = -g;
            on gap falling => Free {
                v = a * w * (w * t).sin() - e * (v - a * w * (w * t).sin());
            }
        }
    }
}

hybrid::model! {
    /// The platform rider with a log: each impact also records the approach speed in `s`,
    /// so the reset's change per unit change of `v` moves `s` too. The declared impact
    /// direction says the law acts along `v` alone.
    model Logger {
        param g: f64 = 9.81;
        param e: f64 = 0.5;
        param a: f64 = 0.5;
        param w: f64 = 6.0;
        state y, v, s;
        surface gap = y - a * (w * t).sin();
        mode Free {
            d(y) = v;
            d(v) = -g;
            d(s) = 0.0;
            on gap falling => Free {
                v = a * w * (w * t).cos() - e * (v - a * w * (w * t).cos());
                s = v;
            } impact { let unit = 1.0; v = unit; }
        }
    }
}

hybrid::model! {
    /// The platform rider whose impact law holds only while the mass approaches (a guard the
    /// contact's stage states fail by rounding): the declared direction needs no reset there.
    model Approaching {
        param g: f64 = 9.81;
        param e: f64 = 0.5;
        param a: f64 = 0.5;
        param w: f64 = 6.0;
        state y, v;
        surface gap = y - a * (w * t).sin();
        mode Free {
            d(y) = v;
            d(v) = -g;
            on gap falling if v <= a * w * (w * t).cos() => Free {
                v = a * w * (w * t).cos() - e * (v - a * w * (w * t).cos());
            } impact { v = 1.0; }
        }
    }
}

fn tight() -> Options {
    Options::default().rtol(1e-10).atol(1e-12)
}

/// At rest on the floor in the flight mode, without a `zeno` clause: the free fall presses
/// into the floor at once and the reset (`v = −e·0`) changes nothing, so the ball lies there.
/// Before, the entry asked the reset to undo half the departure, which is `e` itself: from
/// `e ≥ 0.5` the ball fell through the floor (`y(1) = −4.9`, `Completed`), and for `e > 0` the
/// flow-then-reset limit gave `v' = e g` instead of 0 (`v(1) = −0.55` at `e = 0.3`).
#[test]
fn a_ball_lying_on_a_floor_stays_at_rest_for_every_restitution() {
    for e in [0.0, 0.3, 0.5, 0.6, 0.8, 0.95] {
        let ball = Ball {
            e,
            ..Ball::default()
        };
        let traj = simulate(
            &ball,
            BallMode::Flight,
            0.0,
            State::<2>::new(0.0, 0.0),
            1.0,
            &Options::default(),
        )
        .unwrap();
        assert_eq!(traj.termination, Termination::Completed);
        assert_eq!(traj.events.len(), 1, "e = {e}: {:?}", traj.events);
        assert!(matches!(traj.last.motion, Motion::Constrained(_)));
        for s in traj.steps.iter().chain([&traj.last]) {
            assert!(s.x.amax() <= 1e-12, "e = {e}: {s:?}");
        }
    }
}

/// A mass riding a platform `c(t) = off + a sin ωt` (`g < a ω²`), started on it with its
/// velocity: it rides with `v = c'(t)` and lifts off where the platform's deceleration
/// exceeds gravity, `c'' = −g`: `t = asin(g/(a ω²))/ω`. For every restitution, and with the
/// whole geometry offset by up to `10⁴` (before, lift-off came `0.05` late there: the second
/// difference of `h` had a step proportional to `‖x‖`).
#[test]
fn a_mass_riding_a_platform_lifts_off_on_time_at_any_offset() {
    for off in [0.0, 10.0, 100.0, 1e4] {
        for e in [0.0, 0.3, 0.5, 0.8] {
            let r = Rider {
                e,
                off,
                ..Rider::default()
            };
            let lift = (r.g / (r.a * r.w * r.w)).asin() / r.w;
            let x0 = State::<2>::new(off, r.a * r.w);
            let traj = simulate(&r, RiderMode::Free, 0.0, x0, 1.0, &tight()).unwrap();
            let end = traj
                .events
                .iter()
                .find(|ev| ev.kind == EventKind::SlidingEnd)
                .unwrap();
            assert!(
                (end.t - lift).abs() < 1e-11,
                "off {off}, e {e}: lift-off {} vs {lift}",
                end.t
            );
            for s in traj.steps.iter().filter(|s| s.t < lift) {
                assert!(matches!(s.motion, Motion::Constrained(_)));
                let (c, dc) = (r.a * (r.w * s.t).sin(), r.a * r.w * (r.w * s.t).cos());
                let scale = 1.0 + off;
                assert!(
                    (s.x[0] - off - c).abs() <= 1e-13 * scale && (s.x[1] - dc).abs() <= 1e-10,
                    "off {off}, e {e}: {s:?}"
                );
            }
        }
    }
}

/// The platform rider written by hand with its exact rate `dh/dt = v − a ω cos ωt` and the
/// trait's default `rate_derivative` (none): the engine's Richardson difference of the rate,
/// whose time step is capped at `ε^{1/4}` whatever the offset, decides the contact and its
/// lift-off. Measured: lift-off within 7e-14 of the closed form and `v = c'` exactly at
/// offsets 0 … 1e4.
struct HandRider {
    e: f64,
    off: f64,
}

impl HandRider {
    const G: f64 = 9.81;
    const A: f64 = 0.5;
    const W: f64 = 6.0;
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Riding;

impl hybrid::Model<2, 1> for HandRider {
    type Mode = Riding;
    fn field(&self, _: Riding, _t: f64, x: &State<2>) -> State<2> {
        State::<2>::new(x[1], -Self::G)
    }
    fn surface(&self, _: usize, t: f64, x: &State<2>) -> f64 {
        x[0] - self.off - Self::A * (Self::W * t).sin()
    }
    fn surface_rate(&self, _: usize, t: f64, _x: &State<2>, f: &State<2>) -> f64 {
        f[0] - Self::A * Self::W * (Self::W * t).cos()
    }
    fn watch(&self, _: Riding, _: usize) -> hybrid::Watch {
        hybrid::Watch::Falling
    }
    fn transition(
        &self,
        _: Riding,
        _: usize,
        _: hybrid::Direction,
        t: f64,
        x: &State<2>,
    ) -> hybrid::Transition<Riding, 2> {
        let dc = Self::A * Self::W * (Self::W * t).cos();
        hybrid::Transition::Jump {
            mode: Riding,
            state: State::<2>::new(x[0], dc - self.e * (x[1] - dc)),
        }
    }
}

#[test]
fn a_hand_written_rider_lifts_off_on_time_by_the_engines_difference() {
    let (g, a, w) = (HandRider::G, HandRider::A, HandRider::W);
    let lift = (g / (a * w * w)).asin() / w;
    for off in [0.0, 10.0, 100.0, 1e4] {
        for e in [0.0, 0.5] {
            let m = HandRider { e, off };
            let x0 = State::<2>::new(off, a * w);
            let traj = simulate(&m, Riding, 0.0, x0, 1.0, &tight()).unwrap();
            let end = traj
                .events
                .iter()
                .find(|ev| ev.kind == EventKind::SlidingEnd)
                .unwrap();
            assert!(
                (end.t - lift).abs() < 1e-11,
                "off {off}, e {e}: lift-off {} vs {lift}",
                end.t
            );
            for st in traj.steps.iter().filter(|st| st.t < lift) {
                let dc = a * w * (w * st.t).cos();
                assert!((st.x[1] - dc).abs() <= 1e-10, "off {off}, e {e}: {st:?}");
            }
        }
    }
}

/// A declared impact direction (`impact { v = 1.0; }`) is the contact's: the platform rider
/// whose reset also logs the approach speed in `s` rides with `v = c'(t)`, keeps `s` to the
/// bit (the engine's own choice from the reset, the column `(0, −(1+e), 1)`, would move it)
/// and lifts off at `asin(g/(a ω²))/ω`; so does a rider whose impact law is guarded by the
/// approach (with the engine's choice that run ends with `ResetUndefined` at `t ≈ 3e-5`).
#[test]
fn a_declared_impact_direction_moves_only_what_the_law_moves() {
    let (g, a, w): (f64, f64, f64) = (9.81, 0.5, 6.0);
    let lift = (g / (a * w * w)).asin() / w;
    let on_platform = |t: f64, y: f64, v: f64| {
        let (c, dc) = (a * (w * t).sin(), a * w * (w * t).cos());
        (y - c).abs() <= 1e-13 && (v - dc).abs() <= 1e-10
    };
    for e in [0.0, 0.5, 0.8] {
        let m = Logger {
            e,
            ..Logger::default()
        };
        let x0 = State::<3>::new(0.0, a * w, 0.3);
        let traj = simulate(&m, LoggerMode::Free, 0.0, x0, 0.2, &tight()).unwrap();
        let kinds: Vec<_> = traj.events.iter().map(|ev| ev.kind).collect();
        assert_eq!(
            kinds,
            [EventKind::SlidingStart, EventKind::SlidingEnd],
            "e {e}"
        );
        let end = &traj.events[1];
        assert!(
            (end.t - lift).abs() < 1e-11,
            "e {e}: lift-off {} vs {lift}",
            end.t
        );
        // The start on the guard is an impact at the platform's speed: `s = v = a ω`.
        for st in traj.steps.iter().filter(|st| st.t < lift) {
            assert!(on_platform(st.t, st.x[0], st.x[1]), "e {e}: {st:?}");
            assert_eq!(st.x[2], a * w, "e {e}: {st:?}");
        }
        assert_eq!(traj.last.x[2], a * w);

        let m = Approaching {
            e,
            ..Approaching::default()
        };
        let x0 = State::<2>::new(0.0, a * w);
        let traj = simulate(&m, ApproachingMode::Free, 0.0, x0, 0.2, &tight()).unwrap();
        let end = traj
            .events
            .iter()
            .find(|ev| ev.kind == EventKind::SlidingEnd)
            .unwrap();
        assert!(
            (end.t - lift).abs() < 1e-11,
            "e {e}: lift-off {} vs {lift}",
            end.t
        );
        for st in traj.steps.iter().filter(|st| st.t < lift) {
            assert!(on_platform(st.t, st.x[0], st.x[1]), "e {e}: {st:?}");
        }
    }
}

/// A ball dropped from 1 above a floor at height `H`, `e = ½`, without a `zeno` clause: its
/// impacts accumulate at `t₁ (1 + 2e/(1 − e))`, `t₁ = √(2/g)`, and it lies on the floor after.
/// The accumulation time comes from the rebound speeds (a ratio of two, and the free flight's
/// curvature), not from the intervals, whose rounding grows with `H` (before: `9e-9` off at
/// `H = 0.7`, `4e-8` at `H = 10`, and the run ended there).
#[test]
fn a_ball_on_an_offset_floor_comes_to_rest_at_the_accumulation_point() {
    for floor_at in [0.0, 0.7, 10.0] {
        let ball = Ball {
            floor_at,
            ..Ball::default()
        };
        let t1 = (2.0 / ball.g).sqrt();
        let tz = t1 * (1.0 + 2.0 * ball.e / (1.0 - ball.e));
        let x0 = State::<2>::new(floor_at + 1.0, 0.0);
        let traj = simulate(&ball, BallMode::Flight, 0.0, x0, 3.0, &tight()).unwrap();
        assert_eq!(traj.termination, Termination::Completed);
        let zeno = traj
            .events
            .iter()
            .find(|ev| ev.kind == EventKind::Zeno)
            .unwrap();
        assert!(
            (zeno.t - tz).abs() < 1e-11 * tz.max(1.0),
            "H = {floor_at}: {} vs {tz}",
            zeno.t
        );
        assert!(matches!(zeno.after, Motion::Constrained(_)));
        assert!((traj.last.x - State::<2>::new(floor_at, 0.0)).amax() <= 1e-12 * (1.0 + floor_at));
    }
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 200,
        rng_seed: proptest::test_runner::RngSeed::Fixed(20_261_218),
        ..ProptestConfig::default()
    })]

    /// Followers on random cams (`a (1 − cos ωt)`, `a ∈ [0.01, 0.5]`, `ω ∈ [2, 20]`), with
    /// random restitution `e ∈ [0, 0.95]` and starts above the cam, at the default options:
    /// no step and no output sample is below the cam by more than `1e-9`, and every run
    /// completes. Before, 134 of 300 such runs passed through the cam, by up to 19; with
    /// steps bounded by a quarter of the cam's period, a run of 5 000 random cases still found
    /// an output sample below it (between the last impact and the accumulation point), and
    /// without that bound, one a flight stepped over. Locally, 30 000 cases with random seeds
    /// passed.
    #[test]
    fn a_follower_never_passes_through_its_cam(
        a in 0.01f64..0.5, w in 2.0f64..20.0, e in 0.0f64..0.95,
        lift in 0.0f64..1.0, v0 in -2.0f64..2.0,
    ) {
        let f = Follower { a, w, e, ..Follower::default() };
        // Free flights are parabolas, whose steps have no error to limit them: the cam can
        // oscillate several times inside one, and its curvature at the ends decides.
        let opts = Options::default().output_times((0..=300).map(|k| f64::from(k) * 0.01));
        let traj = simulate(&f, FollowerMode::Free, 0.0, State::<2>::new(lift, v0), 3.0, &opts);
        let traj = match traj {
            Ok(t) => t,
            Err(fail) => return Err(TestCaseError::fail(format!("{}", fail.error))),
        };
        prop_assert_eq!(traj.termination, Termination::Completed);
        let cam = |t: f64| a * (1.0 - (w * t).cos());
        for s in traj.steps.iter().chain(&traj.outputs) {
            prop_assert!(s.x[0] >= cam(s.t) - 1e-9, "{:?} below the cam {}", s, cam(s.t));
        }
    }
}
