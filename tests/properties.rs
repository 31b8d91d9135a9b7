//! Property tests: from random starting points and tolerances, the engine's events on the 2-D
//! Filippov system and the bouncing ball stay at their closed-form times, and every run ends
//! without an error; random coupled relays that each dominate their own surface (`sign()`
//! switches, fields affine in the signs) hold on all three surfaces with the equivalent
//! control.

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

hybrid::model! {
    /// Three coupled relays in 4-D, a field affine in their signs:
    /// `xⱼ' = bⱼ + Σᵢ gᵢⱼ sign(xᵢ)`, `i = 0, 1, 2`, `j = 0 … 3` (`x₃` rides along).
    model CoupledRelays {
        param b0: f64 = 0.0; param b1: f64 = 0.0; param b2: f64 = 0.0; param b3: f64 = 0.0;
        param g00: f64 = -1.0; param g01: f64 = 0.0; param g02: f64 = 0.0; param g03: f64 = 0.0;
        param g10: f64 = 0.0; param g11: f64 = -1.0; param g12: f64 = 0.0; param g13: f64 = 0.0;
        param g20: f64 = 0.0; param g21: f64 = 0.0; param g22: f64 = -1.0; param g23: f64 = 0.0;
        state x0, x1, x2, x3;
        surface s0 = x0;
        surface s1 = x1;
        surface s2 = x2;
        mode Relays {
            d(x0) = b0 + g00 * sign(s0) + g10 * sign(s1) + g20 * sign(s2);
            d(x1) = b1 + g01 * sign(s0) + g11 * sign(s1) + g21 * sign(s2);
            d(x2) = b2 + g02 * sign(s0) + g12 * sign(s1) + g22 * sign(s2);
            d(x3) = b3 + g03 * sign(s0) + g13 * sign(s1) + g23 * sign(s2);
        }
    }
}

/// Random coupled relays in which each relay dominates its own surface,
/// `−gᵢᵢ > |bᵢ| + Σ_{k≠i} |gₖᵢ|`: every surface attracts whatever the other signs, so all three
/// come to hold, with the unique equivalent control `u` of `Σₖ gₖᵢ uₖ = −bᵢ` (`|uₖ| < 1`).
fn coupled_relays() -> impl Strategy<Value = CoupledRelays> {
    (
        prop::array::uniform4(-1.0f64..1.0),
        prop::array::uniform12(-0.5f64..0.5),
        prop::array::uniform3(0.1f64..1.0),
    )
        .prop_map(|(b, g, margin)| {
            // g[3i + j] for i ≠ j, as gᵢⱼ with j < 3; g[9 + i] as gᵢ₃.
            let mut m = [[0.0; 4]; 3];
            for i in 0..3 {
                for j in 0..3 {
                    m[i][j] = g[3 * i + j];
                }
                m[i][3] = g[9 + i];
            }
            for j in 0..3 {
                let off: f64 = (0..3).filter(|&k| k != j).map(|k| m[k][j].abs()).sum();
                m[j][j] = -(margin[j] + b[j].abs() + off);
            }
            CoupledRelays {
                b0: b[0],
                b1: b[1],
                b2: b[2],
                b3: b[3],
                g00: m[0][0],
                g01: m[0][1],
                g02: m[0][2],
                g03: m[0][3],
                g10: m[1][0],
                g11: m[1][1],
                g12: m[1][2],
                g13: m[1][3],
                g20: m[2][0],
                g21: m[2][1],
                g22: m[2][2],
                g23: m[2][3],
            }
        })
}

/// [`CoupledRelays`] written as `2³` region modes between declared surfaces instead of
/// switches (mode bit `i` set: `xᵢ > 0`): the same field, which the engine slides on with the
/// multilinear construction (Dieci–Lopez) where the switches take the equivalent control.
struct CoupledRegions<'a>(&'a CoupledRelays);

