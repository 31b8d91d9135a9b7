//! Sliding that meets another surface: random affine (and constant) fields in the four
//! regions around two planes `x = c₀`, `y = c₁`, in 2-D and 3-D, from random starts at random
//! tolerances. Every case must complete (no `EventLimit` or other error where Filippov's
//! solution exists), keep every accepted step on the side of each plane its motion claims (to
//! `1e-7`) and on the planes it slides on, and give the same events and end state from the
//! `model!` version of the system as from the hand-written one. The one error admitted is
//! `Error::TwoFold`, where a slide reaches a point at which both fields are tangent to its plane
//! and the continuation is not unique; the test checks that point itself ([`is_two_fold`]),
//! and both versions must reach it at the same time.
//!
//! 2 800 cases run with the tests (700 each of 2-D constant and affine and 3-D constant and
//! affine fields). `cargo test --release --test two_planes -- --ignored` runs 20 000 more
//! affine cases of each dimension. Censuses of the 3-D affine kind (2026-12-17) found a
//! tangential exit from the intersection that the projection moved along it, face slides that
//! turn back into the corner, two solutions for the weights in the square, and a flow exactly
//! along a plane that lost its side, a slide re-entered at a tangency, a velocity `0/0` at a
//! two-fold, a grazing next to a two-fold taken for a repelling surface, and repeated exits at
//! a fold of the weights (where the steps' error estimates missed their errors); each has its
//! own test below. Censuses of 2026-12-18 found a corner exit whose mode lost its side to the
//! projection's residue, and a slide into a two-fold that a loose tolerance took for a plain
//! exit; and one case the tolerance cannot resolve, a rest point `4e-9` before a fold, which
//! the runs step past at tolerances above `1e-9`. The 700-case properties run from a fixed
//! seed.

use hybrid::nalgebra::SVector;
use hybrid::{simulate, Direction, Model, Options, State, Trajectory, Transition, Watch};
use proptest::prelude::*;

/// Affine fields `f_q = b_q + A_q x` in the quadrants `q = [x > c₀] + 2 [y > c₁]`, written by
/// hand.
#[derive(Clone, Debug)]
struct Affine<const N: usize> {
    c0: f64,
    c1: f64,
    b: [[f64; N]; 4],
    a: [[[f64; N]; N]; 4],
}

/// The quadrant index of a region mode.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Quad(u8);

impl<const N: usize> Model<N, 2> for Affine<N> {
    type Mode = Quad;
    fn field(&self, m: Quad, _t: f64, x: &State<N>) -> State<N> {
        let q = usize::from(m.0);
        // Summed left to right from b, as the macro's expression is: the same rounding.
        SVector::from_fn(|i, _| (0..N).fold(self.b[q][i], |v, j| v + self.a[q][i][j] * x[j]))
    }
    fn surface(&self, i: usize, _t: f64, x: &State<N>) -> f64 {
        if i == 0 {
            x[0] - self.c0
        } else {
            x[1] - self.c1
        }
    }
    fn surface_rate(&self, i: usize, _t: f64, _x: &State<N>, f: &State<N>) -> f64 {
        f[i]
    }
    fn watch(&self, _m: Quad, _i: usize) -> Watch {
        Watch::Either
    }
    fn transition(
        &self,
        m: Quad,
        i: usize,
        d: Direction,
        _t: f64,
        _x: &State<N>,
    ) -> Transition<Quad, N> {
        let bit = 1u8 << i;
        let positive = m.0 & bit != 0;
        match (d, positive) {
            (Direction::Rising, false) => Transition::Switch(Quad(m.0 | bit)),
            (Direction::Falling, true) => Transition::Switch(Quad(m.0 & !bit)),
            _ => Transition::None,
        }
    }
}

hybrid::model! {
    /// Affine fields `f = b + A x` in the four regions around the planes `x = c₀`, `y = c₁`
    /// (2-D), the parameters laid out as in [`Affine2d`].
    pub model Planes2d {
        param c0: f64 = 0.0;
        param c1: f64 = 0.0;
        param a_b0: f64 = 0.0;
        param a_a00: f64 = 0.0;
        param a_a01: f64 = 0.0;
        param a_b1: f64 = 0.0;
        param a_a10: f64 = 0.0;
        param a_a11: f64 = 0.0;
        param b_b0: f64 = 0.0;
        param b_a00: f64 = 0.0;
        param b_a01: f64 = 0.0;
        param b_b1: f64 = 0.0;
        param b_a10: f64 = 0.0;
        param b_a11: f64 = 0.0;
        param c_b0: f64 = 0.0;
        param c_a00: f64 = 0.0;
        param c_a01: f64 = 0.0;
        param c_b1: f64 = 0.0;
        param c_a10: f64 = 0.0;
        param c_a11: f64 = 0.0;
        param d_b0: f64 = 0.0;
        param d_a00: f64 = 0.0;
        param d_a01: f64 = 0.0;
        param d_b1: f64 = 0.0;
        param d_a10: f64 = 0.0;
        param d_a11: f64 = 0.0;
        state x, y;
        surface sx = x - c0;
        surface sy = y - c1;
        mode A where sx < 0, sy < 0 {
            d(x) = a_b0 + a_a00 * x + a_a01 * y;
            d(y) = a_b1 + a_a10 * x + a_a11 * y;
        }
        mode B where sx > 0, sy < 0 {
            d(x) = b_b0 + b_a00 * x + b_a01 * y;
            d(y) = b_b1 + b_a10 * x + b_a11 * y;
        }
        mode C where sx < 0, sy > 0 {
            d(x) = c_b0 + c_a00 * x + c_a01 * y;
            d(y) = c_b1 + c_a10 * x + c_a11 * y;
        }
        mode D where sx > 0, sy > 0 {
            d(x) = d_b0 + d_a00 * x + d_a01 * y;
            d(y) = d_b1 + d_a10 * x + d_a11 * y;
        }
    }
}

hybrid::model! {
    /// Affine fields `f = b + A x` in the four regions around the planes `x = c₀`, `y = c₁`
    /// (3-D), the parameters laid out as in [`Affine3d`].
    pub model Planes3d {
        param c0: f64 = 0.0;
        param c1: f64 = 0.0;
        param a_b0: f64 = 0.0;
        param a_a00: f64 = 0.0;
        param a_a01: f64 = 0.0;
        param a_a02: f64 = 0.0;
        param a_b1: f64 = 0.0;
        param a_a10: f64 = 0.0;
        param a_a11: f64 = 0.0;
        param a_a12: f64 = 0.0;
        param a_b2: f64 = 0.0;
        param a_a20: f64 = 0.0;
        param a_a21: f64 = 0.0;
        param a_a22: f64 = 0.0;
        param b_b0: f64 = 0.0;
        param b_a00: f64 = 0.0;
        param b_a01: f64 = 0.0;
        param b_a02: f64 = 0.0;
        param b_b1: f64 = 0.0;
        param b_a10: f64 = 0.0;
        param b_a11: f64 = 0.0;
        param b_a12: f64 = 0.0;
        param b_b2: f64 = 0.0;
        param b_a20: f64 = 0.0;
        param b_a21: f64 = 0.0;
        param b_a22: f64 = 0.0;
        param c_b0: f64 = 0.0;
        param c_a00: f64 = 0.0;
        param c_a01: f64 = 0.0;
        param c_a02: f64 = 0.0;
        param c_b1: f64 = 0.0;
        param c_a10: f64 = 0.0;
        param c_a11: f64 = 0.0;
        param c_a12: f64 = 0.0;
        param c_b2: f64 = 0.0;
        param c_a20: f64 = 0.0;
        param c_a21: f64 = 0.0;
        param c_a22: f64 = 0.0;
        param d_b0: f64 = 0.0;
        param d_a00: f64 = 0.0;
        param d_a01: f64 = 0.0;
        param d_a02: f64 = 0.0;
        param d_b1: f64 = 0.0;
        param d_a10: f64 = 0.0;
        param d_a11: f64 = 0.0;
        param d_a12: f64 = 0.0;
        param d_b2: f64 = 0.0;
        param d_a20: f64 = 0.0;
        param d_a21: f64 = 0.0;
        param d_a22: f64 = 0.0;
        state x, y, z;
        surface sx = x - c0;
        surface sy = y - c1;
        mode A where sx < 0, sy < 0 {
            d(x) = a_b0 + a_a00 * x + a_a01 * y + a_a02 * z;
            d(y) = a_b1 + a_a10 * x + a_a11 * y + a_a12 * z;
            d(z) = a_b2 + a_a20 * x + a_a21 * y + a_a22 * z;
        }
        mode B where sx > 0, sy < 0 {
            d(x) = b_b0 + b_a00 * x + b_a01 * y + b_a02 * z;
            d(y) = b_b1 + b_a10 * x + b_a11 * y + b_a12 * z;
            d(z) = b_b2 + b_a20 * x + b_a21 * y + b_a22 * z;
        }
        mode C where sx < 0, sy > 0 {
            d(x) = c_b0 + c_a00 * x + c_a01 * y + c_a02 * z;
            d(y) = c_b1 + c_a10 * x + c_a11 * y + c_a12 * z;
            d(z) = c_b2 + c_a20 * x + c_a21 * y + c_a22 * z;
        }
        mode D where sx > 0, sy > 0 {
            d(x) = d_b0 + d_a00 * x + d_a01 * y + d_a02 * z;
            d(y) = d_b1 + d_a10 * x + d_a11 * y + d_a12 * z;
            d(z) = d_b2 + d_a20 * x + d_a21 * y + d_a22 * z;
        }
    }
}

