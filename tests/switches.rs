//! Sliding on the intersection of many switches (equivalent control): decoupled relays
//! `k = 1 … 64` against their closed forms; chains of masses on a belt with Coulomb friction
//! against the closed-form stick time and the reduced ODE of the partly stuck chain; four
//! contacts in stick–slip against the `tanh(v/ε)`-regularised chain as `ε → 0`; random
//! sign-affine systems on two to six planes (proptest).

use hybrid::{simulate, Direction, EventKind, Model, Options, Side, State, Transition, Watch};
use hybrid_models::switches::{Chain, Relays, Sides, Stack};
use proptest::prelude::*;

/// Relay `i` falls from `x₀ > 0` with `x' = cᵢ − 1 + b t` to `x = 0` at the smaller root of
/// `b t²/2 + (cᵢ − 1) t + x₀`, holds it with the control `uᵢ = cᵢ + b t` until that reaches 1
/// at `(1 − cᵢ)/b`, and leaves it tangentially, `x = b (t − (1 − cᵢ)/b)²/2` after. Every relay
/// holds before any lets go, so at the middle all `K` are held at once.
fn relays_hold_and_let_go<const K: usize>() {
    let r = Relays::<K>::spread(0.1);
    let x0 = State::<K>::from_fn(|i, _| 0.2 + 0.3 * ((i * 11 % K) as f64 + 0.5) / K as f64);
    let opts = Options::default().rtol(1e-10).atol(1e-12);
    let t_end = 25.0;
    let traj = simulate(&r, Sides::all_positive(K), 0.0, x0, t_end, &opts)
        .unwrap_or_else(|f| panic!("K = {K}: {}", f.error));
    let reach: Vec<f64> = (0..K)
        .map(|i| {
            let (a, b) = (r.c[i] - 1.0, r.b);
            (-a - (a * a - 2.0 * b * x0[i]).sqrt()) / b
        })
        .collect();
    let leave: Vec<f64> = (0..K).map(|i| (1.0 - r.c[i]) / r.b).collect();
    assert!(
        reach.iter().fold(0.0f64, |a, &b| a.max(b))
            < leave.iter().fold(f64::INFINITY, |a, &b| a.min(b))
    );
    for i in 0..K {
        let starts: Vec<f64> = traj
            .events
            .iter()
            .filter(|e| e.surface == i && e.kind == EventKind::SlidingStart)
            .map(|e| e.t)
            .collect();
        let ends: Vec<f64> = traj
            .events
            .iter()
            .filter(|e| e.surface == i && e.kind == EventKind::SlidingEnd)
            .map(|e| e.t)
            .collect();
        assert_eq!(starts.len(), 1, "K = {K}, relay {i}: {starts:?}");
        assert_eq!(ends.len(), 1, "K = {K}, relay {i}: {ends:?}");
        // Event times to the root tolerance of tight options.
        assert!(
            (starts[0] - reach[i]).abs() < 1e-8,
            "K = {K}, relay {i}: {} vs {}",
            starts[0],
            reach[i]
        );
        assert!(
            (ends[0] - leave[i]).abs() < 1e-7,
            "K = {K}, relay {i}: {} vs {}",
            ends[0],
            leave[i]
        );
        let expected = r.b * (t_end - leave[i]).powi(2) / 2.0;
        assert!(
            (traj.last.x[i] - expected).abs() < 1e-7 * (1.0 + expected),
            "K = {K}, relay {i}: {} vs {expected}",
            traj.last.x[i]
        );
    }
    assert_eq!(traj.events.len(), 2 * K, "K = {K}");
    // Held relays stay on their surfaces.
    for s in &traj.steps {
        for i in 0..K {
            if s.motion.slides_on(i) {
                assert!(s.x[i].abs() < 1e-10, "K = {K}: {s:?}");
            }
        }
    }
    let most = traj
        .steps
        .iter()
        .map(|s| s.motion.codimension())
        .max()
        .unwrap();
    assert_eq!(most, K, "K = {K}");
}

#[test]
fn decoupled_relays_hold_and_let_go_at_their_closed_form_times() {
    relays_hold_and_let_go::<1>();
    relays_hold_and_let_go::<2>();
    relays_hold_and_let_go::<3>();
    relays_hold_and_let_go::<4>();
    relays_hold_and_let_go::<5>();
    relays_hold_and_let_go::<8>();
    relays_hold_and_let_go::<16>();
    relays_hold_and_let_go::<32>();
    relays_hold_and_let_go::<64>();
}

/// Classical RK4 of `y' = f(y)` over `[0, t]` in `n` steps.
fn rk4<const D: usize>(
    f: impl Fn(&[f64; D]) -> [f64; D],
    y0: [f64; D],
    t: f64,
    n: usize,
) -> [f64; D] {
    let h = t / n as f64;
    let mut y = y0;
    let add = |y: &[f64; D], k: &[f64; D], s: f64| core::array::from_fn(|i| y[i] + s * k[i]);
    for _ in 0..n {
        let k1 = f(&y);
        let k2 = f(&add(&y, &k1, h / 2.0));
        let k3 = f(&add(&y, &k2, h / 2.0));
        let k4 = f(&add(&y, &k3, h));
        y = core::array::from_fn(|i| y[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]));
    }
    y
}

