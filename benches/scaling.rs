//! Scaling of the cost:
//!
//! * with the horizon: the evaporator sliding for 10× longer (`t_end` 60 vs 600; sliding from
//!   t ≈ 14.6 on, into its rest point on the surface) beside the reduced ODE on the surface over
//!   the same sliding interval, and the 1-D attracting surface
//!   (`x' = ∓1` towards `x = 0`, reached at t = 1) held for 10, 100 and 1000 time units;
//! * with the number of switching surfaces: `K` independent sawtooth relays (`xᵢ' = cᵢ`, a
//!   guard `xᵢ = 1` rising resets `xᵢ` to −1) for `K = 1 … 64`, `N = S = K`, over `t ∈ [0, 2]`;
//!   the cost per accepted step should grow linearly in `K`, no worse. Each of those relays
//!   crosses its surface; in a second series relay 0 slides on its surface (from t = 0.5) while
//!   the others keep crossing theirs; in a third, `K ≤ 3` relays all hold, sliding on the
//!   intersection of their surfaces over `[0, 20]` (the engine slides on at most three).
//!
//! `cargo bench --bench scaling`.

use hybrid_models as models;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use hybrid::{simulate, Direction, Model, Options, State, Transition, Watch};
use models::evaporator::{
    Evaporator, EvaporatorMode, EvaporatorOnSurface, EvaporatorOnSurfaceMode, Reference,
};
use models::relay_array::RelayArray;
use std::hint::black_box;

/// `K` sawtooth relays with rates `cᵢ = 1 + i/K`.
struct Sawtooth<const K: usize>;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Running;

impl<const K: usize> Model<K, K> for Sawtooth<K> {
    type Mode = Running;
    fn field(&self, _m: Running, _t: f64, _x: &State<K>) -> State<K> {
        State::<K>::from_fn(|i, _| 1.0 + i as f64 / K as f64)
    }
    fn surface(&self, i: usize, _t: f64, x: &State<K>) -> f64 {
        x[i] - 1.0
    }
    fn surface_rate(&self, i: usize, _t: f64, _x: &State<K>, f: &State<K>) -> f64 {
        f[i]
    }
    fn watch(&self, _m: Running, _i: usize) -> Watch {
        Watch::Rising
    }
    fn transition(
        &self,
        _m: Running,
        i: usize,
        _d: Direction,
        _t: f64,
        x: &State<K>,
    ) -> Transition<Running, K> {
        let mut next = *x;
        next[i] = -1.0;
        Transition::Jump {
            mode: Running,
            state: next,
        }
    }
}

/// The sawtooth relays with relay 0 replaced by one that slides: `x₀' = −sign(x₀) + 1/2` (the
/// mode is the sign of `x₀`), the others as in [`Sawtooth`]. Relay 0 reaches its surface at
/// t = 0.5 and slides on it while the others keep crossing theirs.
struct SlidingAmongSawtooth<const K: usize>;

impl<const K: usize> Model<K, K> for SlidingAmongSawtooth<K> {
    type Mode = bool;
    fn field(&self, positive: bool, _t: f64, _x: &State<K>) -> State<K> {
        State::<K>::from_fn(|i, _| match (i, positive) {
            (0, true) => -0.5,
            (0, false) => 1.5,
            _ => 1.0 + i as f64 / K as f64,
        })
    }
    fn surface(&self, i: usize, _t: f64, x: &State<K>) -> f64 {
        if i == 0 {
            x[0]
        } else {
            x[i] - 1.0
        }
    }
    fn surface_rate(&self, i: usize, _t: f64, _x: &State<K>, f: &State<K>) -> f64 {
        f[i]
    }
    fn watch(&self, _m: bool, i: usize) -> Watch {
        if i == 0 {
            Watch::Either
        } else {
            Watch::Rising
        }
    }
    fn transition(
        &self,
        positive: bool,
        i: usize,
        d: Direction,
        _t: f64,
        x: &State<K>,
    ) -> Transition<bool, K> {
        if i == 0 {
            return Transition::Switch(d == Direction::Rising);
        }
        let mut next = *x;
        next[i] = -1.0;
        Transition::Jump {
            mode: positive,
            state: next,
        }
    }
}

hybrid::model! {
    /// `x' = +1` below `x = 0`, `−1` above: the state reaches the surface and stays.
    model Attracting {
        state x;
        surface s = x;
        mode Below where s < 0 { d(x) = 1.0; }
        mode Above where s > 0 { d(x) = -1.0; }
    }
}

fn options() -> Options {
    Options::default().save_steps(false)
}

fn sawtooth<const K: usize>(
    c: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>,
) {
    let opts = options();
    let x0 = State::<K>::from_fn(|i, _| -1.0 + i as f64 / K as f64);
    let traj = simulate(&Sawtooth::<K>, Running, 0.0, x0, 2.0, &opts).unwrap();
    println!(
        "K = {K}: {} steps, {} events",
        traj.stats.steps_accepted, traj.stats.events
    );
    c.bench_with_input(BenchmarkId::new("sawtooth", K), &K, |b, _| {
        b.iter(|| simulate(black_box(&Sawtooth::<K>), Running, 0.0, x0, 2.0, &opts))
    });
}