/// The macro model with the parameters of `m`.
fn planes2d(m: &Affine<2>) -> Planes2d {
    Planes2d {
        c0: m.c0,
        c1: m.c1,
        a_b0: m.b[0][0],
        a_a00: m.a[0][0][0],
        a_a01: m.a[0][0][1],
        a_b1: m.b[0][1],
        a_a10: m.a[0][1][0],
        a_a11: m.a[0][1][1],
        b_b0: m.b[1][0],
        b_a00: m.a[1][0][0],
        b_a01: m.a[1][0][1],
        b_b1: m.b[1][1],
        b_a10: m.a[1][1][0],
        b_a11: m.a[1][1][1],
        c_b0: m.b[2][0],
        c_a00: m.a[2][0][0],
        c_a01: m.a[2][0][1],
        c_b1: m.b[2][1],
        c_a10: m.a[2][1][0],
        c_a11: m.a[2][1][1],
        d_b0: m.b[3][0],
        d_a00: m.a[3][0][0],
        d_a01: m.a[3][0][1],
        d_b1: m.b[3][1],
        d_a10: m.a[3][1][0],
        d_a11: m.a[3][1][1],
    }
}

/// The macro model with the parameters of `m`.
fn planes3d(m: &Affine<3>) -> Planes3d {
    Planes3d {
        c0: m.c0,
        c1: m.c1,
        a_b0: m.b[0][0],
        a_a00: m.a[0][0][0],
        a_a01: m.a[0][0][1],
        a_a02: m.a[0][0][2],
        a_b1: m.b[0][1],
        a_a10: m.a[0][1][0],
        a_a11: m.a[0][1][1],
        a_a12: m.a[0][1][2],
        a_b2: m.b[0][2],
        a_a20: m.a[0][2][0],
        a_a21: m.a[0][2][1],
        a_a22: m.a[0][2][2],
        b_b0: m.b[1][0],
        b_a00: m.a[1][0][0],
        b_a01: m.a[1][0][1],
        b_a02: m.a[1][0][2],
        b_b1: m.b[1][1],
        b_a10: m.a[1][1][0],
        b_a11: m.a[1][1][1],
        b_a12: m.a[1][1][2],
        b_b2: m.b[1][2],
        b_a20: m.a[1][2][0],
        b_a21: m.a[1][2][1],
        b_a22: m.a[1][2][2],
        c_b0: m.b[2][0],
        c_a00: m.a[2][0][0],
        c_a01: m.a[2][0][1],
        c_a02: m.a[2][0][2],
        c_b1: m.b[2][1],
        c_a10: m.a[2][1][0],
        c_a11: m.a[2][1][1],
        c_a12: m.a[2][1][2],
        c_b2: m.b[2][2],
        c_a20: m.a[2][2][0],
        c_a21: m.a[2][2][1],
        c_a22: m.a[2][2][2],
        d_b0: m.b[3][0],
        d_a00: m.a[3][0][0],
        d_a01: m.a[3][0][1],
        d_a02: m.a[3][0][2],
        d_b1: m.b[3][1],
        d_a10: m.a[3][1][0],
        d_a11: m.a[3][1][1],
        d_a12: m.a[3][1][2],
        d_b2: m.b[3][2],
        d_a20: m.a[3][2][0],
        d_a21: m.a[3][2][1],
        d_a22: m.a[3][2][2],
    }
}

fn quad_of_2d(m: Planes2dMode) -> Quad {
    Quad(match m {
        Planes2dMode::A => 0,
        Planes2dMode::B => 1,
        Planes2dMode::C => 2,
        Planes2dMode::D => 3,
    })
}

fn quad_of_3d(m: Planes3dMode) -> Quad {
    Quad(match m {
        Planes3dMode::A => 0,
        Planes3dMode::B => 1,
        Planes3dMode::C => 2,
        Planes3dMode::D => 3,
    })
}

/// Checks that every accepted step lies on the sides its motion claims: in a mode, on the
/// mode's side of both planes; sliding, on the planes slid along and on the base mode's side
/// of the other one (all to `1e-7`).
fn check_sides<M: Copy + core::fmt::Debug, const N: usize>(
    m: &Affine<N>,
    traj: &Trajectory<M, N>,
    quad: impl Fn(M) -> Quad,
) -> Result<(), TestCaseError> {
    for s in &traj.steps {
        let q = quad(s.motion.base_mode());
        for i in 0..2 {
            let h = m.surface(i, s.t, &s.x);
            if s.motion.slides_on(i) {
                prop_assert!(h.abs() <= 1e-7, "off plane {} by {:e} at {:?}", i, h, s);
            } else {
                let sign = if q.0 & (1 << i) != 0 { 1.0 } else { -1.0 };
                prop_assert!(
                    h * sign >= -1e-7,
                    "plane {} crossed by {:e} at {:?}",
                    i,
                    h,
                    s
                );
            }
        }
    }
    Ok(())
}

/// The quadrant of `x`, or `None` on a plane.
fn quadrant<const N: usize>(m: &Affine<N>, x: &State<N>) -> Option<Quad> {
    let (hx, hy) = (x[0] - m.c0, x[1] - m.c1);
    (hx != 0.0 && hy != 0.0).then(|| Quad(u8::from(hx > 0.0) + 2 * u8::from(hy > 0.0)))
}

/// Whether `at` is a two-fold of plane `i` (checked here, not by the engine) at relative
/// tolerance `rtol`: the state on the plane, and the two fields across it on the state's side
/// of the other plane both tangent to it, their normal components within
/// `max(1e-5, 200 rtol) (1 + ‖f‖∞)` (twice what the engine allows a located exit).
fn is_two_fold<const N: usize>(m: &Affine<N>, i: usize, at: &hybrid::At, rtol: f64) -> bool {
    let x = State::<N>::from_iterator(at.state.iter().copied());
    let o = 1 - i;
    if m.surface(i, at.t, &x).abs() > 1e-7 {
        return false;
    }
    let ho = m.surface(o, at.t, &x);
    let sides: &[u8] = if ho > 0.0 {
        &[1]
    } else if ho < 0.0 {
        &[0]
    } else {
        &[0, 1]
    };
    sides.iter().any(|&s| {
        [0u8, 1].iter().all(|&b| {
            let f = m.field(Quad((s << o) | (b << i)), at.t, &x);
            f[i].abs() <= (200.0 * rtol).max(1e-5) * (1.0 + f.amax())
        })
    })
}

/// A run of one version: the trajectory (to the end, or up to a two-fold it reached, verified
/// by [`is_two_fold`], with the time of the two-fold), with every step on its sides.
fn outcome<const N: usize, Mm>(
    m: &Affine<N>,
    mm: &Mm,
    mode: Mm::Mode,
    quad: impl Fn(Mm::Mode) -> Quad,
    x0: State<N>,
    opts: &Options,
    which: &str,
) -> Result<(Trajectory<Mm::Mode, N>, Option<f64>), TestCaseError>
where
    Mm: Model<N, 2>,
{
    let (traj, fold) = match simulate(mm, mode, 0.0, x0, 4.0, opts) {
        Ok(t) => (t, None),
        Err(f) => match &f.error {
            hybrid::Error::TwoFold { surface, at }
                if is_two_fold(m, surface.index, at, opts.rtol) =>
            {
                let t = at.t;
                (*f.trajectory, Some(t))
            }
            e => return Err(TestCaseError::fail(format!("{which}: {e}"))),
        },
    };
    check_sides(m, &traj, quad)?;
    Ok((traj, fold))
}

