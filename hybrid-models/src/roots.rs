//! Root finding for the references: bisection on closed forms, to machine precision.

/// Bisection for a sign change of `f` on `[a, b]`, to machine precision.
pub fn bisect(f: impl Fn(f64) -> f64, mut a: f64, mut b: f64) -> f64 {
    let fa = f(a);
    assert!(fa * f(b) <= 0.0, "no sign change on [{a}, {b}]");
    for _ in 0..200 {
        let m = 0.5 * (a + b);
        if f(m) * fa > 0.0 {
            a = m;
        } else {
            b = m;
        }
    }
    0.5 * (a + b)
}

/// The first `t > a` (scanning by `dt`) where `f` goes from positive to non-positive.
pub fn first_fall(f: impl Fn(f64) -> f64, a: f64, b: f64, dt: f64) -> Option<f64> {
    let mut t = a;
    while t < b {
        let t1 = (t + dt).min(b);
        if f(t) > 0.0 && f(t1) <= 0.0 {
            return Some(bisect(&f, t, t1));
        }
        t = t1;
    }
    None
}