/// The chain starts stuck on the belt (`vᵢ = vb`) with small spring forces: all `K` contacts
/// hold from `t = 0` (one sliding start each at `t = 0`), the masses ride the belt,
/// `xᵢ = xᵢ(0) + vb t` (the stuck chain's reduced ODE, whose solution this is), and only the
/// wall spring's force grows, `F₀ = F₀(0) − kw vb t`, until it reaches `−fs` at
/// `t* = (F₀(0) + fs)/(kw vb)`, where mass 0 slips backwards. Then mass 0 alone moves by its
/// reduced ODE `x₀'' = −kw x₀ + k (x₁(0) + vb t − x₀) + fs` (integrated here by RK4) while the
/// others stay stuck, up to the engine's next event, where mass 1 breaks loose: the reference
/// puts the force on it at `±fs` there.
fn chain_sticks_then_slips<const K: usize, const N: usize>() {
    let c = Chain::<K, N> {
        k: 1.0,
        kw: 1.0,
        fs: 1.0,
        vb: 0.5,
    };
    let pos0: Vec<f64> = (0..K).map(|i| 0.05 * (1.3 * i as f64).sin()).collect();
    let x0 = State::<N>::from_fn(|r, _| if r < K { pos0[r] } else { c.vb });
    let f0 = c.spring(0, &pos0);
    let t_star = (f0 + c.fs) / (c.kw * c.vb);
    let t_end = t_star + 4.0;
    let outputs: Vec<f64> = (1..200).map(|j| j as f64 * t_end / 200.0).collect();
    let opts = Options::default()
        .rtol(1e-10)
        .atol(1e-12)
        .output_times(outputs);
    let traj = simulate(&c, Sides::all_positive(K), 0.0, x0, t_end, &opts)
        .unwrap_or_else(|f| panic!("K = {K}: {}", f.error));
    let starts = traj.events.iter().take_while(|e| e.t == 0.0).count();
    assert_eq!(
        starts,
        K,
        "K = {K}: {:?}",
        &traj.events[..K.min(traj.events.len())]
    );
    assert!(traj.events[..K]
        .iter()
        .all(|e| e.kind == EventKind::SlidingStart));
    let slip = &traj.events[K];
    assert_eq!(
        (slip.kind, slip.surface),
        (EventKind::SlidingEnd, 0),
        "K = {K}"
    );
    assert!(
        (slip.t - t_star).abs() < 1e-8,
        "K = {K}: {} vs {t_star}",
        slip.t
    );
    assert!(slip.after.codimension() == K - 1, "K = {K}: {}", slip.after);
    let next = traj.events.get(K + 1).map_or(t_end, |e| e.t);
    let k = c.k;
    let (kw, fs, vb, x10) = (c.kw, c.fs, c.vb, pos0.get(1).copied().unwrap_or(0.0));
    // (x₀, v₀, t) from t*, by the reduced ODE of mass 0 alone.
    let reduced = |tau: f64| {
        rk4(
            |y: &[f64; 3]| {
                let pull = if K > 1 {
                    k * (x10 + vb * y[2] - y[0])
                } else {
                    0.0
                };
                [y[1], -kw * y[0] + pull + fs, 1.0]
            },
            [pos0[0] + vb * t_star, vb, t_star],
            tau,
            2000,
        )
    };
    if K > 2 {
        // The next event: mass 1 breaks loose where its force reaches fs.
        let e = &traj.events[K + 1];
        assert_eq!((e.kind, e.surface), (EventKind::SlidingEnd, 1), "K = {K}");
        let y = reduced(e.t - t_star);
        let x1 = pos0[1] + vb * e.t;
        let f1 = k * (pos0[2] + vb * e.t - x1) - k * (x1 - y[0]);
        assert!((f1.abs() - fs).abs() < 1e-7, "K = {K}: {f1}");
    }
    for s in &traj.outputs {
        if s.t < t_star {
            for (i, p) in pos0.iter().enumerate() {
                assert!((s.x[i] - (p + c.vb * s.t)).abs() < 1e-9, "K = {K}: {s:?}");
                assert!((s.x[K + i] - c.vb).abs() < 1e-10, "K = {K}: {s:?}");
            }
        } else if s.t < next {
            let y = reduced(s.t - t_star);
            assert!(
                (s.x[0] - y[0]).abs() < 1e-9,
                "K = {K} at {}: {} vs {}",
                s.t,
                s.x[0],
                y[0]
            );
            assert!(
                (s.x[K] - y[1]).abs() < 1e-9,
                "K = {K} at {}: {} vs {}",
                s.t,
                s.x[K],
                y[1]
            );
            for (i, p) in pos0.iter().enumerate().skip(1) {
                assert!((s.x[i] - (p + c.vb * s.t)).abs() < 1e-9, "K = {K}: {s:?}");
            }
        }
    }
}

#[test]
fn a_chain_stuck_on_a_belt_rides_it_until_the_wall_spring_breaks_it_loose() {
    chain_sticks_then_slips::<4, 8>();
    chain_sticks_then_slips::<16, 32>();
    chain_sticks_then_slips::<64, 128>();
}

hybrid::model! {
    /// Four unit masses on a belt moving at `vb`, the first tied to a wall, neighbours by
    /// springs, each with its own Coulomb contact: the four-contact chain of issue 14.
    model FourOnABelt {
        param k: f64 = 1.0;
        param kw: f64 = 1.0;
        param fs: f64 = 1.0;
        param vb: f64 = 0.5;
        state x0, x1, x2, x3, v0, v1, v2, v3;
        surface slip0 = v0 - vb;
        surface slip1 = v1 - vb;
        surface slip2 = v2 - vb;
        surface slip3 = v3 - vb;
        let f0 = -kw * x0 + k * (x1 - x0);
        let f1 = k * (x0 - x1) + k * (x2 - x1);
        let f2 = k * (x1 - x2) + k * (x3 - x2);
        let f3 = k * (x2 - x3);
        mode Belt {
            d(x0) = v0; d(x1) = v1; d(x2) = v2; d(x3) = v3;
            d(v0) = f0 - fs * sign(slip0);
            d(v1) = f1 - fs * sign(slip1);
            d(v2) = f2 - fs * sign(slip2);
            d(v3) = f3 - fs * sign(slip3);
        }
    }
}

/// The regularised chain `vᵢ' = Fᵢ − fs tanh((vᵢ − vb)/ε)` integrated by RK4 at the step
/// `ε/8` (its relaxation rate is `fs/ε`) from `y0` over `[0, t]`, sampled at `samples`.
fn regularised(m: &FourOnABelt, eps: f64, y0: [f64; 8], t: f64, samples: &[f64]) -> Vec<[f64; 8]> {
    let f = |y: &[f64; 8]| {
        let x = &y[..4];
        let forces = [
            -m.kw * x[0] + m.k * (x[1] - x[0]),
            m.k * (x[0] - x[1]) + m.k * (x[2] - x[1]),
            m.k * (x[1] - x[2]) + m.k * (x[3] - x[2]),
            m.k * (x[2] - x[3]),
        ];
        core::array::from_fn(|i| {
            if i < 4 {
                y[4 + i]
            } else {
                forces[i - 4] - m.fs * ((y[i] - m.vb) / eps).tanh()
            }
        })
    };
    let mut out = Vec::new();
    let (mut y, mut now) = (y0, 0.0);
    for &s in samples.iter().chain([t].iter()) {
        let n = ((s - now) / (eps / 8.0)).ceil().max(1.0) as usize;
        y = rk4(f, y, s - now, n);
        now = s;
        out.push(y);
    }
    out
}

