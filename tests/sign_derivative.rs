//! The macro's derivative of a field in the signs of its switches
//! (`Model::field_sign_derivative`), against differences of the field it generates, and a
//! held motion whose gains change along it, against its closed form.

use hybrid::{simulate, Model, Options, State};

/// The normal force of a contact pressed harder as it moves away from `x = 0`: a function the
/// macro does not read (its argument holds no sign, so its derivative in the signs is zero).
fn normal(x: f64) -> f64 {
    1.0 + x * x
}

/// Not affine in its argument's sign as far as the macro can tell: a function of a sign.
fn relay(sign: f64) -> f64 {
    0.25 - sign
}

hybrid::model! {
    /// Two contacts whose friction depends on the state, through a tuple `let`, a `let` that
    /// holds a sign and a function call.
    model Pressed {
        param fs: f64 = 0.8;
        state x0, x1, v0, v1;
        surface slip0 = v0 - 0.5;
        surface slip1 = v1 + 0.25;
        mode Contact {
            let (n0, n1) = (normal(x0), fs * x1.cos());
            let friction1 = n1 * sign(slip1);
            d(x0) = v0;
            d(x1) = v1;
            d(v0) = -x0 - fs * n0 * sign(slip0);
            d(v1) = -x1 - friction1 + (x0 - x1).sin();
        }
    }
}

hybrid::model! {
    /// A relay through a function of its sign: beyond the differentiator.
    model Hidden {
        state x;
        surface s = x;
        mode Relay {
            d(x) = relay(sign(s));
        }
    }
}

hybrid::model! {
    /// Two relays, one driven by the product of both signs (through a `let`): not affine in
    /// the signs.
    model Product {
        state x, y;
        surface s = x;
        surface r = y;
        mode Relays {
            let both = sign(s) * sign(r);
            d(x) = 0.1 - sign(s) + 0.5 * both;
            d(y) = -0.2 - sign(r);
        }
    }
}

/// `field_with_signs(σ + dσ) − field_with_signs(σ)` at `(t, x)`.
fn difference<Md: Model<4, 2>>(
    m: &Md,
    mode: Md::Mode,
    x: &State<4>,
    s: [f64; 2],
    ds: [f64; 2],
) -> State<4> {
    let moved = [s[0] + ds[0], s[1] + ds[1]];
    m.field_with_signs(mode, 0.3, x, &moved).unwrap()
        - m.field_with_signs(mode, 0.3, x, &s).unwrap()
}

/// The field is affine in the signs, so the derivative in any direction is the difference
/// of the fields, to rounding (`10⁻¹⁴` of terms of order one), and linear in `dσ`; the
/// positions' rates hold no sign. Where the macro cannot tell the field is affine (a function
/// of a sign, a product of signs) it gives no derivative: the engine evaluates the field.
#[test]
fn the_derivative_in_the_signs_is_the_coefficient_of_each_sign() {
    let m = Pressed::default();
    let x = Pressed::state(0.7, -0.4, 0.5, -0.25);
    let mode = m.start(PressedMode::Contact, 0.0, &x);
    for s in [[1.0, -1.0], [0.3, 0.6], [-0.9, 0.0]] {
        let single = [[0.4, 0.0], [0.0, -1.3]].map(|ds| {
            let d = m.field_sign_derivative(mode, 0.3, &x, &s, &ds).unwrap();
            let e = difference(&m, mode, &x, s, ds);
            assert!((d - e).amax() < 1e-14, "σ = {s:?}, dσ = {ds:?}: {d} vs {e}");
            d
        });
        let both = m
            .field_sign_derivative(mode, 0.3, &x, &s, &[0.4, -1.3])
            .unwrap();
        assert!((both - single[0] - single[1]).amax() < 1e-14);
        assert!((both - difference(&m, mode, &x, s, [0.4, -1.3])).amax() < 1e-14);
        assert_eq!((both[0], both[1]), (0.0, 0.0));
    }
    let h = Hidden;
    let x = Hidden::state(0.5);
    let mode = h.start(HiddenMode::Relay, 0.0, &x);
    assert!(h
        .field_sign_derivative(mode, 0.0, &x, &[1.0], &[0.5])
        .is_none());
    let p = Product;
    let x = Product::state(0.5, 0.5);
    let mode = p.start(ProductMode::Relays, 0.0, &x);
    assert!(p
        .field_sign_derivative(mode, 0.0, &x, &[1.0, 1.0], &[0.5, 0.0])
        .is_none());
}

