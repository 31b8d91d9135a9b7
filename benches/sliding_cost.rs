//! Sliding cost vs the limit: the engine following a sliding motion (Filippov's equivalent
//! field on the surface, projection, exit monitoring) against the reduced smooth ODE on the
//! surface integrated directly by the same Dormand–Prince stepper at the same tolerance.
//!
//! * evaporator: from the sliding start on `L = Lth` (seed Fig. 10 parameters, `Lth = 0.15`)
//!   for 200 time units, vs `p' = −(Rpipe/I) p + I (fin − Lth/Rb) Lth / p`;
//! * the 2-D closed-form Filippov system of the tests: sliding from `(0, 0)` at `t = 1` to
//!   `t = 1.7` (exit at 1.75), vs `x₁' = 2/(2 − x₁)`;
//! * a larger model: a chain of five masses (ten states, nonlinear springs) whose first mass
//!   sticks to a belt for 100 time units, vs the nine-state chain with that mass stuck.
//!
//! A third variant of each, the sliding field written out by hand as one smooth mode in the
//! model's own coordinates, separates the cost of the extra dimension from that of the sliding
//! machinery.
//!
//! `cargo bench --bench sliding_cost`; ratios in BENCHMARKS.md. After the criterion groups it
//! prints the engine/limit ratios timed interleaved ([`interleaved`]), the steadier measure.

use hybrid_models as models;
use hybrid_models::interleaved;

use criterion::{criterion_group, Criterion};
use hybrid::{simulate, Motion, Options};
use models::evaporator::{
    Evaporator, EvaporatorMode, EvaporatorOnSurface, EvaporatorOnSurfaceMode,
    EvaporatorSlidingField, EvaporatorSlidingFieldMode, Reference,
};
use models::filippov2d::{
    Filippov2d, Filippov2dMode, Filippov2dOnSurface, Filippov2dOnSurfaceMode,
    Filippov2dSlidingField, Filippov2dSlidingFieldMode,
};
use std::hint::black_box;

hybrid::model! {
    /// Five unit masses in a chain of nonlinear springs (`f(d) = k d + kn d³`) and dampers `c`;
    /// mass 1 is tied to a wall by `k0` and rides a belt moving at `vb` with Coulomb friction
    /// `fs`. Surface: its velocity relative to the belt. While it sticks (Filippov sliding on
    /// `v1 = vb`) the other four masses go on oscillating.
    model BeltChain {
        param k0: f64 = 1.0;
        param k: f64 = 4.0;
        param kn: f64 = 2.0;
        param c: f64 = 0.05;
        param fs: f64 = 3.0;
        param vb: f64 = 0.01;
        state x1, v1, x2, v2, x3, v3, x4, v4, x5, v5;
        surface relative = v1 - vb;
        mode Back where relative < 0 {
            let (d1, d2, d3, d4) = (x2 - x1, x3 - x2, x4 - x3, x5 - x4);
            let f1 = k * d1 + kn * d1 * d1 * d1 + c * (v2 - v1);
            let f2 = k * d2 + kn * d2 * d2 * d2 + c * (v3 - v2);
            let f3 = k * d3 + kn * d3 * d3 * d3 + c * (v4 - v3);
            let f4 = k * d4 + kn * d4 * d4 * d4 + c * (v5 - v4);
            d(x1) = v1; d(v1) = -k0 * x1 + f1 + fs;
            d(x2) = v2; d(v2) = f2 - f1;
            d(x3) = v3; d(v3) = f3 - f2;
            d(x4) = v4; d(v4) = f4 - f3;
            d(x5) = v5; d(v5) = -f4;
        }
        mode Ahead where relative > 0 {
            let (d1, d2, d3, d4) = (x2 - x1, x3 - x2, x4 - x3, x5 - x4);
            let f1 = k * d1 + kn * d1 * d1 * d1 + c * (v2 - v1);
            let f2 = k * d2 + kn * d2 * d2 * d2 + c * (v3 - v2);
            let f3 = k * d3 + kn * d3 * d3 * d3 + c * (v4 - v3);
            let f4 = k * d4 + kn * d4 * d4 * d4 + c * (v5 - v4);
            d(x1) = v1; d(v1) = -k0 * x1 + f1 - fs;
            d(x2) = v2; d(v2) = f2 - f1;
            d(x3) = v3; d(v3) = f3 - f2;
            d(x4) = v4; d(v4) = f4 - f3;
            d(x5) = v5; d(v5) = -f4;
        }
    }
}