/// From rest the belt drags the four masses up to its speed, where they stick, and the
/// springs break them loose in turn: stick–slip to `t = 30`. The run completes (it ended
/// with `IntersectionSliding` at `t ≈ 1` when all four held, before the equivalent control),
/// and its states approach those of the `tanh(v/ε)`-regularised chain as `ε → 0`: the
/// distance at `t = 30` and the fraction of sample times at which the two disagree on which
/// contacts stick (`|vᵢ − vb| ≤ 50 ε` in the regularised one) shrink with `ε`.
#[test]
fn four_contacts_stick_and_slip_as_the_regularised_limit() {
    let m = FourOnABelt::default();
    let x0 = FourOnABelt::state(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    let mode = m.start(FourOnABeltMode::Belt, 0.0, &x0);
    let t_end = 30.0;
    let samples: Vec<f64> = (1..600).map(|j| j as f64 * t_end / 600.0).collect();
    let opts = Options::default()
        .rtol(1e-10)
        .atol(1e-12)
        .output_times(samples.clone());
    let traj = simulate(&m, mode, 0.0, x0, t_end, &opts).unwrap_or_else(|f| panic!("{}", f.error));
    assert!(
        traj.events.iter().any(|e| e.after.codimension() == 4),
        "{:?}",
        traj.events
    );
    let mut previous = (f64::INFINITY, 2.0);
    for eps in [1e-2, 1e-3, 1e-4] {
        let reg = regularised(&m, eps, [0.0; 8], t_end, &samples);
        let end = reg.last().unwrap();
        let distance = (0..8)
            .map(|i| (end[i] - traj.last.x[i]).abs())
            .fold(0.0, f64::max);
        let disagree = traj
            .outputs
            .iter()
            .zip(&reg)
            .filter(|(s, y)| {
                (0..4).any(|i| s.motion.slides_on(i) != ((y[4 + i] - m.vb).abs() <= 50.0 * eps))
            })
            .count() as f64
            / samples.len() as f64;
        eprintln!("ε = {eps:e}: |x − x_ε|∞ at t = 30: {distance:.3e}, stuck sets differ at {:.1} % of samples", 100.0 * disagree);
        // The distance is O(ε) (a stuck contact creeps at `ε atanh(F/fs)`): a tenth of ε, a
        // fifth of the distance at least. The stuck sets differ mostly just after a contact
        // breaks loose, where `vᵢ − vb` grows quadratically and stays within `50 ε` for a
        // time of order `√ε`: a decade of ε shrinks that by `√10`, and by less than a half
        // at least.
        assert!(
            distance < previous.0 / 5.0 && disagree < previous.1 / 2.0,
            "ε = {eps}: {distance}, {disagree}"
        );
        previous = (distance, disagree);
    }
    // At ε = 10⁻⁴ (measured: 8.6e-4 and 4.8 %).
    assert!(previous.0 < 1.5e-3 && previous.1 < 0.06, "{previous:?}");
}

/// `K` planes `hᵢ = nᵢ · x` through the origin of `ℝᴺ` and a field affine in their signs,
/// `f = b₀ + b₁ t + Σᵢ σᵢ gᵢ`, with `−M`, `Mⱼᵢ = nⱼ · gᵢ`, strictly diagonally dominant (a
/// P-matrix: which planes hold is unique at every instant).
#[derive(Debug)]
struct Planes<const K: usize, const N: usize> {
    n: [[f64; N]; K],
    g: [[f64; N]; K],
    b0: [f64; N],
    b1: [f64; N],
}

impl<const K: usize, const N: usize> Planes<K, N> {
    /// The field with the controls `u` in place of the signs.
    fn with_controls(&self, t: f64, u: impl Fn(usize) -> f64) -> State<N> {
        State::<N>::from_fn(|r, _| {
            self.b0[r] + self.b1[r] * t + (0..K).map(|i| u(i) * self.g[i][r]).sum::<f64>()
        })
    }

    /// The velocity of the motion that holds the planes `held` (the others on the sides
    /// `side`) at `t`: the equivalent control, solved here by Gaussian elimination with
    /// partial pivoting.
    fn velocity(&self, t: f64, held: &[usize], side: impl Fn(usize) -> f64) -> State<N> {
        self.control(t, held, side).1
    }

    /// The equivalent control of the held planes and the velocity it gives ([`Self::velocity`]).
    fn control(&self, t: f64, held: &[usize], side: impl Fn(usize) -> f64) -> (Vec<f64>, State<N>) {
        let k = held.len();
        let rest = self.with_controls(t, |i| if held.contains(&i) { 0.0 } else { side(i) });
        let dot = |a: &[f64; N], b: &State<N>| (0..N).map(|r| a[r] * b[r]).sum::<f64>();
        // Rows j: Σᵢ (nⱼ · gᵢ) uᵢ = −nⱼ · rest.
        let mut a: Vec<Vec<f64>> = held
            .iter()
            .map(|&j| {
                let mut row: Vec<f64> = held
                    .iter()
                    .map(|&i| dot(&self.n[j], &State::<N>::from(self.g[i])))
                    .collect();
                row.push(-dot(&self.n[j], &rest));
                row
            })
            .collect();
        for c in 0..k {
            let p = (c..k)
                .max_by(|&x, &y| a[x][c].abs().total_cmp(&a[y][c].abs()))
                .unwrap();
            a.swap(c, p);
            let pivot = a[c].clone();
            for row in a.iter_mut().skip(c + 1) {
                let f = row[c] / pivot[c];
                for (v, p) in row.iter_mut().zip(&pivot).skip(c) {
                    *v -= f * p;
                }
            }
        }
        let mut u = vec![0.0; k];
        for c in (0..k).rev() {
            let s: f64 = (c + 1..k).map(|cc| a[c][cc] * u[cc]).sum();
            u[c] = (a[c][k] - s) / a[c][c];
        }
        let v = self.with_controls(t, |i| match held.iter().position(|&h| h == i) {
            Some(p) => u[p],
            None => side(i),
        });
        (u, v)
    }
}

impl<const K: usize, const N: usize> Model<N, K> for Planes<K, N> {
    type Mode = Sides;

    fn field(&self, mode: Sides, t: f64, _x: &State<N>) -> State<N> {
        self.with_controls(t, |i| mode.sign(i))
    }

    fn field_with_signs(
        &self,
        _mode: Sides,
        t: f64,
        _x: &State<N>,
        signs: &[f64; K],
    ) -> Option<State<N>> {
        Some(self.with_controls(t, |i| signs[i]))
    }

    fn switch_side(&self, mode: Sides, i: usize) -> Option<Side> {
        Some(mode.side(i))
    }

    fn surface(&self, i: usize, _t: f64, x: &State<N>) -> f64 {
        (0..N).map(|r| self.n[i][r] * x[r]).sum()
    }

    fn surface_rate(&self, i: usize, _t: f64, _x: &State<N>, f: &State<N>) -> f64 {
        (0..N).map(|r| self.n[i][r] * f[r]).sum()
    }

    fn watch(&self, _mode: Sides, _i: usize) -> Watch {
        Watch::Either
    }

    fn transition(
        &self,
        mode: Sides,
        i: usize,
        d: Direction,
        _t: f64,
        _x: &State<N>,
    ) -> Transition<Sides, N> {
        mode.cross(i, d)
    }
}

/// Random planes (unit normals) in `ℝᴺ` and gains `gᵢ = Σⱼ wⱼ Mⱼᵢ + zᵢ`, with `wⱼ` the
/// dual basis of the normals (`nₖ · wⱼ = δₖⱼ`), `zᵢ` in their null space and `M` drawn with
/// `−Mⱼⱼ` above the sum of its row's other entries by a margin; drifts `b₀`, `b₁` of the
/// gains' size.
fn planes<const K: usize, const N: usize>() -> impl Strategy<Value = Planes<K, N>> {
    (
        prop::collection::vec(-1.0f64..1.0, K * N),
        prop::collection::vec(-0.4f64..0.4, K * K),
        prop::collection::vec(0.05f64..1.0, K),
        prop::collection::vec(-1.0f64..1.0, K * N),
        prop::collection::vec(-1.0f64..1.0, 2 * N),
    )
        .prop_filter_map("degenerate normals", |(nv, mv, margin, zv, bv)| {
            use hybrid::nalgebra::{DMatrix, DVector};
            let mut nm = DMatrix::from_row_slice(K, N, &nv);
            for mut row in nm.row_iter_mut() {
                let norm = row.norm();
                if norm < 0.1 {
                    return None;
                }
                row /= norm;
            }
            let gram = &nm * nm.transpose();
            if gram.determinant().abs() < 1e-3 {
                return None;
            }
            let w = nm.transpose() * gram.try_inverse()?;
            let mut mm = DMatrix::from_row_slice(K, K, &mv);
            for j in 0..K {
                let off: f64 = (0..K).filter(|&i| i != j).map(|i| mm[(j, i)].abs()).sum();
                mm[(j, j)] = -(off + margin[j]);
            }
            let z = DMatrix::from_column_slice(N, K, &zv);
            let projector = DMatrix::identity(N, N) - &w * &nm;
            let g = &w * &mm + projector * z;
            let b = DVector::from_column_slice(&bv);
            Some(Planes {
                n: core::array::from_fn(|i| core::array::from_fn(|r| nm[(i, r)])),
                g: core::array::from_fn(|i| core::array::from_fn(|r| g[(r, i)])),
                b0: core::array::from_fn(|r| b[r]),
                b1: core::array::from_fn(|r| 0.3 * b[N + r]),
            })
        })
}

/// One run of a random system of planes from `x0`: it completes (no `EventLimit`, no error),
/// every accepted step is on the side of each plane its motion claims (or on the planes it
/// slides on), and between two steps in the same motion the state moved as the equivalent
/// control computed here says. The velocity is affine in `t` there (`M` constant, the
/// drift affine), so the trapezoidal rule of the test is exact and the engine's quadratic
/// motion is integrated to rounding: `10⁻⁹` of the step.
fn planes_run<const K: usize, const N: usize>(
    p: &Planes<K, N>,
    x0: &[f64],
) -> Result<(), TestCaseError> {
    let x0 = State::<N>::from_fn(|r, _| x0[r]);
    let side0 = |i: usize| p.surface(i, 0.0, &x0);
    prop_assume!((0..K).all(|i| side0(i).abs() > 1e-3));
    let mode = Sides((0..K).filter(|&i| side0(i) > 0.0).map(|i| 1 << i).sum());
    let opts = Options::default().rtol(1e-10).atol(1e-12);
    let traj =
        simulate(p, mode, 0.0, x0, 5.0, &opts).map_err(|f| TestCaseError::fail(f.to_string()))?;
    let held = |m: &hybrid::Motion<Sides>| (0..K).filter(|&i| m.slides_on(i)).collect::<Vec<_>>();
    for s in &traj.steps {
        let base = s.motion.base_mode();
        for i in 0..K {
            let h = p.surface(i, s.t, &s.x);
            if s.motion.slides_on(i) {
                prop_assert!(h.abs() < 1e-9, "{s:?}");
            } else {
                prop_assert!(h * base.sign(i) > -1e-9, "plane {i}: {s:?}");
            }
        }
    }
    for w in traj.steps.windows(2) {
        let (a, b) = (&w[0], &w[1]);
        if b.t <= a.t || a.motion != b.motion {
            continue;
        }
        let set = held(&a.motion);
        let base = a.motion.base_mode();
        // The decision, checked here: every held control inside the box, and every plane the
        // state is on but does not hold left by the motion to the side it claims (over a step
        // longer than the event tolerance: a plane reached just after `a` ends a short step).
        let (u, va) = p.control(a.t, &set, |i| base.sign(i));
        prop_assert!(u.iter().all(|v| v.abs() <= 1.0 + 1e-7), "{u:?} at {a:?}");
        for j in (0..K).filter(|j| !set.contains(j)) {
            if p.surface(j, a.t, &a.x).abs() <= 1e-9 && b.t - a.t > 1e-6 {
                let w = p.surface_rate(j, a.t, &a.x, &va);
                prop_assert!(w * base.sign(j) >= -1e-7, "plane {j}: {w} at {a:?}");
            }
        }
        let vb = p.velocity(b.t, &set, |i| base.sign(i));
        let dx = (va + vb) * (0.5 * (b.t - a.t));
        let moved = b.x - a.x;
        prop_assert!(
            (moved - dx).amax() <= 1e-9 * (1.0 + moved.amax()),
            "{} from {a:?} to {b:?}: {moved} vs {dx}",
            a.motion
        );
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 200,
        rng_seed: proptest::test_runner::RngSeed::Fixed(20_261_220),
        ..ProptestConfig::default()
    })]

    #[test]
    fn random_sign_affine_planes_2(p in planes::<2, 3>(), x0 in prop::array::uniform3(-1.0f64..1.0)) {
        planes_run(&p, &x0)?;
    }

    #[test]
    fn random_sign_affine_planes_3(p in planes::<3, 4>(), x0 in prop::array::uniform4(-1.0f64..1.0)) {
        planes_run(&p, &x0)?;
    }

    #[test]
    fn random_sign_affine_planes_4(p in planes::<4, 5>(), x0 in prop::array::uniform5(-1.0f64..1.0)) {
        planes_run(&p, &x0)?;
    }

    #[test]
    fn random_sign_affine_planes_5(p in planes::<5, 6>(), x0 in prop::array::uniform6(-1.0f64..1.0)) {
        planes_run(&p, &x0)?;
    }

    #[test]
    fn random_sign_affine_planes_6(p in planes::<6, 7>(), x0 in prop::array::uniform7(-1.0f64..1.0)) {
        planes_run(&p, &x0)?;
    }
}

