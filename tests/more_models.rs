//! Models beyond the seed, each against its closed-form answer: stick-slip friction on a belt,
//! relay feedback with a sliding mode, and a sliding-mode controller.

use hybrid_models as models;

use hybrid::{simulate, EventKind, Motion, Options};
use models::relay::{Relay, RelayMode};
use models::smc::{SlidingModeControl, SlidingModeControlMode};
use models::stick_slip::{StickSlip, StickSlipMode};
use proptest::prelude::*;

fn tight() -> Options {
    Options::default().rtol(1e-12).atol(1e-12)
}

#[test]
fn stick_slip_sticks_and_slips_at_the_closed_form_times() {
    let m = StickSlip::default();
    let (_, t1, t2) = m.exact(0.0);
    let t_end = t2 + 3.0; // well inside the second slip phase (it lasts 2π)
    let opts = tight().output_times((0..=50).map(|k| t_end * f64::from(k) / 50.0));
    let traj = simulate(
        &m,
        StickSlipMode::SlipBack,
        0.0,
        StickSlip::state(0.0, 0.0),
        t_end,
        &opts,
    )
    .unwrap();
    let kinds: Vec<_> = traj.events.iter().map(|e| e.kind).collect();
    assert_eq!(kinds, [EventKind::SlidingStart, EventKind::SlidingEnd]);
    assert!(
        (traj.events[0].t - t1).abs() < 1e-9,
        "stick at {} vs {t1}",
        traj.events[0].t
    );
    assert!(
        (traj.events[1].t - t2).abs() < 1e-9,
        "slip at {} vs {t2}",
        traj.events[1].t
    );
    // Sticking ends where the spring force reaches the friction limit, x = μ m g / k = 1.
    assert!((traj.events[1].x[0] - 1.0).abs() < 1e-9);
    assert_eq!(traj.events[1].after, Motion::Mode(StickSlipMode::SlipBack));
    for s in &traj.outputs {
        let (exact, ..) = m.exact(s.t);
        assert!(
            (s.x[0] - exact[0]).abs() < 1e-9,
            "x at {}: {} vs {}",
            s.t,
            s.x[0],
            exact[0]
        );
        assert!((s.x[1] - exact[1]).abs() < 1e-9, "v at {}", s.t);
    }
}

#[test]
fn relay_slides_until_the_internal_state_outgrows_the_relay() {
    let m = Relay::default();
    let x2_0 = 0.2;
    // Reaching: x₁ = 1 + (x₂(0)/a)(e^{at} − 1) − t = 0, by bisection of the closed form.
    let x1 = |t: f64| 1.0 + x2_0 / m.a * ((m.a * t).exp() - 1.0) - t;
    let (mut lo, mut hi) = (0.0, 3.0);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if x1(mid) > 0.0 {
            lo = mid
        } else {
            hi = mid
        }
    }
    let t_reach = 0.5 * (lo + hi);
    let t_exit = (1.0 / x2_0).ln() / m.a;
    let traj = simulate(
        &m,
        RelayMode::Down,
        0.0,
        Relay::state(1.0, x2_0),
        t_exit + 1.0,
        &tight(),
    )
    .unwrap();
    let kinds: Vec<_> = traj.events.iter().map(|e| e.kind).collect();
    assert_eq!(kinds, [EventKind::SlidingStart, EventKind::SlidingEnd]);
    assert!((traj.events[0].t - t_reach).abs() < 1e-9);
    assert!(
        (traj.events[1].t - t_exit).abs() < 1e-9,
        "{} vs {t_exit}",
        traj.events[1].t
    );
    assert_eq!(traj.events[1].after, Motion::Mode(RelayMode::Down));
    let tau = 1.0;
    let exact_x1 = ((m.a * tau).exp() - 1.0) / m.a - tau;
    let exact_x2 = (m.a * (t_exit + tau)).exp() * x2_0;
    assert!(
        (traj.last.x[0] - exact_x1).abs() < 1e-9,
        "{} vs {exact_x1}",
        traj.last.x[0]
    );
    assert!((traj.last.x[1] - exact_x2).abs() < 1e-9);
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 100, ..ProptestConfig::default() })]

    /// From `x₁ = 1/2` and random internal states (small enough for the output to reach the
    /// surface before `x₂ = 1`) and tolerances, the relay slides once and leaves once, at
    /// `t = ln(1/x₂(0))/a`, where the leaving field's normal component `x₂ − 1` is a
    /// difference of nearly equal numbers: its sign at the located exit is rounding, which must
    /// not restart the sliding.
    #[test]
    fn the_relay_leaves_its_sliding_once_at_the_closed_form_time(
        x2_0 in 0.05f64..0.4,
        tol_exp in 6.0f64..12.0,
    ) {
        let m = Relay::default();
        let tol = 10f64.powf(-tol_exp);
        let opts = Options::default().rtol(tol).atol(tol).save_steps(false);
        let t_exit = (1.0 / x2_0).ln() / m.a;
        let traj = simulate(&m, RelayMode::Down, 0.0, Relay::state(0.5, x2_0), t_exit + 0.5, &opts)
            .unwrap();
        let kinds: Vec<_> = traj.events.iter().map(|e| e.kind).collect();
        prop_assert_eq!(kinds, vec![EventKind::SlidingStart, EventKind::SlidingEnd]);
        // The exit time comes from integrating x₂' = a x₂ for up to 60 time units: within the
        // global error, which for this growing solution is about 100 tol (asserted at 1e3).
        prop_assert!((traj.events[1].t - t_exit).abs() < 1e3 * tol * t_exit.max(1.0),
            "exit {} vs {} (tol {:e})", traj.events[1].t, t_exit, tol);
    }
}

