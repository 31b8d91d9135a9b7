//! The macro differentiates surface expressions along the flow; the exact rates agree with the
//! engine's central difference (`rate_by_difference`, relative error ~1e-10) on every supported
//! form, and a surface it cannot differentiate falls back to the difference itself.

use hybrid::nalgebra::{vector, Vector2};
use hybrid::{rate_by_difference, Model};

fn helper(x: f64) -> f64 {
    x * x
}

hybrid::model! {
    model Forms {
        param a: f64 = 1.3;
        param c: f64 = 0.7;
        state x, y;
        surface linear = x - 2.0 * y + a;
        surface product = x * y - c;
        surface quotient = x / (y + 3.0) - t / 4.0;
        surface trig = (a * t).sin() * x + (x + y).cos() - y.tan();
        surface powers = x.powi(3) + y.abs().powf(c) + (x * x + 1.0).sqrt() + (y + 2.0).ln();
        surface exp = -(x * t).exp() + (c * t).sin_cos().0 * y - (c * x).sin_cos().1;
        surface opaque = helper(x) - y;
        mode Only {
            d(x) = y;
            d(y) = -x + 0.3 * t;
        }
    }
}

#[test]
fn exact_rates_match_the_central_difference() {
    let m = Forms::default();
    for (t, x) in [
        (0.3, vector![0.4, -0.8]),
        (1.7, vector![-1.1, 0.25]),
        (2.5, vector![2.0, 0.5]),
    ] {
        let f = m.field(FormsMode::Only, t, &x);
        for i in 0..7 {
            let exact = m.surface_rate(i, t, &x, &f);
            let fd = rate_by_difference(&m, i, t, &x, &f);
            let scale = exact.abs().max(1.0);
            assert!(
                (exact - fd).abs() < 1e-8 * scale,
                "{}: exact {exact} vs difference {fd} at t = {t}",
                Forms::SURFACE_NAMES[i]
            );
        }
        // The opaque surface is the difference itself.
        assert_eq!(
            m.surface_rate(6, t, &x, &f),
            rate_by_difference(&m, 6, t, &x, &f)
        );
    }
}

hybrid::model! {
    /// Four region modes on two surfaces, one of them opaque to the differentiator, with
    /// `let` bindings that the fused Filippov evaluation must keep apart.
    model Quadrants {
        param k: f64 = 0.8;
        state x, y;
        surface vertical = x - 0.1 * t;
        surface wavy = helper(y) - 0.25 + 0.0 * x;
        mode A where vertical < 0, wavy < 0 { let u = k * y; d(x) = 1.0 + u; d(y) = x / (1.0 + u * u); }
        mode B where vertical > 0, wavy < 0 { let u = -k * x; d(x) = -1.0 + u; d(y) = x * y; }
        mode C where vertical < 0, wavy > 0 { let u = 2.0; d(x) = u; d(y) = -y; }
        mode D where vertical > 0, wavy > 0 { let u = (x * y).sin(); d(x) = -u - 1.0; d(y) = -2.0 * y; }
    }
}

/// The generic evaluation `Model::filippov_point` defaults to: both fields, both rates.
fn generic<M: Model<2, 2>>(
    m: &M,
    i: usize,
    a: M::Mode,
    b: M::Mode,
    t: f64,
    x: &hybrid::State<2>,
) -> hybrid::FilippovPoint<2> {
    let (fa, fb) = (m.field(a, t, x), m.field(b, t, x));
    hybrid::FilippovPoint {
        na: m.surface_rate(i, t, x, &fa),
        nb: m.surface_rate(i, t, x, &fb),
        fa,
        fb,
    }
}

#[test]
fn fused_filippov_points_equal_the_generic_evaluation() {
    use QuadrantsMode::*;
    let m = Quadrants::default();
    // Every ordered pair on every surface: neighbours take the fused arms, the others (A|D
    // across either surface) the generic fallback; all agree bit for bit.
    for (t, x) in [(0.3, vector![0.4, -0.8]), (1.7, vector![-1.1, 0.25])] {
        for i in 0..2 {
            for a in Quadrants::MODES {
                for b in Quadrants::MODES {
                    let fused = m.filippov_point(i, a, b, t, &x);
                    assert_eq!(fused, generic(&m, i, a, b, t, &x), "{i} {a} {b} at {t}");
                }
            }
        }
        // The fused arm for `A|B` across `vertical` uses the exact rate `x' − 0.1`.
        let p = m.filippov_point(0, A, B, t, &x);
        assert_eq!(p.na, p.fa[0] - 0.1);
    }
}