hybrid::model! {
    /// Four relays, the first coupled to the product of two others' signs (not affine in the
    /// signs), and a fifth switch `x₄' = a + g₄ sign(s4)`: crossed for `a = −2, g₄ = 1`,
    /// repelling for `a = ½, g₄ = 1` (both fields push away), attracting for `g₄ = −1`.
    model OddRelays {
        param p: f64 = 0.0;
        param a: f64 = -2.0;
        param g4: f64 = 1.0;
        state x0, x1, x2, x3, x4;
        surface s0 = x0;
        surface s1 = x1;
        surface s2 = x2;
        surface s3 = x3;
        surface s4 = x4;
        mode Relays {
            d(x0) = -sign(s0) + 0.1 + p * sign(s1) * sign(s2);
            d(x1) = -sign(s1) - 0.2;
            d(x2) = -sign(s2) + 0.3;
            d(x3) = -sign(s3) - 0.4;
            d(x4) = a + g4 * sign(s4);
        }
    }
}

/// Where the relay of `s2` comes to hold last (at `t = 1/0.7`), a field with the product of
/// two held switches' signs is no field the equivalent control represents: the run ends there
/// with `IntersectionSliding` saying so (the same relays without the product hold all four). And five switches at once
/// at the start, one of which repels (both its fields push away: three forward solutions),
/// end at `t = 0` with the error naming the non-uniqueness, where with that switch
/// attracting all five hold.
#[test]
fn switches_the_equivalent_control_cannot_represent_are_typed_errors() {
    let opts = Options::default();
    let far = OddRelays::state(1.0, 1.0, 1.0, 1.0, 1.0);
    let run = |m: &OddRelays, x0| {
        simulate(
            m,
            m.start(OddRelaysMode::Relays, 0.0, &x0),
            0.0,
            x0,
            5.0,
            &opts,
        )
    };
    let affine = OddRelays {
        p: 0.0,
        a: -2.0,
        g4: 1.0,
    };
    if let Err(f) = run(&affine, far) {
        panic!("{}", f.error);
    }
    let product = OddRelays {
        p: 0.05,
        a: -2.0,
        g4: 1.0,
    };
    let failure = run(&product, far).unwrap_err();
    match &failure.error {
        hybrid::Error::IntersectionSliding { reason, at, .. } => {
            assert!(reason.contains("not affine"), "{reason}");
            assert!((at.t - 1.0 / 0.7).abs() < 1e-8, "{at}");
        }
        e => panic!("{e}"),
    }
    let origin = OddRelays::state(0.0, 0.0, 0.0, 0.0, 0.0);
    let traj = run(
        &OddRelays {
            p: 0.0,
            a: -0.5,
            g4: -1.0,
        },
        origin,
    )
    .unwrap();
    assert_eq!(traj.last.motion.codimension(), 5, "{}", traj.last.motion);
    let failure = run(
        &OddRelays {
            p: 0.0,
            a: 0.5,
            g4: 1.0,
        },
        origin,
    )
    .unwrap_err();
    match &failure.error {
        hybrid::Error::IntersectionSliding {
            reason,
            at,
            surfaces,
        } => {
            assert!(reason.contains("not unique"), "{reason}");
            assert_eq!((at.t, surfaces.len()), (0.0, 5));
        }
        e => panic!("{e}"),
    }
}