/// Both versions from `x0`: no error but at a two-fold (Filippov's continuation there is not
/// unique, a typed error; verified independently), sides kept, the same events and end state
/// (or two-fold).
fn run_case<const N: usize, Mm>(
    m: &Affine<N>,
    mm: &Mm,
    mode_of: impl Fn(Quad) -> Mm::Mode,
    quad: impl Fn(Mm::Mode) -> Quad + Copy,
    x0: State<N>,
    tol: f64,
) -> Result<(), TestCaseError>
where
    Mm: Model<N, 2>,
{
    let Some(q0) = quadrant(m, &x0) else {
        return Ok(());
    };
    let opts = Options::default().rtol(tol).atol(tol);
    let (hand, hand_fold) = outcome(m, m, q0, |q| q, x0, &opts, "hand-written")?;
    let (mac, mac_fold) = outcome(m, mm, mode_of(q0), quad, x0, &opts, "macro")?;
    // At a two-fold the continuation is not unique: where one version stops at one (or
    // passes it, its normal components a rounding above the engine's threshold), the two are
    // compared up to shortly before it.
    let cut = match (hand_fold, mac_fold) {
        (None, None) => f64::INFINITY,
        (a, b) => a.unwrap_or(f64::INFINITY).min(b.unwrap_or(f64::INFINITY)) - 1e-4,
    };
    fn logged<M, const N: usize>(
        traj: &Trajectory<M, N>,
        cut: f64,
    ) -> Vec<(f64, usize, hybrid::EventKind)> {
        traj.events
            .iter()
            .filter(|e| e.t < cut)
            .map(|e| (e.t, e.surface, e.kind))
            .collect()
    }
    let (he, me) = (logged(&hand, cut), logged(&mac, cut));
    let kinds = |events: &[(f64, usize, hybrid::EventKind)]| {
        events.iter().map(|e| (e.1, e.2)).collect::<Vec<_>>()
    };
    prop_assert_eq!(
        kinds(&he),
        kinds(&me),
        "events differ: {:?} vs {:?}",
        he,
        me
    );
    // The versions differ by rounding (the macro's fused Filippov code), which the
    // integration carries like its own error: within 100 tolerances (and 1e-6).
    let close = (100.0 * tol).max(1e-6);
    for (a, b) in he.iter().zip(&me) {
        prop_assert!((a.0 - b.0).abs() <= close, "event times {:?} vs {:?}", a, b);
    }
    if cut == f64::INFINITY {
        let scale = 1.0 + hand.last.x.amax();
        prop_assert!(
            (hand.last.x - mac.last.x).amax() <= close * scale,
            "{:?} vs {:?}",
            hand.last,
            mac.last
        );
    }
    Ok(())
}

fn affine<const N: usize>(linear: bool) -> impl Strategy<Value = Affine<N>> {
    let b = proptest::array::uniform4(proptest::array::uniform::<_, N>(-2.0f64..2.0));
    let a = proptest::array::uniform4(proptest::array::uniform::<_, N>(
        proptest::array::uniform::<_, N>(-1.0f64..1.0),
    ));
    (-1.0f64..1.0, -1.0f64..1.0, b, a).prop_map(move |(c0, c1, b, a)| Affine {
        c0,
        c1,
        b,
        a: if linear { a } else { [[[0.0; N]; N]; 4] },
    })
}

fn start<const N: usize>() -> impl Strategy<Value = State<N>> {
    proptest::array::uniform::<_, N>(-3.0f64..3.0).prop_map(State::<N>::from)
}

fn two_d(m: Affine<2>, x0: State<2>, tol_exp: f64) -> Result<(), TestCaseError> {
    let mm = planes2d(&m);
    let mode_of = |q: Quad| Planes2d::MODES[usize::from(q.0)];
    run_case(&m, &mm, mode_of, quad_of_2d, x0, 10f64.powf(-tol_exp))
}

fn three_d(m: Affine<3>, x0: State<3>, tol_exp: f64) -> Result<(), TestCaseError> {
    agree_3d(&m, x0, 10f64.powf(-tol_exp))
}

/// [`run_case`] for a 3-D system and its `model!` version, at tolerance `tol`.
fn agree_3d(m: &Affine<3>, x0: State<3>, tol: f64) -> Result<(), TestCaseError> {
    let mode_of = |q: Quad| Planes3d::MODES[usize::from(q.0)];
    run_case(m, &planes3d(m), mode_of, quad_of_3d, x0, tol)
}

proptest! {
    // A fixed seed: the same 700 cases each run, so that the open cases (module docs) cannot
    // turn CI red at random; the 20 000-case runs below draw new ones each time.
    #![proptest_config(ProptestConfig {
        cases: 700,
        rng_seed: proptest::test_runner::RngSeed::Fixed(20_261_217),
        ..ProptestConfig::default()
    })]

    #[test]
    fn constant_fields_on_two_planes_in_2d(m in affine::<2>(false), x0 in start::<2>(), e in 6.0f64..11.0) {
        two_d(m, x0, e)?;
    }

    #[test]
    fn affine_fields_on_two_planes_in_2d(m in affine::<2>(true), x0 in start::<2>(), e in 6.0f64..11.0) {
        two_d(m, x0, e)?;
    }

    #[test]
    fn constant_fields_on_two_planes_in_3d(m in affine::<3>(false), x0 in start::<3>(), e in 6.0f64..11.0) {
        three_d(m, x0, e)?;
    }

    #[test]
    fn affine_fields_on_two_planes_in_3d(m in affine::<3>(true), x0 in start::<3>(), e in 6.0f64..11.0) {
        three_d(m, x0, e)?;
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 20_000, ..ProptestConfig::default() })]

    #[test]
    #[ignore = "20 000 cases of each: cargo test --release --test two_planes -- --ignored"]
    fn many_affine_fields_on_two_planes_in_2d(m in affine::<2>(true), x0 in start::<2>(), e in 6.0f64..11.0) {
        two_d(m, x0, e)?;
    }

    #[test]
    #[ignore = "20 000 cases of each: cargo test --release --test two_planes -- --ignored"]
    fn many_affine_fields_on_two_planes_in_3d(m in affine::<3>(true), x0 in start::<3>(), e in 6.0f64..11.0) {
        three_d(m, x0, e)?;
    }
}

/// A spiral around the corner: every field crosses its plane transversally, Q0 → Q1 → Q3 →
/// Q2 → Q0, each turn shorter by a constant factor, so the crossings accumulate at the corner
/// in finite time; Filippov's solution stays there (the fields' convex hull holds 0). Once a
/// crossing happens within `surface_tol` of the other plane the state slides on the
/// intersection.
#[test]
fn a_spiral_into_the_corner_ends_sliding_on_it() {
    let m = Affine::<2> {
        c0: 0.5933224264155887,
        c1: -0.9098430593557503,
        b: [
            [1.8745281392665123, -0.16742345611419784],
            [1.1347866580563886, 1.6018312917004618],
            [-0.401020221222085, -1.064161349297669],
            [-0.7236482906427191, 1.3722287296888926],
        ],
        a: [[[0.0; 2]; 2]; 4],
    };
    let x0 = State::<2>::new(-2.2314348464638494, 0.16105506408143722);
    let traj = simulate(&m, Quad(2), 0.0, x0, 4.0, &Options::default()).unwrap();
    assert!(
        traj.last.motion.slides_on(0) && traj.last.motion.slides_on(1),
        "{:?}",
        traj.last
    );
    assert!((traj.last.x[0] - m.c0).abs() < 1e-9 && (traj.last.x[1] - m.c1).abs() < 1e-9);
    assert!(traj.events.len() < 100, "{}", traj.events.len());
}

/// Sliding down `x = c₀` (between Q2 and Q3, both pressing in) reaches `y = c₁`, below which
/// `x = c₀` repels (Q1 leaves it): the modes beyond do not slide, but the four fields around the
/// corner have a tangent combination, and the motion they all bring back to the corner stays
/// there.
#[test]
fn sliding_into_a_corner_whose_far_side_does_not_slide_stays_there() {
    let m = Affine::<2> {
        c0: 0.52264195839466,
        c1: -0.6318824434204069,
        b: [
            [1.6622750875089571, -0.5626761360378914],
            [1.288762985318857, 0.148630782617992],
            [0.43111532173422296, -1.239015272096971],
            [-1.160759276217402, 1.053625523467697],
        ],
        a: [[[0.0; 2]; 2]; 4],
    };
    let x0 = State::<2>::new(0.18787543557290576, 1.5136718172077437);
    let traj = simulate(&m, Quad(2), 0.0, x0, 4.0, &Options::default()).unwrap();
    assert!(
        traj.last.motion.slides_on(0) && traj.last.motion.slides_on(1),
        "{:?}",
        traj.last
    );
    assert!((traj.last.x[0] - m.c0).abs() < 1e-9 && (traj.last.x[1] - m.c1).abs() < 1e-9);
    check_sides(&m, &traj, |q| q).unwrap();
}

/// Sliding on the intersection of the two planes (3-D, affine fields) reaches the face `λ₁ = 1`,
/// where the two modes on the positive side of `y = c₁` both push away from `x = c₀`: the
/// face's Filippov combination is not a slide. The only motion consistent with the four fields
/// there is Q3's, which moves into its own region; before, the engine alternated between the
/// face and the intersection until the event limit.
#[test]
fn sliding_on_a_corner_whose_exit_face_repels_leaves_in_the_mode_that_moves_away() {
    let m = Affine::<3> {
        c0: 0.38898345628072595,
        c1: -0.8669929732582147,
        b: [
            [0.32143642033662, -1.9996245929523782, 1.1818304429248743],
            [-0.5136353879750017, 1.7814284736167671, -1.2215113335217977],
            [1.7728736135870546, -0.8989674816016779, 1.8269418792672765],
            [-1.9051907455355872, 0.4917579157665397, -0.8262206464401776],
        ],
        a: [
            [
                [-0.7854994861107663, -0.784830447443007, 0.5205892747505432],
                [-0.8539318412774928, 0.4526318499948496, 0.9103282123387968],
                [-0.5109441716019545, 0.7851121192392065, 0.5911011652351623],
            ],
            [
                [
                    0.4000787622152615,
                    -0.11832443709438967,
                    -0.10686546947033282,
                ],
                [
                    -0.20526730097508805,
                    -0.6749778865451976,
                    0.5874555564872679,
                ],
                [
                    -0.9004306582545121,
                    -0.9902658509944817,
                    0.24267441223706654,
                ],
            ],
            [
                [0.6441038641199714, -0.1491007669516231, -0.7820893807846214],
                [
                    0.5834765307107317,
                    -0.08740764929969203,
                    -0.8504940015953821,
                ],
                [
                    0.04731902380378172,
                    -0.4243206926610006,
                    -0.5189671870247576,
                ],
            ],
            [
                [-0.5168803630282635, 0.1797492519842676, 0.8186632867669956],
                [0.31623301915664137, -0.6243631115672437, 0.0978642270702128],
                [0.02464298768296791, 0.21886367223574243, 0.8184173128777659],
            ],
        ],
    };
    let x0 = State::<3>::new(0.5148667426537106, -0.4951943173639082, 0.9961735969347609);
    three_d(m, x0, 9.282116283804033).unwrap();
}

