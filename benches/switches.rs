//! The cost of sliding on many switches against their number `k` (equivalent control,
//! `Motion::Held`), and against the reduced ODE of a stuck chain:
//!
//! * `relays/k`: `k` decoupled relays `xᵢ' = cᵢ − sign(xᵢ)` (`|cᵢ| < 1`), all holding from
//!   `x = 0` for 10 time units; the held state is at rest, so the steps are `h_max = 0.05`
//!   and the run measures the cost of a step of the held motion;
//! * `chain/k`: `2k` masses on a belt, the even ones stuck by their contacts for 10 time
//!   units while the odd ones oscillate between them (`4k` states, `k` held);
//! * `chain_reduced/k`: the same motion as the `2k`-state ODE of the odd masses alone, the
//!   stuck ones riding the belt in closed form, by the same stepper at the same tolerance;
//! * `chain_by_hand/k`: the same motion in the chain's own `4k` states, the equivalent
//!   control written out by hand (the stuck masses' `vᵢ' = 0`), one smooth mode: the cost of
//!   the dimension without that of the sliding machinery.
//!
//! * `stack/k`: `k + 1` masses stacked on a wall spring, each rubbing on the one below, all `k`
//!   contacts holding for 10 time units (the stack moves as one body): gains coupled along
//!   the chain, `M` tridiagonal and solved by the banded LU from `k = 8` on.
//!
//! `cargo bench --bench switches`; it prints the steps and evaluations per run, and
//! BENCHMARKS.md divides.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use hybrid::{simulate, Options, State};
use hybrid_models::switches::{Chain, ChainHeld, ChainReduced, Relays, Sides, Stack};
use std::hint::black_box;

type Group<'a> = criterion::BenchmarkGroup<'a, criterion::measurement::WallTime>;

fn options() -> Options {
    Options::default().rtol(1e-8).atol(1e-10).save_steps(false)
}

fn relays<const K: usize>(g: &mut Group<'_>) {
    let r = Relays::<K>::spread(0.0);
    let x0 = State::<K>::zeros();
    let opts = options().h_max(0.05);
    let run = || simulate(&r, Sides::all_positive(K), 0.0, x0, 10.0, &opts);
    let traj = run().unwrap();
    assert_eq!(traj.last.motion.codimension(), K);
    println!("relays k = {K}: {} steps", traj.stats.steps_accepted);
    g.bench_with_input(BenchmarkId::new("relays", K), &K, |b, _| {
        b.iter(|| black_box(run()))
    });
}

/// Masses at rest relative to the belt, the odd ones displaced by `0.1 sin(1.3 j)`.
fn chain_start<const N: usize>(vb: f64) -> State<N> {
    State::<N>::from_fn(|r, _| {
        if r < N / 2 {
            if r % 2 == 1 {
                0.1 * (1.3 * r as f64).sin()
            } else {
                0.0
            }
        } else {
            vb
        }
    })
}

fn chain<const K: usize, const N: usize, const R: usize>(g: &mut Group<'_>) {
    let c = Chain::<K, N> {
        k: 1.0,
        kw: 0.1,
        fs: 10.0,
        vb: 0.5,
    };
    let x0 = chain_start::<N>(c.vb);
    let opts = options();
    let run = || simulate(&c, Sides::all_positive(K), 0.0, x0, 10.0, &opts);
    let traj = run().unwrap();
    assert_eq!(traj.last.motion.codimension(), K);
    let reduced = ChainReduced::<K, R> {
        k: c.k,
        vb: c.vb,
        stuck0: [0.0; K],
    };
    let y0 = State::<R>::from_fn(|r, _| if r < K { x0[2 * r + 1] } else { c.vb });
    let run_reduced = || simulate(&reduced, (), 0.0, y0, 10.0, &opts);
    let limit = run_reduced().unwrap();
    // The same motion: the odd masses agree to the tolerance.
    for i in 0..K {
        let (a, b) = (traj.last.x[2 * i + 1], limit.last.x[i]);
        assert!((a - b).abs() < 1e-6, "k = {K}: {a} vs {b}");
    }
    println!(
        "chain k = {K}: {} steps, {} fields, {} surface values and rates; reduced {} steps, {} fields",
        traj.stats.steps_accepted,
        traj.stats.field_evaluations,
        traj.stats.surface_evaluations,
        limit.stats.steps_accepted,
        limit.stats.field_evaluations
    );
    g.bench_with_input(BenchmarkId::new("chain", K), &K, |b, _| {
        b.iter(|| black_box(run()))
    });
    g.bench_with_input(BenchmarkId::new("chain_reduced", K), &K, |b, _| {
        b.iter(|| black_box(run_reduced()))
    });
    let by_hand = ChainHeld::<K, N> { k: c.k, kw: c.kw };
    let run_by_hand = || simulate(&by_hand, (), 0.0, x0, 10.0, &opts);
    let hand = run_by_hand().unwrap();
    for i in 0..N {
        let (a, b) = (traj.last.x[i], hand.last.x[i]);
        assert!((a - b).abs() < 1e-6, "k = {K}, state {i}: {a} vs {b}");
    }
    println!(
        "chain k = {K}: held field by hand {} steps",
        hand.stats.steps_accepted
    );
    g.bench_with_input(BenchmarkId::new("chain_by_hand", K), &K, |b, _| {
        b.iter(|| black_box(run_by_hand()))
    });
}

fn stack<const K: usize, const N: usize>(g: &mut Group<'_>) {
    let m = Stack::<K, N> { kw: 1.0, fs: 2.0 };
    let x0 = State::<N>::from_fn(|r, _| if r < N / 2 { 1.0 } else { 0.0 });
    let opts = options();
    let run = || simulate(&m, Sides::all_positive(K), 0.0, x0, 10.0, &opts);
    let traj = run().unwrap();
    assert_eq!(traj.last.motion.codimension(), K);
    println!("stack k = {K}: {} steps", traj.stats.steps_accepted);
    g.bench_with_input(BenchmarkId::new("stack", K), &K, |b, _| {
        b.iter(|| black_box(run()))
    });
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("switches");
    g.sample_size(20);
    relays::<1>(&mut g);
    relays::<2>(&mut g);
    relays::<4>(&mut g);
    relays::<8>(&mut g);
    relays::<16>(&mut g);
    relays::<32>(&mut g);
    relays::<64>(&mut g);
    chain::<1, 4, 2>(&mut g);
    chain::<2, 8, 4>(&mut g);
    chain::<4, 16, 8>(&mut g);
    chain::<8, 32, 16>(&mut g);
    chain::<16, 64, 32>(&mut g);
    chain::<32, 128, 64>(&mut g);
    chain::<64, 256, 128>(&mut g);
    stack::<4, 10>(&mut g);
    stack::<8, 18>(&mut g);
    stack::<16, 34>(&mut g);
    stack::<32, 66>(&mut g);
    stack::<63, 128>(&mut g);
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