hybrid::model! {
    /// Four relays that all come to hold, and a clock `y` reset by a jump every time unit.
    model ClockedRelays {
        state x0, x1, x2, x3, y;
        surface s0 = x0;
        surface s1 = x1;
        surface s2 = x2;
        surface s3 = x3;
        surface tick = y - 1.0;
        mode Relays {
            d(x0) = -sign(s0) + 0.1;
            d(x1) = -sign(s1) - 0.2;
            d(x2) = -sign(s2) + 0.3;
            d(x3) = -sign(s3) - 0.4;
            d(y) = 1.0;
            on tick rising => Relays { y = 0.0; }
        }
    }
}

/// A jump while switches are held lets them all go and the decision after it holds them
/// again: at each tick after all four hold (`t = 2, 3, 4`) one event per switch each way, and
/// the state stays on all four surfaces to the end. (Before, the jump at `t = 1`, with two of
/// them held on their intersection, left the mode's sides of those two disagreeing with the
/// engine's and the relays ran away from their surfaces, `x₁ = −1.2` at `t = 2`, without an
/// event.) And sixty-four relays that start on their
/// surfaces are decided at once with `max_events_per_instant = 10`: the decision's events
/// count as one.
#[test]
fn a_jump_while_held_and_a_decision_on_many_switches_at_once() {
    let m = ClockedRelays;
    let x0 = ClockedRelays::state(1.0, 1.0, 1.0, 1.0, 0.0);
    let mode = m.start(ClockedRelaysMode::Relays, 0.0, &x0);
    let traj = simulate(&m, mode, 0.0, x0, 4.5, &Options::default())
        .unwrap_or_else(|f| panic!("{}", f.error));
    let jumps: Vec<f64> = traj.events_of(EventKind::Jump).map(|e| e.t).collect();
    assert_eq!(jumps.len(), 4, "{:?}", traj.events);
    for (t, want) in jumps.iter().zip([1.0, 2.0, 3.0, 4.0]) {
        assert!((t - want).abs() < 1e-9, "{jumps:?}");
    }
    // Each jump after all four hold lets go of and takes up the four, one event each.
    for t in [2.0, 3.0, 4.0] {
        let at = |k| {
            traj.events
                .iter()
                .filter(|e| (e.t - t).abs() < 1e-9 && e.kind == k)
                .count()
        };
        assert_eq!(
            (at(EventKind::SlidingEnd), at(EventKind::SlidingStart)),
            (4, 4),
            "at {t}"
        );
    }
    assert_eq!(traj.last.motion.codimension(), 4, "{}", traj.last.motion);
    for s in traj.steps.iter().filter(|s| s.t > 1.0 / 0.7 + 1e-9) {
        assert!(s.x.rows(0, 4).amax() < 1e-10, "{s:?}");
    }

    let r = Relays::<64>::spread(0.0);
    let opts = Options::default().max_events_per_instant(10);
    let traj = simulate(
        &r,
        Sides::all_positive(64),
        0.0,
        State::<64>::zeros(),
        1.0,
        &opts,
    )
    .unwrap_or_else(|f| panic!("{}", f.error));
    assert_eq!(traj.events.len(), 64);
    assert_eq!(traj.last.motion.codimension(), 64);
}