/// Sliding on the intersection (3-D, affine fields) ends where the bilinear weights cease to
/// exist (a fold), with the state a few 1e-9 off `x = c₀`: the motion chosen from the four
/// fields keeps the side it chose, where before the sign of the residue decided and the state
/// then slid 0.3 units past `x = c₀` on the wrong side.
#[test]
fn a_fold_of_the_corner_weights_ends_in_a_motion_that_keeps_its_sides() {
    let m = Affine::<3> {
        c0: -0.09975210789268085,
        c1: -0.5283960751639762,
        b: [
            [-1.2764864788379535, 0.5820445586726546, -1.3809599952193068],
            [
                -0.283483602212657,
                1.0376835119169865,
                -0.027120060626173892,
            ],
            [1.4626445192251114, 1.215767230775732, 1.256381629869276],
            [-1.0654958820350688, 1.578795785083205, -1.7393009504536163],
        ],
        a: [
            [
                [-0.1529545587062091, 0.38960046350415944, 0.6460684173591649],
                [
                    -0.7410878227928333,
                    -0.5947549860550525,
                    -0.42141260020177196,
                ],
                [
                    -0.5834513549263687,
                    -0.8459845856885684,
                    -0.21285714657463295,
                ],
            ],
            [
                [0.7251735181690104, 0.3591937710817399, -0.7922336867330191],
                [0.9870340822747399, 0.9438174924362497, -0.9916533856492631],
                [
                    0.47797155688716564,
                    -0.7477521861960539,
                    -0.25238582121157127,
                ],
            ],
            [
                [0.33622396496729823, -0.1796152880389743, 0.2959077956067353],
                [
                    -0.08230935289562291,
                    0.6306712225891695,
                    -0.8002882754724319,
                ],
                [
                    -0.4918605603904509,
                    -0.26843757891467135,
                    0.23184610631089497,
                ],
            ],
            [
                [0.5433839503539644, -0.21451019520060965, 0.9092708225018862],
                [
                    -0.02395740043398864,
                    -0.2346245881283957,
                    -0.694150204419419,
                ],
                [0.11518665762097458, -0.988452183675133, 0.17950794110715873],
            ],
        ],
    };
    let x0 = State::<3>::new(-0.58639748828704, -0.29689078335954733, 2.866445627428094);
    three_d(m, x0, 8.219062718007285).unwrap();
}

/// Sliding up `x = c₀` between Q0 and Q1 (constant fields) reaches `y = c₁`, where no field
/// combination holds the state on both planes and the only motion consistent with all four
/// fields is Q2's, which moves into its own region. Closed form: Q1 to `x = c₀`, the Filippov
/// slide to the corner, then Q2. Before, the engine alternated between sliding on either plane
/// until the event limit.
#[test]
fn sliding_into_a_corner_that_holds_nothing_leaves_in_the_consistent_mode() {
    let (q0, q1, q2, q3) = (
        [0.02694076040908877, 0.322211032416587],
        [-0.8508290067234285, 1.2474823857775759],
        [-1.582856757883595, 1.7006018969778252],
        [-0.7142607504246863, -1.8562389582849064],
    );
    let m = Affine::<2> {
        c0: 0.05868443491479769,
        c1: 0.2403093510421599,
        b: [q0, q1, q2, q3],
        a: [[[0.0; 2]; 2]; 4],
    };
    let x0 = State::<2>::new(0.6247992205241619, -1.7488707619824955);
    let tol = 10f64.powf(-7.813151068943377);
    let opts = Options::default().rtol(tol).atol(tol);
    let traj = simulate(&m, Quad(1), 0.0, x0, 4.0, &opts).unwrap();
    // In Q1 to x = c₀; the slide's weight of Q0, w = −fx₁/(fx₀ − fx₁), gives its speed up x = c₀.
    let t1 = (x0[0] - m.c0) / -q1[0];
    let y1 = x0[1] + q1[1] * t1;
    let w = -q1[0] / (q0[0] - q1[0]);
    let t2 = t1 + (m.c1 - y1) / (w * q0[1] + (1.0 - w) * q1[1]);
    let kinds: Vec<_> = traj.events.iter().map(|e| (e.surface, e.kind)).collect();
    use hybrid::EventKind::*;
    // Leaving the corner: the slide on x = c₀ ends and y = c₁ is crossed, at one instant.
    let logged = [(0, SlidingStart), (0, SlidingEnd), (1, Crossing)];
    assert_eq!(kinds, logged, "{:?}", traj.events);
    assert_eq!(traj.events[2].t, traj.events[1].t);
    assert!(
        (traj.events[0].t - t1).abs() < 1e-9,
        "{} vs {t1}",
        traj.events[0].t
    );
    assert!(
        (traj.events[1].t - t2).abs() < 1e-9,
        "{} vs {t2}",
        traj.events[1].t
    );
    assert_eq!(traj.last.motion, hybrid::Motion::Mode(Quad(2)));
    let expected = [m.c0 + q2[0] * (4.0 - t2), m.c1 + q2[1] * (4.0 - t2)];
    for (x, e) in traj.last.x.iter().zip(expected) {
        assert!((x - e).abs() < 1e-8, "{:?} vs {expected:?}", traj.last.x);
    }
    check_sides(&m, &traj, |q| q).unwrap();
}

/// Sliding on `y = c₁` (3-D, affine fields) reaches a two-fold: both fields tangent to the
/// plane at once. Before, the exit alternated with a repelling crossing back until the event
/// limit; now both versions end with `Error::TwoFold` there, which the test checks itself
/// ([`is_two_fold`]).
#[test]
fn sliding_into_a_two_fold_is_a_typed_error_at_the_two_fold() {
    let m = Affine::<3> {
        c0: 0.8017853590697899,
        c1: -0.4772261270667464,
        b: [
            [1.5045283692630562, -0.4573567267707679, 0.09125013880371835],
            [0.929475795213702, -1.7360936049123317, 0.9599114342588804],
            [
                -1.6495566774419208,
                -0.4034235204484804,
                -1.4439624461575558,
            ],
            [-0.3525432125191479, -1.170800956250344, 0.8063436363895304],
        ],
        a: [
            [
                [-0.5902594391713114, 0.6357584877166977, -0.9623578883678079],
                [0.357462877850071, -0.8791430162991023, 0.8084006658200913],
                [
                    -0.739744871792481,
                    -0.3075355745844368,
                    -0.06650216592787905,
                ],
            ],
            [
                [-0.7609915490779386, 0.6809799869429229, -0.4976053839653065],
                [
                    -0.31798192465614794,
                    0.028721054774236476,
                    0.7106376903069753,
                ],
                [
                    -0.17640064940790334,
                    0.24676465042318996,
                    -0.4538394496208189,
                ],
            ],
            [
                [
                    -0.48156779852916465,
                    0.3901439909429434,
                    -0.4591329049618831,
                ],
                [
                    0.6709175156775689,
                    0.04463140452726999,
                    -0.18418143431817824,
                ],
                [0.4213182505837856, 0.7773424090056611, 0.8084404632112405],
            ],
            [
                [0.5510602042419657, -0.5211477901037858, -0.8160593343851299],
                [
                    -0.8319977065389386,
                    -0.12591246830206893,
                    -0.8812114956698673,
                ],
                [
                    0.7698210608378109,
                    -0.40681418994071294,
                    -0.9951315107714049,
                ],
            ],
        ],
    };
    let x0 = State::<3>::new(
        -0.19731166824022317,
        -0.47266347459994584,
        0.04404050754919098,
    );
    let tol = 10f64.powf(-7.912148464760168);
    let opts = Options::default().rtol(tol).atol(tol);
    let q0 = quadrant(&m, &x0).unwrap();
    let (_, fold) = outcome(&m, &m, q0, |q| q, x0, &opts, "hand-written").unwrap();
    let fold = fold.expect("a two-fold");
    assert!((fold - 1.2527122).abs() < 1e-6, "{fold}");
    three_d(m, x0, 7.912148464760168).unwrap();
}