hybrid::model! {
    /// Four relays whose gain grows with time, `xᵢ' = bᵢ t − (1 + t) sign(xᵢ)`: from `x = 0`
    /// each holds with the control `uᵢ = bᵢ t/(1 + t)` (a matrix `M = −(1 + t) I` that
    /// changes at every stage) until it reaches 1 at `tᵢ* = 1/(bᵢ − 1)`, and then leaves its
    /// surface tangentially, `xᵢ = (bᵢ − 1)(t − tᵢ*)²/2`.
    model GrowingRelays {
        param b0: f64 = 3.0;
        param b1: f64 = 2.0;
        param b2: f64 = 1.5;
        param b3: f64 = 1.25;
        state x0, x1, x2, x3;
        surface s0 = x0;
        surface s1 = x1;
        surface s2 = x2;
        surface s3 = x3;
        let gain = 1.0 + t;
        mode Relays {
            d(x0) = b0 * t - gain * sign(s0);
            d(x1) = b1 * t - gain * sign(s1);
            d(x2) = b2 * t - gain * sign(s2);
            d(x3) = b3 * t - gain * sign(s3);
        }
    }
}

/// The four relays held at once from `t = 0` let go at `tᵢ* = 0.5, 1, 2, 4`, one event each,
/// and at `t = 6` each is at `(bᵢ − 1)(6 − tᵢ*)²/2`. The motions are polynomial (the held
/// ones at rest, the others quadratic), so the stepper is exact but for rounding and the
/// exits are located to rounding of the exit function `1 − uᵢ` (slope `(bᵢ − 1)²/bᵢ` there,
/// `≥ 0.05`): measured within `2.5·10⁻¹²` of `tᵢ*`, the ends within `2·10⁻¹⁵`; asserted
/// to `10⁻¹⁰` and `10⁻¹¹` (an exit's error moves the end by its square only: the relay
/// leaves its surface tangentially).
#[test]
fn relays_with_growing_gains_let_go_at_their_closed_form_times() {
    let m = GrowingRelays::default();
    let x0 = GrowingRelays::state(0.0, 0.0, 0.0, 0.0);
    let mode = m.start(GrowingRelaysMode::Relays, 0.0, &x0);
    let opts = Options::default().rtol(1e-9).atol(1e-12);
    let traj = simulate(&m, mode, 0.0, x0, 6.0, &opts).unwrap_or_else(|f| panic!("{}", f.error));
    let b = [m.b0, m.b1, m.b2, m.b3];
    for (i, &bi) in b.iter().enumerate() {
        let exit = 1.0 / (bi - 1.0);
        let found = traj
            .events
            .iter()
            .filter(|e| e.surface == i && e.t > 0.0)
            .map(|e| e.t)
            .collect::<Vec<_>>();
        assert_eq!(found.len(), 1, "relay {i}: {found:?}");
        assert!(
            (found[0] - exit).abs() < 1e-10,
            "relay {i}: {} vs {exit}",
            found[0]
        );
        let x = (bi - 1.0) * (6.0 - exit).powi(2) / 2.0;
        assert!(
            (traj.last.x[i] - x).abs() < 1e-11,
            "relay {i}: {} vs {x}",
            traj.last.x[i]
        );
    }
}

