//! The engine on the problems of the SciPy peer (`benches/peers/scipy_peer.py`), at the same
//! tolerances (`rtol = 1e-8`, `atol = 1e-10`, the engine's defaults): the evaporator sliding
//! (`Lth = 0.15`, `t ∈ [0, 16]`), the evaporator crossing once (`Lth = 0.08`, `t ∈ [0, 60]`),
//! and the bouncing ball (`e = 0.8`, `t ∈ [0, 3]`). Setup prints steps, field evaluations and
//! events; `bash benches/peers/run.sh` runs the peer and then this benchmark.

use hybrid_models as models;

use criterion::{criterion_group, criterion_main, Criterion};
use hybrid::{simulate, Options, Stats};
use models::ball::{Ball, BallMode};
use models::evaporator::{Evaporator, EvaporatorMode};
use std::hint::black_box;

fn report(name: &str, stats: &Stats) {
    println!(
        "{name}: {} steps, {} field evaluations, {} events, {:.3} time sliding",
        stats.steps_accepted, stats.field_evaluations, stats.events, stats.sliding_time
    );
}

fn bench(c: &mut Criterion) {
    let opts = Options::default().save_steps(false);
    let sliding = Evaporator::default();
    let crossing = Evaporator {
        lth: 0.08,
        ..Evaporator::default()
    };
    let ball = Ball::default();
    let x0 = Evaporator::state(0.0, 0.0);
    let b0 = Ball::state(1.0, 0.0);
    let run =
        |m: &Evaporator, t_end: f64| simulate(m, EvaporatorMode::Closed, 0.0, x0, t_end, &opts);
    report("evaporator-sliding", &run(&sliding, 16.0).unwrap().stats);
    report("evaporator-crossing", &run(&crossing, 60.0).unwrap().stats);
    let traj = simulate(&ball, BallMode::Flight, 0.0, b0, 3.0, &opts).unwrap();
    report("ball", &traj.stats);

    let mut g = c.benchmark_group("peer-problems");
    g.bench_function("evaporator-sliding", |b| {
        b.iter(|| run(black_box(&sliding), 16.0))
    });
    g.bench_function("evaporator-crossing", |b| {
        b.iter(|| run(black_box(&crossing), 60.0))
    });
    g.bench_function("ball", |b| {
        b.iter(|| simulate(black_box(&ball), BallMode::Flight, 0.0, b0, 3.0, &opts))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