/// A stack of `K + 1` unit masses, the lowest on a wall spring `kw`, each rubbing on the one
/// below (`hybrid_models::switches::Stack`): the contacts' gains couple neighbours,
/// `M = fs · tridiag(1, −2, 1)`, solved by the banded LU. Displaced by `A = 1` at rest, all
/// `K` contacts hold from `t = 0` and the stack moves as one body, `xᵢ = A cos(ω t)`,
/// `ω = √(kw/(K + 1))`, as long as the force contact `i` passes up, `(K − i) A ω²` at most,
/// stays below `fs` (`K/(K + 1) < fs = 2`). To `t = 10` at `rtol = 10⁻¹⁰`: every mass within
/// `10⁻⁹` of the closed form (measured: `2.2·10⁻¹¹` at most, the stepper's error), the masses
/// together to `10⁻¹²` (the contacts hold them), every contact held throughout (one event
/// each, at `t = 0`).
fn stack_moves_as_one_body<const K: usize, const N: usize>() {
    let m = Stack::<K, N> { kw: 1.0, fs: 2.0 };
    let x0 = State::<N>::from_fn(|r, _| if r < N / 2 { 1.0 } else { 0.0 });
    let opts = Options::default().rtol(1e-10).atol(1e-12);
    let traj = simulate(&m, Sides::all_positive(K), 0.0, x0, 10.0, &opts)
        .unwrap_or_else(|f| panic!("K = {K}: {}", f.error));
    assert_eq!(traj.last.motion.codimension(), K, "K = {K}");
    assert_eq!(traj.events.len(), K, "K = {K}: {:?}", traj.events);
    assert!(traj.events.iter().all(|e| e.t == 0.0));
    let w = (m.kw / (K + 1) as f64).sqrt();
    for i in 0..=K {
        let (x, v) = (traj.last.x[i], traj.last.x[N / 2 + i]);
        assert!(
            (x - (w * 10.0).cos()).abs() < 1e-9,
            "K = {K}, mass {i}: {x}"
        );
        assert!(
            (v + w * (w * 10.0).sin()).abs() < 1e-9,
            "K = {K}, mass {i}: {v}"
        );
        assert!((x - traj.last.x[0]).abs() < 1e-12, "K = {K}, mass {i}: {x}");
    }
}

#[test]
fn a_stack_of_coupled_contacts_moves_as_one_body() {
    stack_moves_as_one_body::<8, 18>();
    stack_moves_as_one_body::<16, 34>();
    stack_moves_as_one_body::<63, 128>();
}

hybrid::model! {
    /// Two masses on a belt moving at `vb`, tied to the wall by springs of stiffness 1 and
    /// `k1`, with Coulomb friction `fs` at their contacts; past the mark `x₀ = at` the first
    /// one's spring stiffens to `stiffer` (a region surface between declared modes).
    model MarkedBelt {
        param vb: f64 = 1.0;
        param fs: f64 = 1.0;
        param k1: f64 = 3.0;
        param at: f64 = 0.5;
        param stiffer: f64 = 1.5;
        state x0, v0, x1, v1;
        surface slip0 = v0 - vb;
        surface slip1 = v1 - vb;
        surface mark = x0 - at;
        mode Before where mark < 0 {
            d(x0) = v0;
            d(v0) = -x0 - fs * sign(slip0);
            d(x1) = v1;
            d(v1) = -k1 * x1 - fs * sign(slip1);
        }
        mode After where mark > 0 {
            d(x0) = v0;
            d(v0) = -stiffer * x0 - fs * sign(slip0);
            d(x1) = v1;
            d(v1) = -k1 * x1 - fs * sign(slip1);
        }
    }
}

/// `[x, v]` at `τ` of `x'' = −ω² (x − c)` from `x(0) = x₀` at the belt's speed `v(0) = 1`.
fn swing(c: f64, x0: f64, w: f64, tau: f64) -> [f64; 2] {
    let (cs, sn) = ((w * tau).cos(), (w * tau).sin());
    [c + (x0 - c) * cs + sn / w, -(x0 - c) * w * sn + cs]
}

