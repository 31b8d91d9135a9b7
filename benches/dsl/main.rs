//! Generated code vs hand-written vs dynamic: the same evaporator (sliding from t ≈ 14.6 on) on
//! the same solver (Dormand–Prince, Filippov sliding, default tolerances) over `[0, 200]`.
//!
//! `cargo bench --bench dsl`; ratios in BENCHMARKS.md.

mod evaporator;

use criterion::{criterion_group, criterion_main, Criterion};
use evaporator::{EvaporatorDyn, EvaporatorHand, EvaporatorMacro, EvaporatorMacroMode, Overflow};
use hybrid::{simulate, Options};
use std::hint::black_box;

const T_END: f64 = 200.0;

fn options() -> Options {
    Options::default().save_steps(false)
}

fn bench(c: &mut Criterion) {
    let opts = options();
    let x0 = EvaporatorMacro::state(0.0, 0.0);
    let (m, h, d) = (
        EvaporatorMacro::default(),
        EvaporatorHand::default(),
        EvaporatorDyn::default(),
    );
    // Same operations, same answer: check before timing. The dynamic model's sliding velocity
    // (Filippov's formula from both fields) rounds differently.
    let a = simulate(&m, EvaporatorMacroMode::Closed, 0.0, x0, T_END, &opts).unwrap();
    let b = simulate(&h, Overflow::Closed, 0.0, x0, T_END, &opts).unwrap();
    let e = simulate(&d, 0usize, 0.0, x0, T_END, &opts).unwrap();
    assert_eq!(a.last.x, b.last.x);
    assert_eq!(a.stats, b.stats);
    assert!(
        (a.last.x - e.last.x).amax() < 1e-12,
        "{} vs {}",
        a.last.x,
        e.last.x
    );
    assert_eq!(a.stats.steps_accepted, e.stats.steps_accepted);

    let mut g = c.benchmark_group("evaporator");
    g.bench_function("macro", |bn| {
        bn.iter(|| {
            simulate(
                black_box(&m),
                EvaporatorMacroMode::Closed,
                0.0,
                x0,
                T_END,
                &opts,
            )
        })
    });
    g.bench_function("hand-written", |bn| {
        bn.iter(|| simulate(black_box(&h), Overflow::Closed, 0.0, x0, T_END, &opts))
    });
    g.bench_function("dyn", |bn| {
        bn.iter(|| simulate(black_box(&d), 0usize, 0.0, x0, T_END, &opts))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