impl hybrid::Model<4, 3> for CoupledRegions<'_> {
    type Mode = u8;
    fn field(&self, mode: u8, _t: f64, _x: &hybrid::State<4>) -> hybrid::State<4> {
        let m = self.0;
        let s = |i: usize| if mode >> i & 1 == 1 { 1.0 } else { -1.0 };
        let g = [
            [m.g00, m.g01, m.g02, m.g03],
            [m.g10, m.g11, m.g12, m.g13],
            [m.g20, m.g21, m.g22, m.g23],
        ];
        let b = [m.b0, m.b1, m.b2, m.b3];
        hybrid::State::<4>::from_fn(|j, _| b[j] + (0..3).map(|i| g[i][j] * s(i)).sum::<f64>())
    }
    fn surface(&self, i: usize, _t: f64, x: &hybrid::State<4>) -> f64 {
        x[i]
    }
    fn surface_rate(&self, i: usize, _t: f64, _x: &hybrid::State<4>, f: &hybrid::State<4>) -> f64 {
        f[i]
    }
    fn watch(&self, _mode: u8, _i: usize) -> hybrid::Watch {
        hybrid::Watch::Either
    }
    fn transition(
        &self,
        mode: u8,
        i: usize,
        d: hybrid::Direction,
        _t: f64,
        _x: &hybrid::State<4>,
    ) -> hybrid::Transition<u8, 4> {
        match d {
            hybrid::Direction::Rising => hybrid::Transition::Switch(mode | 1 << i),
            hybrid::Direction::Falling => hybrid::Transition::Switch(mode & !(1 << i)),
        }
    }
}

/// Each event's time, state and the codimension of the motion after it.
fn holds<M: Copy>(events: &[hybrid::Event<M, 4>]) -> Vec<(f64, hybrid::State<4>, usize)> {
    events
        .iter()
        .map(|e| (e.t, e.x, e.after.codimension()))
        .collect()
}

/// The equivalent control `u` on the triple intersection, `Σₖ gₖᵢ uₖ = −bᵢ` (`i = 0, 1, 2`)
/// by Cramer's rule, and the free coordinate's rate there, `x₃' = b₃ + Σₖ gₖ₃ uₖ`.
fn equivalent_control(m: &CoupledRelays) -> ([f64; 3], f64) {
    let g = [
        [m.g00, m.g10, m.g20],
        [m.g01, m.g11, m.g21],
        [m.g02, m.g12, m.g22],
    ];
    let det3 = |a: [[f64; 3]; 3]| {
        a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1])
            - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0])
            + a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0])
    };
    let rhs = [-m.b0, -m.b1, -m.b2];
    let u = std::array::from_fn(|k| {
        let mut a = g;
        for (row, r) in a.iter_mut().zip(rhs) {
            row[k] = r;
        }
        det3(a) / det3(g)
    });
    (u, m.b3 + m.g03 * u[0] + m.g13 * u[1] + m.g23 * u[2])
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 1000,
        rng_seed: proptest::test_runner::RngSeed::Fixed(20_261_220),
        ..ProptestConfig::default()
    })]

    /// Every run completes, every accepted step is on the side of each relay its mode claims
    /// (or on the surfaces it slides on), all three relays come to hold, and on their triple
    /// intersection the free coordinate moves with the equivalent control computed here:
    /// `x₃' = b₃ + Σₖ gₖ₃ uₖ`. The same field written as eight region modes, which the engine
    /// slides on with the multilinear construction, holds the relays in the same motion: the
    /// same sequence of holds, at the same times and states, and the same end state.
    #[test]
    fn coupled_relays_hold_with_the_equivalent_control(
        m in coupled_relays(),
        x0 in prop::array::uniform3(-1.0f64..1.0),
        tol_exp in 7.0f64..11.0,
    ) {
        prop_assume!(x0.iter().all(|v| v.abs() > 1e-3));
        let tol = 10f64.powf(-tol_exp);
        let opts = Options::default().rtol(tol).atol(tol);
        let x = hybrid::State::<4>::new(x0[0], x0[1], x0[2], 0.0);
        let mode = m.start(CoupledRelaysMode::Relays, 0.0, &x);
        // Each |xᵢ| falls at least at its margin: all hold before t = 2/0.1.
        let t_end = 25.0;
        let traj = simulate(&m, mode, 0.0, x, t_end, &opts).map_err(|f| TestCaseError::fail(f.to_string()))?;
        prop_assert_eq!(traj.termination, Termination::Completed);
        for s in &traj.steps {
            for i in 0..3 {
                if s.motion.slides_on(i) {
                    prop_assert!(s.x[i].abs() < 1e-8, "{s:?}");
                } else if let hybrid::Motion::Mode(md) = s.motion {
                    let side = md.side(i).unwrap().sign();
                    prop_assert!(s.x[i] * side > -1e-9, "{s:?}");
                }
            }
        }
        let triple = traj
            .events
            .iter()
            .find(|e| e.after.codimension() == 3)
            .ok_or_else(|| TestCaseError::fail(format!("no triple hold: {:?}", traj.events)))?;
        let (u, rate) = equivalent_control(&m);
        prop_assert!(u.iter().all(|v| v.abs() < 1.0), "{u:?}");
        // From the state where the third relay begins to hold: x₃ is then linear in t (3 000
        // random cases agreed to 1e-9 relative).
        let x3 = triple.x[3] + rate * (t_end - triple.t);
        prop_assert!((traj.last.x[3] - x3).abs() < 1e-9 * (1.0 + x3.abs()), "{} vs {x3}", traj.last.x[3]);
        prop_assert!(traj.last.motion.codimension() == 3, "{}", traj.last.motion);
        let corner = (0..3).filter(|&i| x0[i] > 0.0).map(|i| 1 << i).sum();
        let regions = simulate(&CoupledRegions(&m), corner, 0.0, x, t_end, &opts)
            .map_err(|f| TestCaseError::fail(f.to_string()))?;
        prop_assert_eq!(regions.termination, Termination::Completed);
        // The switches' equivalent control, the region modes' multilinear field.
        prop_assert!(matches!(traj.last.motion, hybrid::Motion::Held(_)), "{}", traj.last.motion);
        prop_assert!(
            matches!(regions.last.motion, hybrid::Motion::Intersection(_)),
            "{}",
            regions.last.motion
        );
        let (a, b) = (holds(&traj.events), holds(&regions.events));
        let codims = |h: &[(f64, hybrid::State<4>, usize)]| h.iter().map(|e| e.2).collect::<Vec<_>>();
        prop_assert_eq!(codims(&a), codims(&b), "{:?} vs {:?}", traj.events, regions.events);
        let mut worst = 0.0f64;
        for (ea, eb) in a.iter().zip(&b) {
            worst = worst.max((ea.0 - eb.0).abs()).max((ea.1 - eb.1).amax());
        }
        worst = worst.max((traj.last.x - regions.last.x).amax());
        // The two velocities are equal in exact arithmetic and integrated by the same steps;
        // over the 1 000 cases they differ by at most 0.011 of the tolerance (measured).
        prop_assert!(worst <= tol, "{worst:e} apart (tol {tol:e})");
    }
}