/// The fields of the four quadrants at `x`.
fn fields_at<const N: usize>(m: &Affine<N>, x: &State<N>) -> [State<N>; 4] {
    [0u8, 1, 2, 3].map(|q| m.field(Quad(q), 0.0, x))
}

/// The rate across plane `o` of Filippov sliding on plane `j` between the fields `f_minus`
/// (below `j`) and `f_plus` (above): `w f⁻_o + (1 − w) f⁺_o`, `w = f⁺_j / (f⁺_j − f⁻_j)`.
fn slide_rate<const N: usize>(f_minus: &State<N>, f_plus: &State<N>, j: usize) -> f64 {
    let o = 1 - j;
    let w = f_plus[j] / (f_plus[j] - f_minus[j]);
    w * f_minus[o] + (1.0 - w) * f_plus[o]
}

/// Both versions from `x0` at tolerance `tol` (as the property runs them), and the
/// hand-written trajectory.
fn both_3d(m: &Affine<3>, x0: State<3>, tol: f64) -> Trajectory<Quad, 3> {
    agree_3d(m, x0, tol).unwrap();
    let opts = Options::default().rtol(tol).atol(tol);
    simulate(m, quadrant(m, &x0).unwrap(), 0.0, x0, 4.0, &opts).unwrap()
}

/// Sliding on the intersection (3-D, affine fields) ends tangentially, at a point where the
/// Newton correction within Filippov's set is singular. The engine projects orthogonally onto
/// the planes instead: before, that correction moved the state `1.1e-5` along the
/// intersection within `1.2e-8` in time, and the two versions parted by that much. Now no
/// step moves the state faster than the fastest of the four fields (twice it, for margin),
/// which every Filippov solution obeys.
#[test]
fn a_tangential_exit_from_the_corner_does_not_move_the_state_along_it() {
    let m = Affine::<3> {
        c0: 0.0,
        c1: -0.595375904774254,
        b: [
            [0.0, 1.4188613578667193, 0.9466215112266596],
            [-1.3462851701217566, 1.7252871334141813, -1.183615209281987],
            [1.39497938537815, -1.9495416553720712, 1.6809074714536278],
            [1.3204156850810105, 0.0, -0.0592955603814822],
        ],
        a: [
            [
                [
                    -0.8307076696854646,
                    -0.8736748371984783,
                    -0.2643569195356132,
                ],
                [-0.547522724368741, 0.949375861459471, 0.3705984042697047],
                [0.3114528260113288, 0.4061483644670219, -0.9815827379067037],
            ],
            [
                [0.0, 0.0, 0.37429034798877825],
                [0.0, 0.9700303735910046, -0.8774733280726993],
                [0.0, 0.5767441973449746, 0.07041711338004382],
            ],
            [
                [
                    0.23660257819631442,
                    -0.8524287664694912,
                    0.015108765336810579,
                ],
                [0.6167671198802843, 0.5320098803029732, 0.1558570597182629],
                [
                    -0.3896515898701478,
                    -0.1531808058777453,
                    -0.9913702539695638,
                ],
            ],
            [
                [0.0, 0.882028682951592, -0.7647696757397986],
                [0.0, -0.3701528217418191, -0.10764561784817013],
                [0.0, 0.0, 0.0],
            ],
        ],
    };
    let x0 = State::<3>::new(-1.5911826856142977, 0.0, 1.1554008830467162);
    let traj = both_3d(&m, x0, 10f64.powf(-9.033288728258203));
    assert!(traj
        .events
        .iter()
        .any(|e| e.kind == hybrid::EventKind::SlidingEnd));
    for w in traj.steps.windows(2) {
        let speed = fields_at(&m, &w[1].x)
            .iter()
            .chain(fields_at(&m, &w[0].x).iter())
            .fold(0.0f64, |s, f| s.max(f.amax()));
        let moved = (w[1].x - w[0].x).amax();
        assert!(
            moved <= 2.0 * speed * (w[1].t - w[0].t) + 1e-12,
            "{moved:e} in {:e} at {:?}",
            w[1].t - w[0].t,
            w[1]
        );
    }
}

/// Sliding on the intersection reaches the face `λ₀ = 0`, but there the face's slide (on
/// `y = c₁` between Q0 and Q2) turns back into `x = c₀`: its rate across the plane passes zero
/// from below to above. It is no way out (before, the engine alternated between it and the
/// intersection until the event limit); the motion consistent with the four fields is Q1's,
/// a constant field, so `x(4) = x_e + b₁ (4 − t_e)` from the exit `(t_e, x_e)`, which lies
/// where the face's slide is tangent to `x = c₀`.
#[test]
fn a_face_slide_that_turns_back_into_the_corner_is_no_way_out() {
    let m = Affine::<3> {
        c0: 0.6426048255094574,
        c1: -0.7938664004330621,
        b: [
            [-1.0633951532374153, 1.2787565330587098, 0.0],
            [1.976773009362321, -1.3551708031295377, 0.0],
            [1.8900633735766523, -1.970774413679448, -0.5200182085219041],
            [-1.7443628328046474, 0.0, 0.0],
        ],
        a: [
            [
                [0.0, -0.44643887978836216, 0.0],
                [0.0, 0.445328991811261, 0.0],
                [0.0, -0.6261251697569586, 0.0],
            ],
            [[0.0; 3]; 3],
            [
                [0.0, -0.5275824241189622, 0.0],
                [-0.7103508638795004, 0.8549406042312407, 0.8044684095933738],
                [0.39856187589083414, -0.5359957122035296, -0.979494264749429],
            ],
            [
                [0.0, 0.0, 0.47480002725104387],
                [0.11018082939309433, 0.0, 0.0],
                [0.0, 0.0, 0.0],
            ],
        ],
    };
    let x0 = State::<3>::new(-0.6149749745334507, 1.9541725842130804, 0.0);
    let traj = both_3d(&m, x0, 10f64.powf(-7.859797025480264));
    assert_eq!(traj.last.motion, hybrid::Motion::Mode(Quad(1)));
    let n = traj.events.len();
    let (e0, e1) = (&traj.events[n - 2], &traj.events[n - 1]);
    assert!(
        e0.kind == hybrid::EventKind::SlidingEnd && e1.kind == hybrid::EventKind::SlidingEnd,
        "{:?}",
        traj.events
    );
    assert_eq!((e0.surface, e1.surface, e0.t), (0, 1, e1.t));
    let f = fields_at(&m, &e0.x);
    assert!(
        slide_rate(&f[0], &f[2], 1).abs() < 1e-6,
        "{}",
        slide_rate(&f[0], &f[2], 1)
    );
    let expected = e0.x + State::<3>::from(m.b[1]) * (4.0 - e0.t);
    assert!((traj.last.x - expected).amax() < 1e-9, "{:?}", traj.last);
}

/// Sliding on the intersection reaches the face `λ₁ = 0` where the face's slide (on `x = c₀`
/// between Q0 and Q1) does leave `y = c₁`: its rate across it is the location's residue,
/// `+3e-8`, pointing back, but it passes zero from above to below. The motion continues on
/// that slide (a test by the rate's sign alone takes it for a return, and finds no way out:
/// `IntersectionSliding`). The exit lies where that slide is tangent to `y = c₁`, and the
/// state stays on `x = c₀` below `y = c₁`.
#[test]
fn a_face_slide_that_leaves_to_second_order_continues_the_motion() {
    let m = Affine::<3> {
        c0: 0.4902209359304146,
        c1: 0.0,
        b: [
            [0.0, 1.8228176725692637, 0.0],
            [-1.6145678748826702, 1.7258115369815321, 0.0],
            [-1.927109517727466, 0.0, -1.4781820942153716],
            [-1.5925245988368133, 0.0, 0.0],
        ],
        a: [
            [
                [-0.8128197029625497, 0.0, -0.4536113753953354],
                [0.4068500937469997, 0.0, 0.3904050760399543],
                [0.0, 0.0, 0.7532319595627729],
            ],
            [[0.0, 0.0, 0.964912361572079], [0.0; 3], [0.0; 3]],
            [
                [0.0, 0.0, -0.1154483604196224],
                [0.0, 0.0, 0.1688012304543685],
                [0.0; 3],
            ],
            [[0.0; 3]; 3],
        ],
    };
    let x0 = State::<3>::new(0.0, -0.579290571370182, 0.0);
    let traj = both_3d(&m, x0, 1e-6);
    let slide = hybrid::Motion::Filippov(hybrid::Slide {
        surface: 0,
        alpha: Quad(0),
        beta: Quad(1),
        alpha_side: hybrid::Side::Negative,
    });
    assert_eq!(traj.last.motion, slide, "{:?}", traj.events);
    let exit = traj.events.last().unwrap();
    assert_eq!(
        (exit.kind, exit.surface),
        (hybrid::EventKind::SlidingEnd, 1)
    );
    let f = fields_at(&m, &exit.x);
    assert!(
        slide_rate(&f[0], &f[1], 0).abs() < 1e-6,
        "{}",
        slide_rate(&f[0], &f[1], 0)
    );
    assert!((traj.last.x[0] - m.c0).abs() < 1e-12 && traj.last.x[1] < m.c1);
}