hybrid::model! {
    /// The chain with mass 1 stuck to the belt: `x1' = vb`, `v1 = vb` eliminated.
    model BeltChainStuck {
        param k: f64 = 4.0;
        param kn: f64 = 2.0;
        param c: f64 = 0.05;
        param vb: f64 = 0.01;
        state x1, x2, v2, x3, v3, x4, v4, x5, v5;
        mode Stuck {
            let (d1, d2, d3, d4) = (x2 - x1, x3 - x2, x4 - x3, x5 - x4);
            let f1 = k * d1 + kn * d1 * d1 * d1 + c * (v2 - vb);
            let f2 = k * d2 + kn * d2 * d2 * d2 + c * (v3 - v2);
            let f3 = k * d3 + kn * d3 * d3 * d3 + c * (v4 - v3);
            let f4 = k * d4 + kn * d4 * d4 * d4 + c * (v5 - v4);
            d(x1) = vb;
            d(x2) = v2; d(v2) = f2 - f1;
            d(x3) = v3; d(v3) = f3 - f2;
            d(x4) = v4; d(v4) = f4 - f3;
            d(x5) = v5; d(v5) = -f4;
        }
    }
}

fn options() -> Options {
    Options::default().save_steps(false)
}

fn bench(c: &mut Criterion) {
    let opts = options();

    let m = Evaporator::default();
    let r = Reference::new(&m);
    let (t0, t1) = (r.t_slide, r.t_slide + 200.0);
    let x0 = Evaporator::state(m.lth, r.p_slide);
    let reduced = EvaporatorOnSurface::default();
    let p0 = EvaporatorOnSurface::state(r.p_slide);
    // Both follow the same motion: check before timing.
    let full = simulate(&m, EvaporatorMode::Open, t0, x0, t1, &opts).unwrap();
    assert!(matches!(full.last.motion, Motion::Filippov(_)));
    let red = simulate(
        &reduced,
        EvaporatorOnSurfaceMode::Sliding,
        t0,
        p0,
        t1,
        &opts,
    )
    .unwrap();
    assert!((full.last.x[1] - red.last.x[0]).abs() < 1e-8);
    eprintln!(
        "evaporator: engine {} steps, {} field evaluations; reduced {} steps, {} evaluations",
        full.stats.steps_accepted,
        full.stats.field_evaluations,
        red.stats.steps_accepted,
        red.stats.field_evaluations
    );
    let mut g = c.benchmark_group("sliding-evaporator");
    g.bench_function("engine", |b| {
        b.iter(|| simulate(black_box(&m), EvaporatorMode::Open, t0, x0, t1, &opts))
    });
    g.bench_function("reduced ODE", |b| {
        b.iter(|| {
            simulate(
                black_box(&reduced),
                EvaporatorOnSurfaceMode::Sliding,
                t0,
                p0,
                t1,
                &opts,
            )
        })
    });
    let field = EvaporatorSlidingField::default();
    g.bench_function("sliding field in full coordinates", |b| {
        b.iter(|| {
            simulate(
                black_box(&field),
                EvaporatorSlidingFieldMode::Sliding,
                t0,
                x0,
                t1,
                &opts,
            )
        })
    });
    g.finish();

    let x0 = Filippov2d::state(0.0, 0.0);
    let full = simulate(&Filippov2d, Filippov2dMode::Above, 1.0, x0, 1.7, &opts).unwrap();
    let red = simulate(
        &Filippov2dOnSurface,
        Filippov2dOnSurfaceMode::Sliding,
        1.0,
        Filippov2dOnSurface::state(0.0),
        1.7,
        &opts,
    )
    .unwrap();
    assert!((full.last.x[0] - red.last.x[0]).abs() < 1e-8);
    eprintln!(
        "2-D: engine {} steps, {} field evaluations; reduced {} steps, {} evaluations",
        full.stats.steps_accepted,
        full.stats.field_evaluations,
        red.stats.steps_accepted,
        red.stats.field_evaluations
    );
    let mut g = c.benchmark_group("sliding-2d");
    g.bench_function("engine", |b| {
        b.iter(|| {
            simulate(
                black_box(&Filippov2d),
                Filippov2dMode::Above,
                1.0,
                x0,
                1.7,
                &opts,
            )
        })
    });
    let y0 = Filippov2dOnSurface::state(0.0);
    g.bench_function("reduced ODE", |b| {
        b.iter(|| {
            simulate(
                black_box(&Filippov2dOnSurface),
                Filippov2dOnSurfaceMode::Sliding,
                1.0,
                y0,
                1.7,
                &opts,
            )
        })
    });
    g.bench_function("sliding field in full coordinates", |b| {
        b.iter(|| {
            simulate(
                black_box(&Filippov2dSlidingField),
                Filippov2dSlidingFieldMode::Sliding,
                1.0,
                x0,
                1.7,
                &opts,
            )
        })
    });
    g.finish();
}

