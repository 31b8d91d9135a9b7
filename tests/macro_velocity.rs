//! The macro's sliding velocity (`Model::filippov_velocity`), computed from the symbolic
//! difference of the two fields, agrees with Filippov's formula from both fields (the trait's
//! default) to rounding; the difference cancels exactly what the fields share; and pairs it
//! cannot subtract symbolically (different `let`s) take the default path bit for bit.

use hybrid_models as models;

use hybrid::nalgebra::vector;
use hybrid::{FilippovVelocity, Model, State};
use proptest::prelude::*;

hybrid::model! {
    /// Shared `let`s, one of them shadowing a state; a surface with a state-dependent gradient
    /// and a time term, and one whose gradient is `−e_y`.
    model Shared {
        param k: f64 = 0.8;
        state x, y;
        surface curved = x * y - 0.3 + 0.1 * t;
        surface flat = 0.5 - y;
        mode A where curved < 0, flat > 0 {
            let x = 3.0 * x;
            let u = k * y;
            d(x) = x + u / (1.0 + y * y) + 2.0;
            d(y) = -x * u + t;
        }
        mode B where curved > 0, flat > 0 {
            let x = 3.0 * x;
            let u = k * y;
            d(x) = x + u / (1.0 + y * y) - 1.0;
            d(y) = -x * u - (-y) / (2.0 + u);
        }
        mode C where flat < 0 {
            let x = 3.0 * x;
            let u = k * y;
            d(x) = x - 0.5;
            d(y) = -x * u + y * y;
        }
    }
}

hybrid::model! {
    /// A wall moving at 0.1 with a relay on either side.
    model Wall {
        state x, y;
        surface wall = x - 0.1 * t;
        mode Behind where wall < 0 { d(x) = 1.0 + y * y; d(y) = 1.0 + 1.0; }
        mode Ahead where wall > 0 { d(x) = -1.0 + y; d(y) = -x + 0.5; }
    }
}

hybrid::model! {
    /// Fields whose sliding velocity along `y = 1/4` simplifies: Filippov's `v_x` times
    /// `fβn − fαn = ±2` is the single product `∓4 a x z` (the constant parts cancel), so the macro
    /// computes `v_x` as that product over the normal difference; `v_z`'s numerator has three
    /// terms and takes the general form.
    model Determinant {
        param a: f64 = 0.7;
        state x, y, z;
        surface s = y - 0.25;
        mode Lo where s < 0 { d(x) = -2.0 * a; d(y) = 1.0 - x * z; d(z) = a * x; }
        mode Hi where s > 0 { d(x) = 2.0 * a; d(y) = -1.0 - x * z; d(z) = a * x + z; }
    }
}

hybrid::model! {
    /// `Determinant` with the surface's sign flipped (`∇h = −e_y`).
    model DeterminantFlipped {
        param a: f64 = 0.7;
        state x, y, z;
        surface s = 0.25 - y;
        mode Lo where s > 0 { d(x) = -2.0 * a; d(y) = 1.0 - x * z; d(z) = a * x; }
        mode Hi where s < 0 { d(x) = 2.0 * a; d(y) = -1.0 - x * z; d(z) = a * x + z; }
    }
}

hybrid::model! {
    /// Modes whose `let`s differ: no symbolic difference.
    model Different {
        state x, y;
        surface s = x;
        mode A where s < 0 { let u = y; d(x) = 1.0 + u; d(y) = -x; }
        mode B where s > 0 { let u = -y; d(x) = -1.0 + u; d(y) = -x; }
    }
}

hybrid::model! {
    /// One product written in a different order in each mode (`(k m) y` and `(y k) m` round
    /// differently), beside terms that differ: the difference of the fields keeps only what
    /// differs, exactly.
    model Commuted {
        param k: f64 = 0.7;
        param m: f64 = 1.3;
        state x, y;
        surface s = x;
        mode A where s < 0 { d(x) = 1.0; d(y) = k * m * y + 1.0; }
        mode B where s > 0 { d(x) = -1.0; d(y) = y * k * m - 1.0; }
    }
}

/// Filippov's velocity from both fields: the trait's default.
fn formula<M: Model<N, S>, const N: usize, const S: usize>(
    m: &M,
    i: usize,
    a: M::Mode,
    b: M::Mode,
    t: f64,
    x: &State<N>,
) -> FilippovVelocity<N> {
    m.filippov_point(i, a, b, t, x).into()
}

/// `|p − q| ≤ tol · scale` component-wise.
fn close<const N: usize>(p: &State<N>, q: &State<N>, scale: f64, tol: f64) -> bool {
    (p - q).amax() <= tol * scale
}

