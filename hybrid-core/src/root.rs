//! Bracketing root finders for event location.
//!
//! Both keep a bracket `[a, b]` with `g(a)` of the original sign and `g(b)` of the other sign
//! (or zero) throughout, so the located point `b` is always past the crossing: restarting the
//! integration from `b` never re-detects the same event.

use crate::error::Fault;
use crate::options::RootFinder;

/// A bracket around a sign change: `g(left)` has the starting sign, `g(right)` the other sign
/// or is zero, and `right − left ≤` the requested tolerance (or `g(right) = 0`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bracket {
    /// Last point before the crossing.
    pub left: f64,
    /// First point at or past the crossing.
    pub right: f64,
    /// Number of evaluations of `g` spent.
    pub evaluations: usize,
}

/// Narrows `[a, b]`, where `g(a) = ga` and `g(b) = gb` have opposite signs (`gb` may be zero),
/// until `b − a ≤ tol`.
///
/// Illinois: regula falsi where the retained end's value is halved whenever the same end is
/// kept twice in a row, which restores superlinear convergence (order ≈ 1.44). Bisection: the
/// midpoint, one bit per evaluation. A secant point outside the open bracket falls back to the
/// midpoint, so the bracket shrinks at every iteration either way.
pub fn narrow<G>(
    mut g: G,
    mut a: f64,
    mut ga: f64,
    mut b: f64,
    mut gb: f64,
    tol: f64,
    method: RootFinder,
) -> Result<Bracket, Fault>
where
    G: FnMut(f64) -> Result<f64, Fault>,
{
    let side = ga.signum();
    let mut evaluations = 0;
    // Which end was replaced last: -1 left, +1 right, 0 none yet.
    let mut last = 0i8;
    while b - a > tol && gb != 0.0 {
        let mid = 0.5 * (a + b);
        let c = match method {
            RootFinder::Bisection => mid,
            RootFinder::Illinois => {
                let c = b - gb * (b - a) / (gb - ga);
                if c > a && c < b {
                    c
                } else {
                    mid
                }
            }
        };
        if c <= a || c >= b {
            break; // the bracket cannot be split further in floating point
        }
        let gc = g(c)?;
        evaluations += 1;
        if gc.signum() == side && gc != 0.0 {
            a = c;
            ga = gc;
            if last == -1 {
                gb *= 0.5;
            }
            last = -1;
        } else {
            b = c;
            gb = gc;
            if last == 1 {
                ga *= 0.5;
            }
            last = 1;
        }
    }
    Ok(Bracket {
        left: a,
        right: b,
        evaluations,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn solve(method: RootFinder, f: fn(f64) -> f64, a: f64, b: f64) -> Bracket {
        narrow(|x| Ok(f(x)), a, f(a), b, f(b), 1e-14, method).unwrap()
    }

    #[test]
    fn both_methods_bracket_the_root() {
        for method in [RootFinder::Illinois, RootFinder::Bisection] {
            let br = solve(method, |x| x.cos() - x, 0.0, 1.0);
            let root = 0.739_085_133_215_160_6;
            assert!(br.left <= root + 1e-16 && br.right >= root - 1e-16);
            let g_right = br.right.cos() - br.right;
            assert!(
                br.right - br.left <= 1e-14 || g_right == 0.0,
                "{method:?} {br:?}"
            );
            assert!((br.left.cos() - br.left) > 0.0);
            assert!((br.right.cos() - br.right) <= 0.0);
        }
    }

    #[test]
    fn illinois_is_faster_than_bisection() {
        let f = |x: f64| x * x * x - 2.0;
        let i = solve(RootFinder::Illinois, f, 0.0, 2.0);
        let b = solve(RootFinder::Bisection, f, 0.0, 2.0);
        assert!(i.evaluations * 2 < b.evaluations, "{i:?} {b:?}");
    }
}