/// The belt chain stuck for 100 time units (mass 1 from `x1 = 0`, the others displaced),
/// engine vs the reduced 9-state ODE.
fn chain(c: &mut Criterion) {
    let opts = options();
    let m = BeltChain::default();
    let (t0, t1) = (0.0, 100.0);
    let x0 = BeltChain::state(0.0, m.vb, 0.3, 0.0, -0.2, 0.0, 0.4, 0.0, 0.1, 0.0);
    let reduced = BeltChainStuck::default();
    let y0 = BeltChainStuck::state(0.0, 0.3, 0.0, -0.2, 0.0, 0.4, 0.0, 0.1, 0.0);
    let full = simulate(&m, BeltChainMode::Ahead, t0, x0, t1, &opts).unwrap();
    assert!(matches!(full.last.motion, Motion::Filippov(_)));
    assert_eq!(full.events.len(), 1, "{:?}", full.events);
    let red = simulate(&reduced, BeltChainStuckMode::Stuck, t0, y0, t1, &opts).unwrap();
    for (i, j) in [(0, 0), (2, 1), (5, 4), (9, 8)] {
        assert!((full.last.x[i] - red.last.x[j]).abs() < 1e-6, "{i}");
    }
    eprintln!(
        "chain: engine {} steps, {} field evaluations; reduced {} steps, {} evaluations",
        full.stats.steps_accepted,
        full.stats.field_evaluations,
        red.stats.steps_accepted,
        red.stats.field_evaluations
    );
    let mut g = c.benchmark_group("sliding-chain");
    g.bench_function("engine", |b| {
        b.iter(|| simulate(black_box(&m), BeltChainMode::Ahead, t0, x0, t1, &opts))
    });
    g.bench_function("reduced ODE", |b| {
        b.iter(|| {
            simulate(
                black_box(&reduced),
                BeltChainStuckMode::Stuck,
                t0,
                y0,
                t1,
                &opts,
            )
        })
    });
    g.finish();
}

criterion_group!(benches, bench, chain);

/// The criterion groups, then the engine/limit ratios timed interleaved (400 rounds under
/// `cargo bench`; 2, unoptimised, in the test run of `cargo test --all-targets`, where
/// criterion runs each benchmark once): criterion times the engine and the reduced ODE seconds apart, and on this
/// machine their ratio moves with the other load by 10–15 % between runs.
fn main() {
    benches();
    Criterion::default().configure_from_args().final_summary();
    if std::env::args().any(|a| a == "--bench") {
        print!("{}", interleaved::sliding_ratios(400));
    } else {
        let table = interleaved::sliding_ratios(2);
        print!("(test run, not a measurement)\n{table}");
    }
}