fn sliding_among_sawtooth<const K: usize>(
    c: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>,
) {
    let opts = options();
    let mut x0 = State::<K>::from_fn(|i, _| -1.0 + i as f64 / K as f64);
    x0[0] = 0.25;
    let m = SlidingAmongSawtooth::<K>;
    let traj = simulate(&m, true, 0.0, x0, 2.0, &opts).unwrap();
    assert!(matches!(
        traj.last.motion,
        hybrid::Motion::Filippov(s) if s.surface == 0
    ));
    println!(
        "sliding among sawtooth, K = {K}: {} steps, {} events",
        traj.stats.steps_accepted, traj.stats.events
    );
    c.bench_with_input(BenchmarkId::new("one sliding", K), &K, |b, _| {
        b.iter(|| simulate(black_box(&m), true, 0.0, x0, 2.0, &opts))
    });
}

fn holding<const K: usize>(
    c: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>,
) {
    let opts = options();
    let x0 = State::<K>::from_fn(|i, _| 1.0 + i as f64);
    let all = (1u8 << K) - 1;
    // dᵢ = (i + 1)/(2K) − 1/4: every relay holds; from xᵢ = 1 + i each arrives by t ≈ 5.
    let m = RelayArray::<K>::decoupled(core::array::from_fn(|i| {
        (i + 1) as f64 / (2 * K) as f64 - 0.25
    }));
    let traj = simulate(&m, all, 0.0, x0, 20.0, &opts).unwrap();
    assert!(traj.last.x.amax() < 1e-9, "{}", traj.last.motion);
    println!(
        "all holding, K = {K}: {} steps, {} field evaluations, {} events",
        traj.stats.steps_accepted, traj.stats.field_evaluations, traj.stats.events
    );
    c.bench_with_input(BenchmarkId::new("all holding", K), &K, |b, _| {
        b.iter(|| simulate(black_box(&m), all, 0.0, x0, 20.0, &opts))
    });
}

fn bench(c: &mut Criterion) {
    let opts = options();
    let m = Evaporator::default();
    let x0 = Evaporator::state(0.0, 0.0);
    let mut g = c.benchmark_group("horizon-evaporator");
    for t_end in [60.0, 600.0] {
        let traj = simulate(&m, EvaporatorMode::Closed, 0.0, x0, t_end, &opts).unwrap();
        println!(
            "t_end = {t_end}: {} steps, {} field evaluations, {} events",
            traj.stats.steps_accepted, traj.stats.field_evaluations, traj.stats.events
        );
        g.bench_with_input(BenchmarkId::new("engine", t_end), &t_end, |b, &t_end| {
            b.iter(|| simulate(black_box(&m), EvaporatorMode::Closed, 0.0, x0, t_end, &opts))
        });
    }
    // The limit: the reduced ODE on the surface from the start of sliding to the same ends.
    let r = Reference::new(&m);
    let reduced = EvaporatorOnSurface::default();
    let p0 = EvaporatorOnSurface::state(r.p_slide);
    for t_end in [60.0, 600.0] {
        let run = |t_end| {
            simulate(
                black_box(&reduced),
                EvaporatorOnSurfaceMode::Sliding,
                r.t_slide,
                p0,
                t_end,
                &opts,
            )
        };
        let traj = run(t_end).unwrap();
        println!(
            "reduced ODE, t_end = {t_end}: {} steps, {} field evaluations",
            traj.stats.steps_accepted, traj.stats.field_evaluations
        );
        g.bench_with_input(
            BenchmarkId::new("reduced ODE", t_end),
            &t_end,
            |b, &t_end| b.iter(|| run(t_end)),
        );
    }
    g.finish();

    let mut g = c.benchmark_group("horizon-attracting");
    let a0 = Attracting::state(-1.0);
    for t_end in [10.0, 100.0, 1000.0] {
        let traj = simulate(&Attracting, AttractingMode::Below, 0.0, a0, t_end, &opts).unwrap();
        println!(
            "attracting, t_end = {t_end}: {} steps, {} field evaluations, {} events",
            traj.stats.steps_accepted, traj.stats.field_evaluations, traj.stats.events
        );
        g.bench_with_input(BenchmarkId::new("engine", t_end), &t_end, |b, &t_end| {
            b.iter(|| {
                simulate(
                    black_box(&Attracting),
                    AttractingMode::Below,
                    0.0,
                    a0,
                    t_end,
                    &opts,
                )
            })
        });
    }
    g.finish();

    let mut g = c.benchmark_group("surfaces");
    sawtooth::<1>(&mut g);
    sawtooth::<2>(&mut g);
    sawtooth::<4>(&mut g);
    sawtooth::<8>(&mut g);
    sawtooth::<16>(&mut g);
    sawtooth::<32>(&mut g);
    sawtooth::<64>(&mut g);
    sliding_among_sawtooth::<1>(&mut g);
    sliding_among_sawtooth::<2>(&mut g);
    sliding_among_sawtooth::<4>(&mut g);
    sliding_among_sawtooth::<8>(&mut g);
    sliding_among_sawtooth::<16>(&mut g);
    sliding_among_sawtooth::<32>(&mut g);
    sliding_among_sawtooth::<64>(&mut g);
    holding::<1>(&mut g);
    holding::<2>(&mut g);
    holding::<3>(&mut g);
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