proptest! {
    /// At random states and times, every pair of `Shared`, on both surfaces.
    #[test]
    fn symbolic_velocity_agrees_with_filippovs_formula(
        t in 0.0..3.0f64,
        x0 in -2.0..2.0f64,
        x1 in -2.0..2.0f64,
    ) {
        use SharedMode::*;
        let m = Shared::default();
        let x = vector![x0, x1];
        let pairs = [(0, A, B), (0, B, A), (1, A, C), (1, C, A), (1, B, C), (1, C, B)];
        for (i, a, b) in pairs {
            let sym = m.filippov_velocity(i, a, b, t, &x);
            let reference = formula(&m, i, a, b, t, &x);
            let p = m.filippov_point(i, a, b, t, &x);
            // The reference rounds the fields and their rates to about ε (1 + ‖fα‖ + ‖fβ‖)
            // (1 + ‖x‖∞) (the gradients here are at most ‖x‖∞ + 1), and r = fβn/(fβn − fαn)
            // amplifies that by (1 + |r|)(1 + κ), κ = (|fαn| + |fβn|)/|fβn − fαn| the
            // cancellation in fβn − fαn (which the symbolic difference avoids). The tolerances
            // are 64 ε times these scales; points where r is hardly defined are skipped.
            let r = p.nb / (p.nb - p.na);
            prop_assume!(r.abs() < 1e6);
            let kappa = (p.na.abs() + p.nb.abs()) / (p.nb - p.na).abs();
            let fields = (1.0 + p.fa.amax() + p.fb.amax()) * (1.0 + x.amax());
            let tol = 64.0 * f64::EPSILON;
            prop_assert!(close(&sym.diff, &reference.diff, fields, tol), "{} {} {}", i, a, b);
            let amplified = fields * (1.0 + r.abs()) * (1.0 + kappa);
            prop_assert!(
                close(&sym.velocity, &reference.velocity, amplified, tol),
                "{} {} {}: {} vs {}",
                i,
                a,
                b,
                sym.velocity,
                reference.velocity
            );
            prop_assert_eq!(sym.nb, reference.nb, "{} {} {}", i, a, b);
            prop_assert!((sym.na - reference.na).abs() <= tol * fields, "{} {} {}", i, a, b);
        }
    }
}

proptest! {
    /// Where the numerator of a component expands to one product, the velocity is that
    /// product over `fβn − fαn`: it agrees with Filippov's formula to rounding (here `r` is
    /// `(1 − x z)/2` or `(1 + x z)/2`, the fields and rates of order `1 + |x z|`).
    #[test]
    fn a_velocity_from_the_expanded_numerator_agrees_with_filippovs_formula(
        x in -2.0..2.0f64,
        z in -2.0..2.0f64,
    ) {
        use DeterminantMode::*;
        let m = Determinant::default();
        let p = vector![x, 0.25, z];
        for (a, b) in [(Hi, Lo), (Lo, Hi)] {
            let sym = m.filippov_velocity(0, a, b, 0.0, &p);
            let reference = formula(&m, 0, a, b, 0.0, &p);
            // v_x = −2 a x z exactly in real arithmetic.
            let exact = -2.0 * m.a * x * z;
            prop_assert!((sym.velocity[0] - exact).abs() <= 4.0 * f64::EPSILON * exact.abs());
            let scale = (1.0 + (x * z).abs()) * (1.0 + p.amax());
            prop_assert!(close(&sym.velocity, &reference.velocity, scale, 64.0 * f64::EPSILON));
            prop_assert_eq!(sym.velocity[1], 0.0);
        }
        // The same along the flipped normal: the same velocity.
        let flipped = DeterminantFlipped::default();
        for (a, b) in [
            (DeterminantFlippedMode::Hi, DeterminantFlippedMode::Lo),
            (DeterminantFlippedMode::Lo, DeterminantFlippedMode::Hi),
        ] {
            let v = flipped.filippov_velocity(0, a, b, 0.0, &p).velocity;
            let exact = -2.0 * m.a * x * z;
            prop_assert!((v[0] - exact).abs() <= 4.0 * f64::EPSILON * exact.abs());
            let reference = formula(&flipped, 0, a, b, 0.0, &p).velocity;
            let scale = (1.0 + (x * z).abs()) * (1.0 + p.amax());
            prop_assert!(close(&v, &reference, scale, 64.0 * f64::EPSILON));
        }
    }
}

#[test]
fn the_2d_sliding_velocity_is_the_reduced_field_to_the_bit() {
    // Filippov's v₁ = 2 + (−2)(1 − x₁)/(2 − x₁) simplifies to 2/(2 − x₁), which the macro emits:
    // the same operations as the reduced ODE's field.
    use models::filippov2d::{Filippov2d, Filippov2dMode::*};
    for k in 0..100 {
        let x1 = f64::from(k) / 101.0;
        let y = Filippov2d::state(x1, 0.0);
        for (a, b) in [(Above, Below), (Below, Above)] {
            let v = Filippov2d.filippov_velocity(0, a, b, 1.0, &y).velocity;
            assert_eq!(v, vector![2.0 / (2.0 - x1), 0.0], "{a:?} {b:?} at {x1}");
        }
    }
}