/// `traj`'s events are `expected` (time, kind, surface), their times within `time_tol`, and
/// its end state is `end` within `10⁻⁹` (a few steps of the tolerance after the last event).
fn assert_run<M: Copy + core::fmt::Debug>(
    traj: &hybrid::Trajectory<M, 4>,
    expected: &[(f64, EventKind, usize)],
    time_tol: f64,
    end: [f64; 4],
) {
    let events: Vec<_> = traj.events.iter().map(|e| (e.kind, e.surface)).collect();
    let kinds: Vec<_> = expected.iter().map(|e| (e.1, e.2)).collect();
    assert_eq!(events, kinds, "{:?}", traj.events);
    for (e, (t, ..)) in traj.events.iter().zip(expected) {
        assert!((e.t - t).abs() < time_tol, "{} vs {t}", e.t);
    }
    for (r, want) in end.iter().enumerate() {
        let x = traj.last.x[r];
        assert!((x - want).abs() < 1e-9, "{r}: {x} vs {want}");
    }
}

/// From the wall, both masses stuck to the belt, `xᵢ = vb t`. The second breaks loose where
/// its spring reaches the friction, `3 x₁ = fs` at `t₁ = ⅓`, and swings after as
/// `x₁ = ⅓ + sin(√3 (t − t₁))/√3` (below the belt's speed up to `t = 0.8`). The first, still
/// stuck, passes the mark at `t = ½` in one crossing and breaks loose where `1.5 x₀ = fs`, at
/// `t₀ = ⅔`, after which `x₀ = ⅔ + sin(ω (t − t₀))/ω`, `ω = √1.5`. With the mark at `¼` both
/// contacts hold across it. With a spring stiffened to 3 past the mark, `3 x₀ > fs` there:
/// the contact lets go at the mark, and the mass swings about `⅓` from it.
#[test]
fn a_held_contact_carries_its_mass_across_a_region_surface() {
    let x = MarkedBelt::state(0.0, 1.0, 0.0, 1.0);
    let opts = Options::default().rtol(1e-10).atol(1e-12);
    let x1 = swing(1.0 / 3.0, 1.0 / 3.0, 3f64.sqrt(), 0.8 - 1.0 / 3.0);
    let free0 = swing(2.0 / 3.0, 2.0 / 3.0, 1.5f64.sqrt(), 0.8 - 2.0 / 3.0);
    let (start, end1) = (
        [
            (0.0, EventKind::SlidingStart, 0, 2),
            (0.0, EventKind::SlidingStart, 1, 2),
        ],
        (1.0 / 3.0, EventKind::SlidingEnd, 1, 1),
    );
    for (at, stiffer, expected, x0) in [
        (
            0.5,
            1.5,
            vec![
                end1,
                (0.5, EventKind::Crossing, 2, 1),
                (2.0 / 3.0, EventKind::SlidingEnd, 0, 0),
            ],
            free0,
        ),
        (
            0.25,
            1.5,
            vec![
                (0.25, EventKind::Crossing, 2, 2),
                end1,
                (2.0 / 3.0, EventKind::SlidingEnd, 0, 0),
            ],
            free0,
        ),
        (
            0.5,
            3.0,
            vec![
                end1,
                (0.5, EventKind::SlidingEnd, 0, 0),
                (0.5, EventKind::Crossing, 2, 0),
                (0.5, EventKind::Crossing, 0, 0),
            ],
            swing(1.0 / 3.0, 0.5, 3f64.sqrt(), 0.3),
        ),
    ] {
        let m = MarkedBelt {
            at,
            stiffer,
            ..MarkedBelt::default()
        };
        let mode = m.start(MarkedBeltMode::Before, 0.0, &x);
        let traj = simulate(&m, mode, 0.0, x, 0.8, &opts).unwrap_or_else(|f| panic!("{}", f.error));
        let expected: Vec<_> = start.iter().chain(&expected).collect();
        let codims: Vec<_> = traj.events.iter().map(|e| e.after.codimension()).collect();
        let want: Vec<_> = expected.iter().map(|e| e.3).collect();
        assert_eq!(
            codims, want,
            "mark {at}, stiffer {stiffer}: {:?}",
            traj.events
        );
        let expected: Vec<_> = expected.iter().map(|e| (e.0, e.1, e.2)).collect();
        assert_run(&traj, &expected, 1e-12, [x0[0], x0[1], x1[0], x1[1]]);
    }
}

/// The first mass reaches the belt from below, `v₀(0) = ½` (`x₀ = 1 − cos t + ½ sin t`),
/// at `tₛ = asin 0.6`, `x₀ = ½`, while the second (`k₁ = 1.2`) is stuck: both hold, the first
/// from its negative side. Its spring stiffened to 3 past the mark `x₀ = 0.6` (at `tₛ + 0.1`)
/// makes it let go there, to its negative side (`x₀'' = −3 x₀ + fs`), while the second holds
/// again and rides the belt until `t = 1/1.2`.
#[test]
fn a_contact_held_from_below_lets_go_at_a_region_surface_to_the_side_its_field_takes() {
    let m = MarkedBelt {
        k1: 1.2,
        at: 0.6,
        stiffer: 3.0,
        ..MarkedBelt::default()
    };
    let x = MarkedBelt::state(0.0, 0.5, 0.0, 1.0);
    let opts = Options::default().rtol(1e-10).atol(1e-12);
    let mode = m.start(MarkedBeltMode::Before, 0.0, &x);
    let (ts, tm) = (0.6f64.asin(), 0.6f64.asin() + 0.1);
    let t_end = tm + 0.05;
    let traj = simulate(&m, mode, 0.0, x, t_end, &opts).unwrap_or_else(|f| panic!("{}", f.error));
    use EventKind::{Crossing, SlidingEnd, SlidingStart};
    let expected = [
        (0.0, SlidingStart, 1),
        (ts, SlidingStart, 0),
        (tm, SlidingEnd, 0),
        (tm, SlidingEnd, 1),
        (tm, Crossing, 2),
        (tm, Crossing, 0),
        (tm, SlidingStart, 1),
    ];
    // Located on the integrated free motion of the first mass: within 10⁻¹⁰ (8·10⁻¹²).
    let x0 = swing(1.0 / 3.0, 0.6, 3f64.sqrt(), t_end - tm);
    assert_run(&traj, &expected, 1e-10, [x0[0], x0[1], t_end, 1.0]);
}