/// On the intersection `x = c₀`, `y = c₁` at height `z`: the bilinear weights `λ` solving
/// `Σ_c w_c(λ) f_c · e_j = 0` (`j = 0, 1`), by Newton's method from `l` (difference
/// Jacobian), and the velocity `v_z = Σ_c w_c(λ) f_c · e_z` (written here, not the engine's).
fn corner_weights(m: &Affine<3>, z: f64, mut l: [f64; 2]) -> ([f64; 2], f64) {
    let f = fields_at(m, &State::<3>::new(m.c0, m.c1, z));
    let w = |l: [f64; 2]| {
        [
            (1.0 - l[0]) * (1.0 - l[1]),
            l[0] * (1.0 - l[1]),
            (1.0 - l[0]) * l[1],
            l[0] * l[1],
        ]
    };
    let g = |l: [f64; 2], j: usize| (0..4).map(|c| w(l)[c] * f[c][j]).sum::<f64>();
    for _ in 0..30 {
        let (g0, g1) = (g(l, 0), g(l, 1));
        let d = |j: usize, i: usize| {
            let e = 1e-7;
            let mut p = l;
            p[i] += e;
            (g(p, j) - g(l, j)) / e
        };
        let [d00, d01, d10, d11] = [d(0, 0), d(0, 1), d(1, 0), d(1, 1)];
        let det = d00 * d11 - d01 * d10;
        l[0] -= (g0 * d11 - g1 * d01) / det;
        l[1] -= (g1 * d00 - g0 * d10) / det;
    }
    (l, (0..4).map(|c| w(l)[c] * f[c][2]).sum::<f64>())
}

/// On the intersection two solutions for the weights lie in the square past `z* ≈ −1.7866`:
/// the one the motion follows (moving down in `z`) and another whose velocity moves up. The
/// motion keeps its own branch. Before, the nearer-to-the-square choice jumped between them at
/// `z*` and the steps crawled there until the step limit (10 million steps). `z(4)` is checked
/// against an integration written here: the bilinear weights by Newton's method continued from
/// step to step, classic RK4 on `z' = v_z` from the start of the sliding.
#[test]
fn sliding_on_the_intersection_keeps_its_branch_of_weights() {
    let m = Affine::<3> {
        c0: 0.7592176998305507,
        c1: 0.11357361716665704,
        b: [
            [1.243218473259911, 0.9597657335051215, -1.8466667585225047],
            [-1.8798983572236345, 1.8021425843125076, 1.7513662305762097],
            [0.17096750636529867, -0.8730830521000481, -1.877818514889137],
            [
                -0.9268964296692346,
                -0.37292019138172217,
                1.5720445758707275,
            ],
        ],
        a: [
            [
                [0.6759050787485961, -0.9509178034863008, 0.10935171518212083],
                [0.05060977478240636, 0.1858622973239883, 0.5496499691534908],
                [-0.29018857650020036, 0.8739299817117481, 0.9189851548290104],
            ],
            [
                [
                    -0.899902499501603,
                    0.20280100381392252,
                    -0.031025091257211423,
                ],
                [
                    -0.1500389730239171,
                    -0.648671750603818,
                    -0.49354676055137703,
                ],
                [0.862348826077048, 0.36973927137630613, -0.4080331853439463],
            ],
            [
                [
                    0.32298678146290216,
                    -0.09269439279101532,
                    0.04077893960011192,
                ],
                [-0.8580395729824413, -0.9688712453302744, 0.8891616530489237],
                [
                    -0.5269127691096864,
                    -0.32993045529075093,
                    -0.8451445514545635,
                ],
            ],
            [
                [-0.4715031466695119, -0.362716033761197, -0.7132480563945316],
                [-0.3731829159116953, 0.7875157758318327, -0.598097750158542],
                [0.829767766604927, -0.36052656996195087, 0.49403069330212657],
            ],
        ],
    };
    let x0 = State::<3>::new(0.5961281258031317, 1.261835578186024, 2.0013480868611957);
    let traj = both_3d(&m, x0, 10f64.powf(-10.859790843438105));
    assert!(traj.stats.steps_accepted < 2_000, "{:?}", traj.stats);
    let start = traj
        .events
        .iter()
        .find(|e| e.kind == hybrid::EventKind::SlidingStart && e.after.codimension() == 2)
        .unwrap();
    assert!(traj.last.motion.codimension() == 2, "{:?}", traj.last);
    let weights = |z: f64, l: [f64; 2]| corner_weights(&m, z, l);
    let (mut l, _) = weights(start.x[2], [0.5, 0.5]);
    assert!(l.iter().all(|v| (0.0..=1.0).contains(v)), "{l:?}");
    let steps = 20_000;
    let h = (4.0 - start.t) / f64::from(steps);
    let mut z = start.x[2];
    for _ in 0..steps {
        let (l1, k1) = weights(z, l);
        let (_, k2) = weights(z + 0.5 * h * k1, l1);
        let (_, k3) = weights(z + 0.5 * h * k2, l1);
        let (l4, k4) = weights(z + h * k3, l1);
        z += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
        l = l4;
    }
    assert!(
        (traj.last.x[2] - z).abs() < 1e-8,
        "{} vs {z}",
        traj.last.x[2]
    );
}

/// A flow exactly along the plane `x = 0` (Q0's field `(0, 1)`, from `(0, −1)`) reaches the
/// corner at `t = 1`. On the plane the sign of `h` says nothing; the side is Q0's own, so at
/// the corner the crossing of `x = 0` that Q2's field `(1, 1)` makes is seen, and the motion
/// consistent with all four fields is Q3's `(2, 1)`: `x(2) = (2, 1)`. Before, the side was
/// taken as positive, the motion went on in Q2 to the right of the plane and ended at `(1, 1)`.
#[test]
fn a_flow_along_a_plane_keeps_the_side_of_its_mode() {
    let m = Affine::<2> {
        c0: 0.0,
        c1: 0.0,
        b: [[0.0, 1.0], [0.0, 1.0], [1.0, 1.0], [2.0, 1.0]],
        a: [[[0.0; 2]; 2]; 4],
    };
    let x0 = State::<2>::new(0.0, -1.0);
    let hand = simulate(&m, Quad(0), 0.0, x0, 2.0, &Options::default()).unwrap();
    let mac = simulate(
        &planes2d(&m),
        Planes2d::MODES[0],
        0.0,
        x0,
        2.0,
        &Options::default(),
    )
    .unwrap();
    assert_eq!(
        hand.last.motion,
        hybrid::Motion::Mode(Quad(3)),
        "{:?}",
        hand.events
    );
    assert_eq!(quad_of_2d(mac.last.motion.base_mode()), Quad(3));
    for last in [hand.last.x, mac.last.x] {
        assert!((last - State::<2>::new(2.0, 1.0)).amax() < 1e-12, "{last}");
    }
    check_sides(&m, &hand, |q| q).unwrap();
}

/// The times of a trajectory's events.
fn event_times<M, const N: usize>(traj: &Trajectory<M, N>) -> Vec<f64> {
    traj.events.iter().map(|e| e.t).collect()
}