/// At the relay's exit point the field of `Down` is tangent to the surface, and its normal
/// component `x₂ − 1` is rounding: one ulp below 1 it still points into the surface by
/// `1e-16`. Starting there, the state must leave upwards (the field curves away, `x₁'' = a x₂`),
/// not slide and exit again at the same instant without end.
#[test]
fn a_rate_that_is_rounding_at_a_tangency_does_not_start_sliding() {
    let m = Relay::default();
    let x2_0 = 1.0 - f64::EPSILON / 2.0;
    assert!(
        x2_0 - 1.0 < 0.0,
        "the normal component points into the surface"
    );
    let traj = simulate(
        &m,
        RelayMode::Down,
        0.0,
        Relay::state(0.0, x2_0),
        1.0,
        &tight(),
    )
    .unwrap();
    assert!(traj.events.is_empty(), "{:?}", traj.events);
    assert_eq!(traj.last.motion, Motion::Mode(RelayMode::Down));
    // x₁ = x₂(0) (e^{a t} − 1)/a − t.
    let exact = x2_0 * (m.a.exp() - 1.0) / m.a - 1.0;
    assert!(
        (traj.last.x[0] - exact).abs() < 1e-9,
        "{} vs {exact}",
        traj.last.x[0]
    );
}

#[test]
fn sliding_mode_controller_reaches_in_finite_time_and_decays_exponentially() {
    let m = SlidingModeControl::default();
    let x0 = 1.0;
    let t_end = 10.0;
    let opts = tight().output_times((0..=100).map(|k| f64::from(k) * 0.1));
    let traj = simulate(
        &m,
        SlidingModeControlMode::Pulling,
        0.0,
        SlidingModeControl::state(x0, 0.0),
        t_end,
        &opts,
    )
    .unwrap();
    assert_eq!(traj.events.len(), 1);
    assert_eq!(traj.events[0].kind, EventKind::SlidingStart);
    assert!((traj.events[0].t - m.reaching_time(x0)).abs() < 1e-10);
    for s in &traj.outputs {
        let e = m.exact(x0, s.t);
        assert!(
            (s.x[0] - e[0]).abs() < 1e-9,
            "t {} x1 {} vs {}",
            s.t,
            s.x[0],
            e[0]
        );
        assert!((s.x[1] - e[1]).abs() < 1e-9);
    }
    // The naive fixed-step simulation chatters on the surface at every step.
    let naive = simulate(
        &m,
        SlidingModeControlMode::Pulling,
        0.0,
        SlidingModeControl::state(x0, 0.0),
        t_end,
        &Options::naive_euler(1e-3),
    )
    .unwrap();
    assert!(naive.stats.mode_switches > 1000, "{:?}", naive.stats);
}

/// Two masses on one belt, each with a friction contact: both stick at once (sliding on the
/// intersection of the two relative-velocity surfaces), riding the belt, until the spring
/// force on mass 1 reaches its friction limit at the time `double_stick_end` gives in closed
/// form; mass 2 then keeps sticking alone.
#[test]
fn two_friction_contacts_stick_together_and_mass_one_slips_on_time() {
    use models::two_contacts::{TwoContacts, TwoContactsMode};
    let m = TwoContacts::default();
    let opts = tight().output_times((0..=300).map(|k| f64::from(k) * 0.01));
    let traj = simulate(
        &m,
        TwoContactsMode::BehindBehind,
        0.0,
        TwoContacts::state(0.0, 0.0, 0.0, 0.0),
        3.0,
        &opts,
    )
    .unwrap();
    let both = traj
        .events
        .iter()
        .position(|e| matches!(e.after, Motion::Intersection(i) if i.surfaces().len() == 2))
        .expect("both masses stick");
    let start = &traj.events[both];
    let end = &traj.events[both + 1];
    assert_eq!(end.kind, EventKind::SlidingEnd);
    let (t_end, which) = m.double_stick_end(start.t, start.x[0], start.x[2]);
    assert_eq!(which, 0);
    assert!((end.t - t_end).abs() < 1e-9, "{} vs {t_end}", end.t);
    assert!(matches!(end.after, Motion::Filippov(s) if s.surface == 1));
    // On the intersection both masses move with the belt, positions linear in t.
    for s in traj.outputs.iter().filter(|s| s.t > start.t && s.t < end.t) {
        assert!((s.x[1] - m.vb).abs() < 1e-12 && (s.x[3] - m.vb).abs() < 1e-12);
        let x1 = start.x[0] + m.vb * (s.t - start.t);
        assert!((s.x[0] - x1).abs() < 1e-10, "{} vs {x1}", s.x[0]);
    }
}