/// Coupled relays without dominance whose state spirals into the corner of all three surfaces
/// (found by a census of random cases): sliding on `s0`, it crosses `s1` and `s2` in turn,
/// each cycle about four times smaller, an accumulation of events in finite time. Where the
/// two-surface intersections do not hold it, the triple one does: the run enters it where the
/// state reaches the third surface too (within `surface_tol`), instead of alternating into
/// `EventLimit`, and then moves with the equivalent control solved here.
#[test]
fn a_spiral_into_a_triple_corner_slides_on_it() {
    let m = CoupledRelays {
        b0: 0.2424228443223467,
        b1: -0.1657155719083842,
        b2: -0.018589695029050828,
        b3: -0.37293981736660825,
        g00: -0.7774869521997964,
        g01: -0.06909824416510325,
        g02: -0.16616869233869946,
        g03: 0.5028076011847574,
        g10: -0.6563034342429336,
        g11: -0.1735198899867069,
        g12: 0.9832437640072621,
        g13: 0.10088589984934442,
        g20: 0.24110946863037827,
        g21: -0.9263628694075499,
        g22: -0.19638488073578206,
        g23: 0.5496328253793784,
    };
    let x = hybrid::State::<4>::new(
        0.44276400878964817,
        -0.07122651794151123,
        0.998802070839125,
        0.0,
    );
    let mode = m.start(CoupledRelaysMode::Relays, 0.0, &x);
    let t_end = 10.0;
    let traj = simulate(&m, mode, 0.0, x, t_end, &Options::default()).unwrap();
    assert_eq!(traj.last.motion.codimension(), 3, "{}", traj.last.motion);
    // About 15 cycles of six events bring the spiral below `surface_tol`.
    assert!(traj.events.len() < 150, "{}", traj.events.len());
    let triple = traj
        .events
        .iter()
        .find(|e| e.after.codimension() == 3)
        .unwrap();
    // The spiral closes near t = 3.80 (where the alternation reached the event limit before).
    assert!((triple.t - 3.8017).abs() < 1e-3, "{}", triple.t);
    let (u, rate) = equivalent_control(&m);
    assert!(u.iter().all(|v| v.abs() < 1.0), "{u:?}");
    let x3 = triple.x[3] + rate * (t_end - triple.t);
    assert!(
        (traj.last.x[3] - x3).abs() < 1e-9 * (1.0 + x3.abs()),
        "{} vs {x3}",
        traj.last.x[3]
    );
    for s in &traj.steps {
        for i in 0..3 {
            if s.motion.slides_on(i) {
                assert!(s.x[i].abs() < 1e-8, "{s:?}");
            } else if let hybrid::Motion::Mode(md) = s.motion {
                assert!(s.x[i] * md.side(i).unwrap().sign() > -1e-9, "{s:?}");
            }
        }
    }
}