/// Sliding on the intersection ends at a fold of its weights again and again (slide on
/// `y = c₁`, back onto `x = c₀`, the intersection, the fold; twenty cycles of 0.05, 45
/// events). Each cycle leaves from the same point. The velocity behaves as `√(t_fold − t)`
/// there; steps that came within their own length of the fold had error estimates a hundred
/// times below their errors, and at `tol = 1e-6` the event times were `6.6e-4` off a run at
/// `1e-12` (`1.9e-7` at `1e-10`), the versions `7.4e-4` apart. Steps towards a fold now end a
/// quarter of the way to it. Checked: at five tolerances every event time of both versions is
/// within `100 tol` of the run at `1e-12` (measured: at most `24 tol`; the `1e-12` run is
/// itself within `5e-11` of one at `1e-13`), and the versions agree (`--nocapture` prints
/// the figures). One case in about 400 000 of the 3-D affine property.
#[test]
fn repeated_fold_exits_keep_the_accuracy_of_the_tolerance() {
    let m = Affine::<3> {
        c0: 0.5780257745838189,
        c1: -0.8959081631267282,
        b: [
            [-1.1686564064733889, 1.1240941717952726, 0.3583890970632344],
            [-1.1767348207974924, 0.5006979927360773, -1.7836504148117738],
            [1.5951211986798766, 1.3493288828890166, -1.987764470761649],
            [-1.9832307300707521, 1.8804872901193994, 0.0],
        ],
        a: [
            [
                [
                    -0.5177856210243391,
                    -0.41634582188366237,
                    0.07078574892897005,
                ],
                [0.6376226177975951, -0.4043018024176448, 0.3977543613860019],
                [0.0, 0.8344714868891064, -0.7461781702753247],
            ],
            [
                [-0.7324491743079201, 0.8643873613909734, 0.776338303553986],
                [
                    0.6697374193705046,
                    -0.41432829474789273,
                    -0.13960021554856528,
                ],
                [0.0, 0.0, 0.6177584088223912],
            ],
            [
                [
                    -0.9970646052990282,
                    -0.2801937629511319,
                    -0.8744696072272496,
                ],
                [0.9441158697292146, 0.3562329568770905, 0.8186919046541057],
                [0.0, 0.0, 0.5985003124570957],
            ],
            [
                [-0.6094628804918062, 0.5627959906046394, -0.5720806168845959],
                [
                    -0.43713486969672977,
                    -0.7031920936126769,
                    0.6169334152054164,
                ],
                [0.0, 0.0, 0.0],
            ],
        ],
    };
    let x0 = State::<3>::new(0.0, -0.5387965167316813, -2.1240840978840536);
    // The figures in BENCHMARKS.md (seventh session): event times of each version against a
    // run at 1e-12, and between the versions (`--nocapture`).
    let q0 = quadrant(&m, &x0).unwrap();
    let times = |tol: f64, hand: bool| -> Vec<f64> {
        let opts = Options::default().rtol(tol).atol(tol);
        if hand {
            event_times(&simulate(&m, q0, 0.0, x0, 4.0, &opts).unwrap())
        } else {
            let mode = Planes3d::MODES[usize::from(q0.0)];
            event_times(&simulate(&planes3d(&m), mode, 0.0, x0, 4.0, &opts).unwrap())
        }
    };
    let apart = |a: &[f64], b: &[f64]| {
        a.iter()
            .zip(b)
            .fold(0.0f64, |d, (x, y)| d.max((x - y).abs()))
    };
    let reference = times(1e-12, true);
    for tol in [1e-6, 1e-7, 1e-8, 1e-9, 1e-10] {
        let (hand, mac) = (times(tol, true), times(tol, false));
        assert_eq!(hand.len(), reference.len());
        assert_eq!(mac.len(), reference.len());
        let (h, m) = (apart(&hand, &reference), apart(&mac, &reference));
        println!(
            "tol {tol:e}: hand {h:.1e}, macro {m:.1e} from the reference; versions {:.1e} apart",
            apart(&hand, &mac)
        );
        assert!(
            h <= 100.0 * tol && m <= 100.0 * tol,
            "tol {tol:e}: {h:e}, {m:e}"
        );
    }
    both_3d(&m, x0, 1e-6);
}

/// Both versions from `x0` end with `Error::TwoFold` at a point the test confirms itself.
fn ends_at_a_two_fold(m: &Affine<3>, x0: State<3>, tol: f64) {
    let opts = Options::default().rtol(tol).atol(tol);
    let q0 = quadrant(m, &x0).unwrap();
    let hand = simulate(m, q0, 0.0, x0, 4.0, &opts).unwrap_err();
    let mac = simulate(
        &planes3d(m),
        Planes3d::MODES[usize::from(q0.0)],
        0.0,
        x0,
        4.0,
        &opts,
    )
    .unwrap_err();
    for e in [hand.error, mac.error] {
        match e {
            hybrid::Error::TwoFold { surface, at } => {
                assert!(is_two_fold(m, surface.index, &at, opts.rtol))
            }
            e => panic!("{e}"),
        }
    }
}

/// A slide on `x = c₀` ends where Q3's normal component vanishes, near a two-fold (Q2's is
/// `4e-6`). Q3's field then curves back into the plane: the crossing it makes there is
/// decided at second order, and Q2 presses back, so the slide starts again (before, the
/// first-order sign of Q3's rounding made it a repelling surface, a hundred times at one
/// instant). It reaches the two-fold `5e-6` later.
#[test]
fn a_slide_whose_exit_curves_back_slides_again_up_to_the_two_fold() {
    let m = Affine::<3> {
        c0: 0.9261964218735869,
        c1: 0.0,
        b: [
            [0.0, 0.0, 0.0],
            [0.0, 0.0, 0.0],
            [
                0.46015911990031194,
                -0.6888966184796381,
                0.27947925602288926,
            ],
            [1.7647732396357896, 0.0, -1.7258640223531272],
        ],
        a: [
            [[0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]],
            [[0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]],
            [
                [
                    -0.3014059908704844,
                    0.04207113170076627,
                    0.25617707854867594,
                ],
                [0.0, -0.8117439418586548, 0.0],
                [-0.5001538945266586, 0.0, -0.5851762670032895],
            ],
            [
                [
                    -0.08752162403803451,
                    -0.7196728893325313,
                    -0.37448311805315726,
                ],
                [0.6227639315498271, 0.05505634680805165, -0.5677416817348078],
                [-0.5839586810585723, 0.2640432387280649, 0.0],
            ],
        ],
    };
    ends_at_a_two_fold(
        &m,
        State::<3>::new(1.4024121301327075, 2.4088172234461904, 1.6206201544445442),
        10f64.powf(-6.476367203338962),
    );
}

/// A slide on `y = c₁` approaches a two-fold where `fβn − fαn` vanishes with both normal
/// components, and the sliding velocity is `0/0` at a stage point: `Error::TwoFold` there, not
/// a non-finite field.
#[test]
fn a_sliding_velocity_that_is_zero_over_zero_is_a_two_fold() {
    let m = Affine::<3> {
        c0: 0.0,
        c1: -0.8329439890692465,
        b: [
            [0.0, 0.0, 0.0],
            [-1.1088284070616903, 0.2743894858972901, -1.7301478138592803],
            [0.0, 0.0, 0.0],
            [-1.111432634613826, 0.515501351542861, 1.0905655634507727],
        ],
        a: [
            [[0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]],
            [
                [-0.72363484840489, 0.9836180937136683, -0.5271523459972711],
                [
                    0.7110554188920005,
                    -0.6440578450625526,
                    -0.18865647322602835,
                ],
                [
                    -0.5237465570380749,
                    -0.9204140327878797,
                    -0.7572973266633797,
                ],
            ],
            [[0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]],
            [
                [
                    0.9682592664638906,
                    -0.17356697972471563,
                    0.030667002405651008,
                ],
                [
                    -0.9559589302909202,
                    -0.9294243297700472,
                    -0.23601965615919582,
                ],
                [0.9046442347779415, -0.1004831747751859, 0.8305833267435899],
            ],
        ],
    };
    ends_at_a_two_fold(
        &m,
        State::<3>::new(2.9362019779347266, -1.5530456222761193, 1.4032991977263745),
        10f64.powf(-9.069199837222346),
    );
}

/// A slide on `x = c₀` ends where Q0's normal component vanishes, next to a two-fold (Q1's
/// normal component is `9e-6`, above the engine's `10⁻⁶ ‖f‖` threshold). Q0 grazes the plane
/// and crosses it again within the event tolerance (its rate `−3e-13`, its curvature pushing
/// on), so the next step finds the crossing at its start, where Q0's normal component still
/// points back. Q1 pushes back: a slide, not the "repelling" surface it was taken for, which
/// alternated with Q1 crossing back at one instant until the event limit. Both versions end
/// at the two-fold or complete.
#[test]
fn a_tangential_exit_next_to_a_two_fold_does_not_alternate() {
    let m = Affine::<3> {
        c0: -0.011461448631181426,
        c1: -0.2813087680745904,
        b: [
            [
                -0.6374809327733044,
                -0.013028126055678223,
                -0.2754947764177299,
            ],
            [
                -1.6941002288423392,
                -1.3694927009276388,
                0.23382576740529293,
            ],
            [1.3948112850371344, -1.9981394903544896, 1.781375667953249],
            [-1.551034418000724, -1.2104523908643974, 1.403544507331584],
        ],
        a: [
            [
                [
                    -0.04826247849720058,
                    0.9556380225517536,
                    -0.9315909569205415,
                ],
                [0.8657671690456507, 0.17770411653769527, 0.3169732384226277],
                [
                    -0.39201024650190236,
                    0.23673552370945075,
                    0.5171389284479654,
                ],
            ],
            [
                [
                    -0.21249032718471264,
                    0.013659696477752531,
                    -0.606881589668554,
                ],
                [0.38846097820188263, -0.7412948560872489, 0.8207909220225607],
                [
                    -0.4483191436361174,
                    -0.1091867647792377,
                    -0.0010271779917697648,
                ],
            ],
            [
                [0.0, -0.7658393422625123, 0.1034574763769169],
                [
                    -0.5224599054443533,
                    -0.8320862638863028,
                    0.47858249840658657,
                ],
                [
                    -0.6835660991457613,
                    0.10811709495624282,
                    -0.9607910695044661,
                ],
            ],
            [
                [0.412131595212412, 0.0, 0.826868334933589],
                [0.9737843277910668, 0.0, 0.8947957590075796],
                [-0.9921757011395951, 0.0, -0.8519300892496223],
            ],
        ],
    };
    let x0 = State::<3>::new(0.0, 1.1946715681763738, -2.9525960235778372);
    agree_3d(&m, x0, 10f64.powf(-6.455579500320164)).unwrap();
}

