//! The macro differentiates surface expressions along the flow; the exact rates agree with the
//! engine's central difference (`rate_by_difference`, relative error ~1e-10) on every supported
//! form, and a surface it cannot differentiate falls back to the difference itself.

use hybrid::nalgebra::vector;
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