hybrid::model! {
    /// Three relays, the first with the product of the others' signs (not affine in the
    /// signs), and a witness `w' = sign(s0)` of the first one's control.
    model ProductRelays {
        param p: f64 = 0.2;
        state x0, x1, x2, w;
        surface s0 = x0;
        surface s1 = x1;
        surface s2 = x2;
        mode Relays {
            d(x0) = -sign(s0) + 0.1 + p * sign(s1) * sign(s2);
            d(x1) = -sign(s1) - 0.2;
            d(x2) = -sign(s2) + 0.3;
            d(w) = sign(s0);
        }
    }
}

/// From `x = (½, 1, 1)` the relays hold at `½/0.7`, `1/1.2` and `1/0.7` (each falling at
/// `1 − cᵢ` before, `σ₁σ₂ = 1`). The first two hold where the field is affine in their signs,
/// but the third is multiplied by the second: the multilinear construction holds all three,
/// with weights that make every rate vanish, so the first one's control is `0.1 + p σ₁σ₂`
/// with `σ₂ = 1`, `σ₁ = u₁ = −0.2` while only two hold, and `0.1 + p u₁ u₂`, `u₂ = 0.3`,
/// on all three. The witness integrates it: `w` is piecewise linear in `t`.
#[test]
fn a_product_of_signs_holds_three_switches_with_the_multilinear_field() {
    let m = ProductRelays::default();
    let x = ProductRelays::state(0.5, 1.0, 1.0, 0.0);
    let opts = Options::default().rtol(1e-10).atol(1e-12);
    let mode = m.start(ProductRelaysMode::Relays, 0.0, &x);
    let traj = simulate(&m, mode, 0.0, x, 2.0, &opts).unwrap_or_else(|f| panic!("{}", f.error));
    let reach = [0.5 / 0.7, 1.0 / 1.2, 1.0 / 0.7];
    let starts: Vec<(f64, usize)> = traj
        .events_of(EventKind::SlidingStart)
        .map(|e| (e.t, e.surface))
        .collect();
    assert_eq!(starts.len(), 3, "{:?}", traj.events);
    for (t, s) in &starts {
        assert!((t - reach[*s]).abs() < 1e-10, "{t} vs {}", reach[*s]);
    }
    assert_eq!(traj.last.motion.codimension(), 3, "{}", traj.last.motion);
    assert!(
        matches!(traj.last.motion, hybrid::Motion::Intersection(_)),
        "{}",
        traj.last.motion
    );
    let (u1, u2) = (-0.2, 0.3);
    let w = reach[0]
        + (reach[1] - reach[0]) * (0.1 + m.p)
        + (reach[2] - reach[1]) * (0.1 + m.p * u1)
        + (2.0 - reach[2]) * (0.1 + m.p * u1 * u2);
    assert!(
        (traj.last.x[3] - w).abs() < 1e-9,
        "{} vs {w}",
        traj.last.x[3]
    );
    assert!(
        traj.last.x.fixed_rows::<3>(0).amax() < 1e-12,
        "{}",
        traj.last.x
    );
}

hybrid::model! {
    /// Two relays that hold from the start, and a coordinate `y` driven towards the wall
    /// `y = 0` from either side (a region surface between declared modes that attracts).
    model HeldAtAWall {
        param beyond: f64 = 0.1;
        state x0, x1, y;
        surface s0 = x0;
        surface s1 = x1;
        surface wall = y;
        mode Below where wall < 0 {
            d(x0) = -sign(s0) + 0.1;
            d(x1) = -sign(s1) - 0.2;
            d(y) = 1.0;
        }
        mode Above where wall > 0 {
            d(x0) = -sign(s0) + beyond;
            d(x1) = -sign(s1) - 0.2;
            d(y) = -1.0;
        }
    }
}

/// Both relays hold from `x = 0`; `y` reaches the wall at `t = ½`, beyond which the held
/// motion presses back into it: the state would slide on the wall and both switches at once,
/// which the engine does not represent, and says so there, naming all three surfaces. So
/// where the first relay's drift beyond the wall (1.5) lets it go there: the wall holds the
/// state, and the slide on it would have to decide the relay.
#[test]
fn held_switches_at_an_attracting_region_surface_are_a_typed_error() {
    let m = HeldAtAWall { beyond: 1.5 };
    let x = HeldAtAWall::state(0.0, 0.0, -0.5);
    let mode = m.start(HeldAtAWallMode::Below, 0.0, &x);
    let failure = simulate(&m, mode, 0.0, x, 1.0, &Options::default()).unwrap_err();
    match &failure.error {
        hybrid::Error::IntersectionSliding {
            reason,
            at,
            surfaces,
        } => {
            assert!(reason.contains("let go"), "{reason}");
            assert!((at.t - 0.5).abs() < 1e-12, "{at}");
            let names: Vec<_> = surfaces.iter().map(|s| s.index).collect();
            assert_eq!(names, [0, 1, 2]);
        }
        e => panic!("{e}"),
    }
    let m = HeldAtAWall::default();
    let x = HeldAtAWall::state(0.0, 0.0, -0.5);
    let mode = m.start(HeldAtAWallMode::Below, 0.0, &x);
    let failure = simulate(&m, mode, 0.0, x, 1.0, &Options::default()).unwrap_err();
    match &failure.error {
        hybrid::Error::IntersectionSliding {
            reason,
            at,
            surfaces,
        } => {
            assert!(reason.contains("presses back"), "{reason}");
            assert!((at.t - 0.5).abs() < 1e-12, "{at}");
            let names: Vec<_> = surfaces.iter().map(|s| s.index).collect();
            assert_eq!(names, [0, 1, 2]);
        }
        e => panic!("{e}"),
    }
    let reached = failure
        .trajectory
        .events_of(EventKind::SlidingStart)
        .count();
    assert_eq!(reached, 2, "{:?}", failure.trajectory.events);
}
