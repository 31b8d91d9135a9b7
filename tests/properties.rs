//! Property tests: from random starting points and tolerances, the engine's events on the 2-D
//! Filippov system and the bouncing ball stay at their closed-form times, and every run ends
//! without an error.

use hybrid_models::hand_written as common;

use common::*;
use hybrid::nalgebra::vector;
use hybrid::{simulate, EventKind, Options, Termination};
use proptest::prelude::*;

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, ..ProptestConfig::default() })]

    /// From `(x₁, x₂)` above the surface the state falls straight down (`x₂' = −1`), reaches it
    /// at `tₑ = x₂`, slides with `x₁ = 2 − √((2 − x₁ₑ)² − 4(t − tₑ))` and leaves at `x₁ = 1`,
    /// `t = tₑ + ((2 − x₁ₑ)² − 1)/4`.
    #[test]
    fn filippov_entry_and_exit_times(
        x1 in -1.0f64..0.9,
        x2 in 0.05f64..2.0,
        tol_exp in 6.0f64..11.0,
    ) {
        let tol = 10f64.powf(-tol_exp);
        let te = x2;
        let tx = te + ((2.0 - x1).powi(2) - 1.0) / 4.0;
        let opts = Options::default().rtol(tol).atol(tol).save_steps(false);
        let traj = simulate(&Filippov2d, Side::Pos, 0.0, vector![x1, x2], tx + 1.0, &opts).unwrap();
        let kinds: Vec<_> = traj.events.iter().map(|e| e.kind).collect();
        prop_assert_eq!(kinds, vec![EventKind::SlidingStart, EventKind::SlidingEnd]);
        // Entry on a straight line: exact to the event tolerance; exit after integrating the
        // sliding motion: within the global error of the integration (measured up to 24 tol over
        // a grid of 4 800 starts and tolerances; asserted at 100).
        prop_assert!((traj.events[0].t - te).abs() < 1e-11, "entry {} vs {}", traj.events[0].t, te);
        prop_assert!((traj.events[1].t - tx).abs() < 100.0 * tol, "exit {} vs {} (tol {:e})", traj.events[1].t, tx, tol);
        prop_assert!((traj.events[1].x[0] - 1.0).abs() < 100.0 * tol);
    }

    /// A ball dropped from a random height with a random restitution bounces at the
    /// closed-form times and rests on the floor past the Zeno time: by its `zeno` clause, or
    /// without one as the contact the accumulating impacts become, from the Zeno time itself.
    #[test]
    fn ball_bounces_and_zeno(h0 in 0.1f64..5.0, e in 0.3f64..0.9, rest in any::<bool>()) {
        let g = 9.81;
        let ball = BouncingBall { g, e, rest };
        let t1 = (2.0 * h0 / g).sqrt();
        let tz = t1 * (1.0 + 2.0 * e / (1.0 - e));
        let traj = simulate(&ball, Ball::Flight, 0.0, vector![h0, 0.0], tz + 1.0, &Options::default())
            .unwrap();
        let mut t = t1;
        let mut v = e * g * t1;
        for ev in traj.events_of(EventKind::Jump).take(10) {
            prop_assert!((ev.t - t).abs() < 1e-8 * (1.0 + t), "bounce at {} vs {}", ev.t, t);
            t += 2.0 * v / g;
            v *= e;
        }
        prop_assert_eq!(traj.termination, Termination::Completed);
        let zeno = traj.events_of(EventKind::Zeno).next().unwrap();
        prop_assert!((zeno.t - tz).abs() < 1e-6 * tz, "zeno {} vs {}", zeno.t, tz);
        if rest {
            prop_assert_eq!(traj.last.x, vector![0.0, 0.0]);
        } else {
            prop_assert!(traj.last.x.amax() < 1e-12, "{}", traj.last.x);
        }
    }
}