hybrid::model! {
    /// Jumps on guards of every supported form, with `let`s that shadow a state or a
    /// parameter (by a function of itself), a `let` the differentiator cannot see through and
    /// one whose pattern it does not track.
    model Guards {
        param a: f64 = 1.3;
        param w: f64 = 2.0;
        state x, y, z;
        surface floor = y - a * (w * t).sin();
        surface ring = x * x + y * y - 1.0;
        surface slope = z / (1.0 + x * x) - t;
        surface opaque = helper(x) - z;
        surface bowl = x.powi(2) + y.abs() - 2.0;
        mode Free {
            let x = x + 0.5 * t;
            let s = (w * x).cos();
            let q: f64 = s * s + y;
            d(x) = q - z;
            d(y) = -9.81 + x * s;
            d(z) = q.exp() / (2.0 + y);
            on floor falling => Free { y = a * (w * t).sin(); }
            on ring either => Free { x = -x; }
            on slope rising => Free { z = 0.0; }
            on opaque rising => Free { z = 1.0; }
            on bowl falling => Free { z = 0.5; }
        }
        mode Shadow {
            let y = y * y;
            let a = a * (1.0 + x);
            d(x) = y;
            d(y) = a * z;
            d(z) = -x;
            on floor falling => Shadow { y = 0.0; }
            on bowl rising => Shadow { x = 0.0; }
        }
        mode Shady {
            let u = helper(y);
            d(x) = u;
            d(y) = 1.0;
            d(z) = x;
            on floor rising => Shady { y = 0.0; }
            on ring rising => Shady { x = 0.0; }
        }
        mode Tuple {
            let (s, c) = t.sin_cos();
            d(x) = s;
            d(y) = c;
            d(z) = 0.0;
            on floor falling => Tuple { y = 0.0; }
        }
        mode Quiet {
            d(x) = 0.0;
            d(y) = 0.0;
            d(z) = 0.0;
            on floor rising => Quiet { y = 1.0; }
            on ring falling => Quiet { x = 0.0; y = 0.0; }
        }
    }
}

/// `D r` along `(dt, w)` of the rate `r(t, x) = dh_i/dt|f_mode(t, x)`, by Richardson's
/// extrapolation of central differences at steps `2δ` and `δ`, `δ = 1e-4`: truncation
/// `O(δ⁴)`, about 2e-12 here (measured: 1.7e-8 at `δ = 1e-3`, 1.4e-6 at `3e-3`), rounding
/// about `ε |r| / δ` ≈ 1e-11.
fn rate_derivative_by_difference(
    m: &Guards,
    mode: GuardsMode,
    i: usize,
    t: f64,
    x: &hybrid::State<3>,
    dt: f64,
    w: &hybrid::State<3>,
) -> f64 {
    let r = |s: f64| {
        let (ts, xs) = (t + s * dt, x + w * s);
        m.surface_rate(i, ts, &xs, &m.field(mode, ts, &xs))
    };
    let central = |d: f64| (r(d) - r(-d)) / (2.0 * d);
    let delta = 1e-4;
    (4.0 * central(delta) - central(2.0 * delta)) / 3.0
}

#[test]
fn rate_derivatives_on_guards_match_an_independent_difference() {
    use GuardsMode::*;
    let m = Guards::default();
    let points = [
        (0.3, vector![0.4, -0.8, 0.2]),
        (1.7, vector![-1.1, 0.25, -0.6]),
        (2.5, vector![0.9, 0.5, 1.4]),
    ];
    for (t, x) in points {
        for (mode, guards) in [
            (
                Free,
                &[Guards::FLOOR, Guards::RING, Guards::SLOPE, Guards::BOWL][..],
            ),
            (Shadow, &[Guards::FLOOR, Guards::BOWL]),
        ] {
            let flow = m.field(mode, t, &x);
            for (dt, w) in [(1.0, flow), (0.0, vector![0.0, 1.0, 0.0]), (0.7, x)] {
                for &i in guards {
                    let exact = m
                        .rate_derivative(mode, i, t, &x, dt, &w)
                        .expect("these guards are differentiable");
                    let reference = rate_derivative_by_difference(&m, mode, i, t, &x, dt, &w);
                    assert!(
                        (exact - reference).abs() <= 1e-9 * reference.abs().max(1.0),
                        "{mode} {}: {exact} vs {reference} at t = {t}, dt = {dt}",
                        Guards::SURFACE_NAMES[i]
                    );
                }
            }
        }
        // No exact rate, no exact derivative; nor for a surface that is no guard of the mode.
        let flow = m.field(Free, t, &x);
        assert_eq!(
            m.rate_derivative(Free, Guards::OPAQUE, t, &x, 1.0, &flow),
            None
        );
        assert_eq!(
            m.rate_derivative(Shadow, Guards::RING, t, &x, 1.0, &flow),
            None
        );
        // Shady's floor needs only `d(y) = 1`: `r = 1 − a w cos(w t)`, `D r = a w² sin(w t) dt`.
        let (a, w) = (m.a, m.w);
        for dt in [1.0, 0.0, -0.4] {
            let d = m.rate_derivative(Shady, Guards::FLOOR, t, &x, dt, &x);
            assert_eq!(d, Some(a * w * w * (w * t).sin() * dt));
        }
        // Its ring needs `d(x) = helper(y)`, which the macro cannot differentiate; Tuple's
        // body binds names it does not track; Quiet's floor: `r = −a w cos(w t)`.
        assert_eq!(m.rate_derivative(Shady, Guards::RING, t, &x, 1.0, &x), None);
        assert_eq!(
            m.rate_derivative(Tuple, Guards::FLOOR, t, &x, 1.0, &x),
            None
        );
        assert_eq!(
            m.rate_derivative(Quiet, Guards::FLOOR, t, &x, 1.0, &x),
            Some(a * w * w * (w * t).sin())
        );
        // Quiet's ring: `r = ∇h · 0 = 0`, differentiated to an exact zero.
        assert_eq!(
            m.rate_derivative(Quiet, Guards::RING, t, &x, 1.0, &x),
            Some(0.0)
        );
    }
}