hybrid::model! {
    /// Four masses on springs `−k xᵢ`, each on its own belt at `vb`, pressed on it harder the
    /// further they are from the spring's rest, `N(x) = 1 + x²`: friction `−fs N(xᵢ) sign(vᵢ − vb)`,
    /// a gain that changes with the state along the held motion.
    model PressedBelts {
        param k: f64 = 1.0;
        param fs: f64 = 0.4;
        param vb: f64 = 0.5;
        state x0, x1, x2, x3, v0, v1, v2, v3;
        surface slip0 = v0 - vb;
        surface slip1 = v1 - vb;
        surface slip2 = v2 - vb;
        surface slip3 = v3 - vb;
        mode Belts {
            d(x0) = v0;
            d(x1) = v1;
            d(x2) = v2;
            d(x3) = v3;
            d(v0) = -k * x0 - fs * (1.0 + x0 * x0) * sign(slip0);
            d(v1) = -k * x1 - fs * (1.0 + x1 * x1) * sign(slip1);
            d(v2) = -k * x2 - fs * (1.0 + x2 * x2) * sign(slip2);
            d(v3) = -k * x3 - fs * (1.0 + x3 * x3) * sign(slip3);
        }
    }
}

/// Stuck, mass `i` rides its belt, `xᵢ = xᵢ(0) + vb t`, held by the control
/// `uᵢ = −k xᵢ / (fs (1 + xᵢ²))` until the spring overcomes the friction, `k x = fs (1 + x²)`,
/// first at `x = 0.5` (`fs = 0.4`, `k = 1`): from `xᵢ(0) = 0, 0.1, 0.2, 0.3` at
/// `tᵢ* = (0.5 − xᵢ(0))/vb = 1, 0.8, 0.6, 0.4`, one event each.
#[test]
fn contacts_pressed_by_the_state_let_go_where_the_spring_overcomes_them() {
    let m = PressedBelts::default();
    let x0 = PressedBelts::state(0.0, 0.1, 0.2, 0.3, m.vb, m.vb, m.vb, m.vb);
    let mode = m.start(PressedBeltsMode::Belts, 0.0, &x0);
    let opts = Options::default().rtol(1e-10).atol(1e-12);
    let traj = simulate(&m, mode, 0.0, x0, 1.2, &opts).unwrap_or_else(|f| panic!("{}", f.error));
    // All four held at once from the start.
    assert!(traj
        .events
        .iter()
        .any(|e| e.t == 0.0 && e.after.codimension() == 4));
    for i in 0..4 {
        let exit = (0.5 - x0[i]) / m.vb;
        let found: Vec<_> = traj
            .events
            .iter()
            .filter(|e| e.surface == i && e.t > 0.0)
            .collect();
        assert_eq!(found.len(), 1, "mass {i}: {found:?}");
        // Measured within 7·10⁻¹⁴ of `tᵢ*` (the control crosses −1 at the rate 0.6); the
        // stuck mass is where the belt took it.
        assert!(
            (found[0].t - exit).abs() < 1e-10,
            "mass {i}: {} vs {exit}",
            found[0].t
        );
        assert!(
            (found[0].x[i] - 0.5).abs() < 1e-10,
            "mass {i}: {}",
            found[0].x[i]
        );
    }
}

hybrid::model! {
    /// A friction gain set by an assignment inside an expression, through a `let mut`: the
    /// macro does not follow such names.
    model Assigned {
        param fs: f64 = 0.5;
        state x, v;
        surface slip = v - 0.25;
        mode Belt {
            let mut gain = 1.0;
            d(x) = {
                gain = 3.0;
                v
            };
            d(v) = -x - fs * gain * sign(slip);
        }
    }
}

/// Where a `let mut` could change what the derivatives read, the macro gives none (the
/// engine evaluates the field: `−3 fs dσ` here, where the body read as written would give
/// `−fs dσ`).
#[test]
fn a_mut_binding_gets_no_derivative_in_the_signs() {
    let m = Assigned::default();
    let x = Assigned::state(0.1, 0.25);
    let mode = m.start(AssignedMode::Belt, 0.0, &x);
    assert!(m
        .field_sign_derivative(mode, 0.0, &x, &[1.0], &[0.5])
        .is_none());
    let f = |s: f64| m.field_with_signs(mode, 0.0, &x, &[s]).unwrap()[1];
    assert!((f(1.5) - f(1.0) - (-3.0 * m.fs * 0.5)).abs() < 1e-15);
}
