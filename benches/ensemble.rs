//! Ensembles: a parameter sweep of the evaporator over overflow level and inflow (a grid of
//! `Lth ∈ [0.09, 0.24]` × `fin ∈ [0.2, 0.3]`, 2 000 runs over `t ∈ [0, 60]`, most of them
//! sliding), sequentially and in parallel with rayon on all cores. Throughput is runs per
//! second; the speed-up is measured on this machine's cores.
//!
//! `cargo bench --bench ensemble`. Under `cargo test` the sweep has 49 runs.

use hybrid_models as models;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use hybrid::{simulate, Options};
use models::evaporator::{Evaporator, EvaporatorMode};
use rayon::prelude::*;

fn sweep(n_side: usize) -> Vec<Evaporator> {
    let mut models = Vec::with_capacity(n_side * n_side);
    for i in 0..n_side {
        for j in 0..n_side {
            let u = i as f64 / (n_side - 1) as f64;
            let v = j as f64 / (n_side - 1) as f64;
            models.push(Evaporator {
                lth: 0.09 + 0.15 * u,
                fin: 0.2 + 0.1 * v,
                ..Evaporator::default()
            });
        }
    }
    models
}

/// One run: the final momentum (so the work cannot be optimised away).
fn run(m: &Evaporator, opts: &Options) -> f64 {
    let x0 = Evaporator::state(0.0, 0.0);
    simulate(m, EvaporatorMode::Closed, 0.0, x0, 60.0, opts)
        .map(|t| t.last.x[1])
        .unwrap_or(f64::NAN)
}

fn bench(c: &mut Criterion) {
    let full = std::env::args().any(|a| a == "--bench");
    let models = sweep(if full { 45 } else { 7 }); // 2 025 or 49 runs
    let opts = Options::default().save_steps(false);
    let seq: Vec<f64> = models.iter().map(|m| run(m, &opts)).collect();
    let par: Vec<f64> = models.par_iter().map(|m| run(m, &opts)).collect();
    assert!(seq.iter().all(|v| v.is_finite()));
    assert_eq!(seq, par, "parallel runs give the same answers");
    println!(
        "{} runs on {} threads",
        models.len(),
        rayon::current_num_threads()
    );
    let mut g = c.benchmark_group("ensemble-evaporator");
    g.sample_size(10);
    g.throughput(Throughput::Elements(models.len() as u64));
    g.bench_function("sequential", |b| {
        b.iter(|| models.iter().map(|m| run(m, &opts)).sum::<f64>())
    });
    g.bench_function("rayon", |b| {
        b.iter(|| models.par_iter().map(|m| run(m, &opts)).sum::<f64>())
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