#[test]
fn the_difference_cancels_the_shared_terms_exactly() {
    use SharedMode::*;
    let m = Shared::default();
    let (t, x) = (0.7, vector![0.4, -0.8]);
    let (u, y) = (m.k * x[1], x[1]);
    // A − B: `x + u/(1 + y²)` cancels in d(x), `−x u` in d(y), and the minus of `−(−y)/(2 + u)`
    // moves out of the quotient.
    let d = m.filippov_velocity(0, A, B, t, &x).diff;
    assert_eq!(d[0], 2.0 + 1.0);
    assert_eq!(d[1], t - y / (2.0 + u));
    // The evaporator: fOpen − fClosed = (−p/(I C), L), with nothing of the shared terms left.
    use models::evaporator::{Evaporator, EvaporatorMode};
    let e = Evaporator::default();
    let s = Evaporator::state(0.15, 0.02);
    let v = e.filippov_velocity(0, EvaporatorMode::Open, EvaporatorMode::Closed, 3.0, &s);
    assert_eq!(v.diff[0], -(s[1] / (e.inertia * e.c)));
    assert_eq!(v.diff[1], s[0]);
    // The surface `L = Lth` is flat: the sliding velocity keeps the level exactly.
    assert_eq!(v.velocity[0], 0.0);
    // The 2-D system: the literals of `(1 − x₁) − (−1)` are added up at expansion time.
    use models::filippov2d::{Filippov2d, Filippov2dMode};
    let y = Filippov2d::state(0.3, 0.0);
    let d = Filippov2d.filippov_velocity(0, Filippov2dMode::Below, Filippov2dMode::Above, 1.0, &y);
    assert_eq!(d.diff, vector![2.0, 2.0 - y[0]]);
}

#[test]
fn a_product_cancels_whatever_the_order_of_its_factors() {
    use CommutedMode::*;
    let c = Commuted::default();
    // Points where `(k m) y` and `(y k) m` differ in their last bit: the difference must not
    // carry that rounding.
    let mut rounded_apart = 0;
    for j in 0..200 {
        let y = -3.0 + 0.0301 * f64::from(j);
        rounded_apart += usize::from(c.k * c.m * y != y * c.k * c.m);
        let v = c.filippov_velocity(0, A, B, 0.0, &vector![0.0, y]);
        assert_eq!(v.diff, vector![2.0, 2.0], "at y = {y}");
    }
    assert!(
        rounded_apart > 10,
        "the points exercise the rounding ({rounded_apart})"
    );
    // A run against the closed form: in A from (−1/2, y₀), y = (y₀ + 1/λ) e^{λt} − 1/λ with
    // λ = k m, until x reaches 0 at t = 1/2; then sliding with r = 1/2 and y' = λ y.
    let lambda = c.k * c.m;
    let y0 = 0.4;
    let opts = hybrid::Options::default().rtol(1e-10).atol(1e-12);
    let run = hybrid::simulate(&c, A, 0.0, Commuted::state(-0.5, y0), 2.0, &opts).unwrap();
    let ys = (y0 + 1.0 / lambda) * (0.5 * lambda).exp() - 1.0 / lambda;
    let exact = ys * (1.5 * lambda).exp();
    let last = run.last.x;
    // The integration's error over two time units at rtol 1e-10: well inside 1e-8 relative.
    assert!(
        (last[1] - exact).abs() <= 1e-8 * exact.abs(),
        "{} against {exact}",
        last[1]
    );
    assert!(last[0].abs() <= 1e-12, "on the surface: x = {}", last[0]);
    assert!(matches!(run.last.motion, hybrid::Motion::Filippov(_)));
}

#[test]
fn the_sliding_velocity_follows_a_moving_flat_surface_exactly() {
    use WallMode::*;
    let m = Wall;
    for (t, x) in [(0.3, vector![0.03, -0.8]), (1.7, vector![0.17, 0.25])] {
        for (a, b) in [(Behind, Ahead), (Ahead, Behind)] {
            let v = m.filippov_velocity(0, a, b, t, &x);
            // h = x − 0.1 t stays constant along v: x' = 0.1 to the bit.
            assert_eq!(v.velocity[0], 0.1, "{a} {b}");
            let reference = formula(&m, 0, a, b, t, &x);
            assert!((v.velocity - reference.velocity).amax() < 1e-14, "{a} {b}");
        }
    }
}

#[test]
fn pairs_with_different_lets_take_the_default_path() {
    use DifferentMode::*;
    let m = Different;
    for (t, x) in [(0.3, vector![0.0, -0.8]), (1.7, vector![0.0, 0.25])] {
        for (a, b) in [(A, B), (B, A)] {
            assert_eq!(
                m.filippov_velocity(0, a, b, t, &x),
                formula(&m, 0, a, b, t, &x)
            );
        }
    }
}