/// A reset that assigns one state changes only that state, so the macro declares the impact
/// direction along it (every column of the reset's `DR − I` lies there); a reset of two states
/// leaves the choice to the engine.
#[test]
fn a_reset_of_one_state_acts_along_it() {
    use hybrid::Direction::{Falling, Rising};
    use GuardsMode::*;
    let m = Guards::default();
    let (t, x) = (0.4, vector![0.3, -0.2, 0.9]);
    let along = |k: usize| {
        Some(hybrid::State::<3>::from_fn(|i, _| {
            f64::from(u8::from(i == k))
        }))
    };
    let impact = |mode, i, d| m.impact_direction(mode, i, d, t, &x);
    assert_eq!(impact(Free, Guards::FLOOR, Falling), along(1));
    assert_eq!(impact(Free, Guards::RING, Rising), along(0));
    assert_eq!(impact(Free, Guards::SLOPE, Rising), along(2));
    assert_eq!(impact(Shady, Guards::FLOOR, Rising), along(1));
    assert_eq!(impact(Quiet, Guards::FLOOR, Rising), along(1));
    assert_eq!(impact(Quiet, Guards::RING, Falling), None);
    // No jump on the guard in that mode, or none in that direction.
    assert_eq!(impact(Tuple, Guards::RING, Falling), None);
    assert_eq!(impact(Shady, Guards::FLOOR, Falling), None);
}

hybrid::model! {
    /// A body that builds a vector with operators in an untyped `let` (a value that is not
    /// `f64`, whose derivative the differentiators must not bind as one), and a real one, with
    /// a guard (`rate_derivative`) and a switch (`field_sign_derivative`).
    model VectorLets {
        param g: f64 = 9.81;
        state x, v;
        surface floor = x;
        surface drag = v;
        mode Fall {
            let r = Vector2::new(1.0, 2.0) * v;
            let k = 2.0 * v;
            d(x) = 0.5 * k;
            d(v) = -g - 0.5 * sign(drag) + 0.0 * r[1];
            on floor falling => Fall { v = -0.5 * v; }
        }
    }
}

/// It compiles (the vector's derivative was bound as an `f64`), the floor's rate `x' = k/2`
/// has the exact derivative `w_v` through the untyped real `let`, and it simulates as
/// written: from rest at `x = 1` the body falls at `g − ½` (the drag's sign negative once it
/// moves) and reaches the floor at `√(2/(g − ½))`.
#[test]
fn an_untyped_let_of_a_vector_compiles_and_simulates() {
    let m = VectorLets::default();
    let (t, x, w) = (0.3, vector![0.4, -1.2], vector![0.7, -2.5]);
    let fall = m.start(VectorLetsMode::Fall, t, &x);
    let d = m.rate_derivative(fall, VectorLets::FLOOR, t, &x, 1.0, &w);
    assert_eq!(d, Some(w[1]));
    let x0 = vector![1.0, 0.0];
    let mode = m.start(VectorLetsMode::Fall, 0.0, &x0);
    let opts = hybrid::Options::default().rtol(1e-10).atol(1e-12);
    let traj = hybrid::simulate(&m, mode, 0.0, x0, 0.5, &opts).unwrap();
    let hit = traj
        .events_of(hybrid::EventKind::Jump)
        .next()
        .expect("a bounce");
    let t = (2.0 / (m.g - 0.5)).sqrt();
    assert!((hit.t - t).abs() < 1e-9, "{} vs {t}", hit.t);
}