/// Sliding on the intersection ends (t ≈ 3.0884) in Q0, with the state `1.7e-13` and
/// `8.8e-13` behind the planes on Q1's and Q2's sides (the projection's residue, below its
/// threshold). The corner chose Q0, whose field moves into its own quadrant, so that exit is
/// the last event. Before, `settle` took the sides from the signs of `h`, the first step found
/// Q0 "crossing" plane 1, and the hand-written version logged a repelling surface into Q1 and
/// a crossing back `5e-11` later, which the macro version did not (found by the 20 000-case
/// runs on 2026-12-17).
#[test]
fn a_corner_exit_logs_no_spurious_repelling_pair() {
    let m = Affine::<3> {
        c0: 0.3351674944278068,
        c1: 0.6256569167886664,
        b: [
            [1.2444931949126103, 1.5566537629016517, 1.8803505199302193],
            [-0.8744172189002682, -0.3831894921104877, 0.8831980014883333],
            [
                0.9004818937812075,
                -1.3788697449373262,
                -0.36611339687917016,
            ],
            [
                -0.5304167445380983,
                -1.7685581474107013,
                0.08913503860222306,
            ],
        ],
        a: [
            [
                [
                    -0.06540840699662182,
                    0.39942109413221083,
                    -0.936225180371117,
                ],
                [
                    -0.08448546001466475,
                    -0.9428232141421384,
                    -0.6066923567051441,
                ],
                [
                    0.0029417896291598837,
                    0.4334003831480642,
                    0.9488697879001748,
                ],
            ],
            [
                [
                    -0.0042597488746139904,
                    -0.04777150741806037,
                    0.6384053813795448,
                ],
                [
                    0.41356997520989247,
                    0.20134402497523723,
                    0.43292477415347697,
                ],
                [0.3163147059184946, -0.940006876573441, -0.8028402084489273],
            ],
            [
                [0.611205775854724, -0.8550947462992076, -0.45901789015167865],
                [0.5998971546231745, -0.28760831260852177, 0.2076637671941797],
                [-0.30278424981176216, 0.7060246175919743, 0.9164072272133664],
            ],
            [
                [
                    0.5779037387443017,
                    -0.05484805308103831,
                    -0.7761089811313772,
                ],
                [-0.34564935356821824, 0.9309350858065538, 0.544573017631417],
                [0.40695152369546794, 0.7960422722798666, -0.6674528222442563],
            ],
        ],
    };
    let x0 = State::<3>::new(0.07766447798244519, 2.927183572302404, -0.958603956924377);
    let tol = 10f64.powf(-7.67073584336984);
    agree_3d(&m, x0, tol).unwrap();
    let opts = Options::default().rtol(tol).atol(tol);
    let hand = simulate(&m, quadrant(&m, &x0).unwrap(), 0.0, x0, 4.0, &opts).unwrap();
    // Slide on y = c₁, the intersection, and its two ends: nothing after.
    assert_eq!(hand.events.len(), 4, "{:?}", hand.events);
    let last = &hand.events[3];
    assert_eq!(
        last.kind,
        hybrid::EventKind::SlidingEnd,
        "{:?}",
        hand.events
    );
    assert_eq!(last.after, hybrid::Motion::Mode(Quad(0)));
}

/// A slide on `y = c₁` runs into a two-fold (both fields tangent to the plane), which every
/// tolerance from `1e-8` to `1e-12` reports as `Error::TwoFold` at t = 3.4582232. At
/// `tol = 2.3e-7` the integration's error, amplified by the sliding velocity's `0/0` near the
/// two-fold, brings the slide to β's fold line `1e-5` away from it, where α's normal component
/// is `2.4e-5` (hand-written) or `1e-5` (macro) of the field. The two-fold test took `1e-6`
/// whatever the tolerance, so both ended the slide as a plain exit, `4.2e-5` apart in time
/// (180 tol; found by the 20 000-case runs on 2026-12-18, about one case in a million, the
/// same on 1bc0988). At a located exit it now allows `100 rtol` (`2.3e-5` here): the macro
/// version reports the two-fold, and the versions are compared up to shortly before it (the
/// hand-written one, a hair above, passes it, one of the continuations). At `1e-8` both
/// report it.
#[test]
fn a_slide_into_a_two_fold_is_compared_up_to_it_at_loose_tolerance() {
    let m = Affine::<3> {
        c0: 0.0,
        c1: 0.3892284379393179,
        b: [
            [0.0, 0.0, 0.0],
            [-1.7168076565599963, 1.8259757600674713, 1.9896855112587644],
            [0.0, 0.0, 0.0],
            [1.5311730983507568, 0.9180449575071411, -0.6843678290427787],
        ],
        a: [
            [[0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]],
            [
                [-0.5373337706611824, -0.5040424013929352, 0.6388484203801619],
                [
                    -0.34743739230474147,
                    -0.7121984020581298,
                    -0.26527364477172355,
                ],
                [-0.16336008490501447, -0.633969357138497, 0.8388392978173675],
            ],
            [[0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]],
            [
                [
                    -0.5565628715735574,
                    0.6781207695107947,
                    -0.061595120695289586,
                ],
                [-0.6267742456733398, -0.4841400287292701, 0.1638816666584373],
                [
                    0.19549821009160187,
                    0.11504460318981877,
                    -0.16589863877344085,
                ],
            ],
        ],
    };
    let x0 = State::<3>::new(1.7962318359302574, 0.9865183554953687, 1.83775958052566);
    agree_3d(&m, x0, 10f64.powf(-6.638593547872545)).unwrap();
    agree_3d(&m, x0, 1e-8).unwrap();
    ends_at_a_two_fold(&m, x0, 1e-8);
}

/// Sliding on the intersection comes to rest `4.3e-9` before a fold of its weights: on the
/// branch it follows `v_z` falls to zero at `z* ≈ −1.4573825614`, while the weights cease to
/// exist at `z_f ≈ −1.4573825657`. From `1e-9` on, both versions rest at `z*` (found here by
/// bisection on `v_z` from Newton weights, [`corner_weights`]). At looser tolerances the
/// state's error exceeds the gap: a run steps past the fold, leaves (the slide on `y = c₁`
/// returns to the intersection `1.5e-3` higher up), and repeats that cycle, each version at
/// its own times. That is the resolution of the tolerance, not a defect the engine could
/// remove; the 20 000-case runs find such cases about once in a million (2026-12-18).
#[test]
fn a_rest_point_just_before_a_fold_is_kept_at_tight_tolerance() {
    let m = Affine::<3> {
        c0: -0.23165650957152892,
        c1: 0.845091417676528,
        b: [
            [-0.22516512436851818, 1.637653225700555, -1.2353144453165836],
            [
                -0.9690880492214093,
                -1.4417473613175136,
                -0.8319617588405399,
            ],
            [1.4766242346270329, -1.1614864381339953, 1.1295517901050773],
            [1.06616352186487, -0.8141873634597694, 1.0202530873368236],
        ],
        a: [
            [
                [-0.8903760355631831, 0.36356867775911594, 0.5974147071271368],
                [-0.9610910969133044, 0.5035085095723002, 0.9886264932988904],
                [
                    -0.6451758260701008,
                    0.16976060834561638,
                    -0.45245246762003316,
                ],
            ],
            [
                [0.41965459383834175, 0.840162284190736, -0.10456462126727441],
                [-0.835986527231203, 0.8385565432623946, 0.742916946719365],
                [0.10382868679980589, -0.880239681877648, 0.18826926585777354],
            ],
            [
                [
                    -0.9507557637910311,
                    -0.4609504630219796,
                    0.21478354444241118,
                ],
                [0.44815523963939397, 0.37988243095454927, 0.3440805266816173],
                [
                    0.06167377390489582,
                    0.18069352732828708,
                    0.47338542453002974,
                ],
            ],
            [
                [-0.394844251974237, -0.3745444019737806, -0.9127112759963579],
                [
                    0.9197239994463908,
                    0.030528540055023853,
                    -0.9524762333628332,
                ],
                [0.0, -0.9118896665827451, 0.22111965931591687],
            ],
        ],
    };
    let x0 = State::<3>::new(-1.3618967446892638, 1.539411569903926, -0.47035620567062486);
    // z* by bisection on v_z between a point just above the fold (`7e-10`) and one well
    // above it, the weights continued from one on the branch.
    let l = corner_weights(&m, -1.457382, [0.0222, 0.36]).0;
    let (mut lo, mut hi) = (-1.457382565, -1.457382);
    assert!(corner_weights(&m, lo, l).1 > 0.0 && corner_weights(&m, hi, l).1 < 0.0);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if corner_weights(&m, mid, l).1 < 0.0 {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    let z_rest = hi;
    assert!((z_rest + 1.4573825614).abs() < 1e-9, "{z_rest}");
    for tol in [1e-10, 1e-12] {
        let traj = both_3d(&m, x0, tol);
        assert_eq!(traj.last.motion.codimension(), 2, "{:?}", traj.events);
        assert!(
            traj.events
                .iter()
                .all(|e| e.kind != hybrid::EventKind::SlidingEnd),
            "{:?}",
            traj.events
        );
        assert!(
            (traj.last.x[2] - z_rest).abs() < 10.0 * tol,
            "{} vs {z_rest}",
            traj.last.x[2]
        );
    }
}
