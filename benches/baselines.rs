//! Against the baselines at equal accuracy, on the evaporator's sliding problem (seed Fig. 10
//! parameters, `Lth = 0.15`, `t ∈ [0, 16]`: crossing at 13.7, sliding from 14.6):
//!
//! * the engine (Dormand–Prince + Filippov sliding) at `rtol = 1e-4, atol = 1e-6`;
//! * fixed-step forward Euler and RK4 without sliding handling (the mode switches at the end of
//!   the step in which the level crosses), at the largest step `T/2ᵏ` whose error does not
//!   exceed the engine's;
//! * the seed's Algorithm 1 (Euler, bisection along the surface), likewise;
//! * adaptive Dormand–Prince restarted at every located crossing without sliding handling, at
//!   the engine's tolerance: at the sliding point every restart crosses back at once, and the
//!   run stalls there (stopped by the limit of 100 events at one instant).
//!
//! The error is the largest state error at `t = 16` against the closed form. Setup prints the
//! steps, evaluations and errors (BENCHMARKS.md); criterion times each configuration.
//! `cargo bench --bench baselines`. Under `cargo test` (no `--bench`) every configuration runs
//! once at a loose engine tolerance, so the benchmark cannot rot.

use hybrid_models as models;

use criterion::{criterion_group, criterion_main, Criterion};
use hybrid::{simulate, Error, Method, Options, SlidingMethod, Stats};
use models::evaporator::{Evaporator, EvaporatorMode, Reference};
use std::hint::black_box;

const T_END: f64 = 16.0;

/// Error at `T_END` (or the time reached and the statistics when a limit stopped the run).
fn measure(m: &Evaporator, r: &Reference, opts: &Options) -> (f64, Stats, f64) {
    let x0 = Evaporator::state(0.0, 0.0);
    match simulate(m, EvaporatorMode::Closed, 0.0, x0, T_END, opts) {
        Ok(traj) => {
            let e = r.state(m, T_END);
            let err = (traj.last.x[0] - e[0])
                .abs()
                .max((traj.last.x[1] - e[1]).abs());
            (err, traj.stats, T_END)
        }
        Err(f) => match f.error {
            Error::EventLimit { at, .. } => (f64::INFINITY, Stats::default(), at.t),
            e => panic!("{e}"),
        },
    }
}

fn fixed(method: Method, sliding: SlidingMethod) -> Options {
    Options::default()
        .method(method)
        .sliding(sliding)
        .locate_events(sliding != SlidingMethod::Off)
        .save_steps(false)
        .max_steps(usize::MAX)
}

fn euler(step: f64) -> Options {
    fixed(Method::Euler { step }, SlidingMethod::Off)
}

fn rk4(step: f64) -> Options {
    fixed(Method::Rk4 { step }, SlidingMethod::Off)
}

fn seed(step: f64) -> Options {
    Options::seed_algorithm(step, 30)
        .save_steps(false)
        .max_steps(usize::MAX)
}

/// The largest step `0.025/2ᵏ` whose error is at most `target`.
fn matching_step(
    m: &Evaporator,
    r: &Reference,
    target: f64,
    options: impl Fn(f64) -> Options,
) -> (f64, f64, Stats) {
    let mut step = 0.025;
    loop {
        let (err, stats, _) = measure(m, r, &options(step));
        if err <= target {
            return (step, err, stats);
        }
        step /= 2.0;
        assert!(step > 1e-9, "no convergence");
    }
}

fn bench(c: &mut Criterion) {
    let full = std::env::args().any(|a| a == "--bench");
    let m = Evaporator::default();
    let r = Reference::new(&m);
    let x0 = Evaporator::state(0.0, 0.0);
    let (rtol, atol) = if full { (1e-4, 1e-6) } else { (1e-2, 1e-3) };
    let engine = Options::default().rtol(rtol).atol(atol).save_steps(false);
    let (target, stats, _) = measure(&m, &r, &engine);
    println!(
        "engine: error {target:.2e}, {} evaluations, {} steps",
        stats.field_evaluations, stats.steps_accepted
    );
    let mut configs: Vec<(String, Options)> = vec![("engine".into(), engine.clone())];
    for (name, make) in [
        ("forward Euler", &euler as &dyn Fn(f64) -> Options),
        ("RK4", &rk4),
        ("seed Algorithm 1", &seed),
    ] {
        let (step, err, stats) = matching_step(&m, &r, target, make);
        println!(
            "{name}: step {step:.3e}, error {err:.2e}, {} evaluations, {} steps, {} switches",
            stats.field_evaluations, stats.steps_accepted, stats.mode_switches
        );
        configs.push((format!("{name} (T = {step:.2e})"), make(step)));
    }
    let restarts = Options::default()
        .rtol(rtol)
        .atol(atol)
        .sliding(SlidingMethod::Off)
        .max_events(20_000)
        .save_steps(false);
    let (_, _, reached) = measure(&m, &r, &restarts);
    println!("Dormand-Prince with restarts: stalled at t = {reached:.6} of {T_END}");
    configs.push(("Dormand-Prince, restarts, no sliding".into(), restarts));

    let mut g = c.benchmark_group("baselines-evaporator");
    g.sample_size(10);
    for (name, opts) in &configs {
        g.bench_function(name.as_str(), |b| {
            b.iter(|| simulate(black_box(&m), EvaporatorMode::Closed, 0.0, x0, T_END, opts))
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
