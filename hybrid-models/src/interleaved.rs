//! Engine against the reduced ODE on the surface, timed interleaved: batches of runs of the
//! engine and of the limit alternate, `rounds` times, and each keeps its fastest batch. On a
//! machine whose other load comes and goes, the minima of interleaved batches move by about 1 %
//! between invocations where criterion's medians of separately timed benchmarks move by 10–15 %
//! (BENCHMARKS.md, section 2). Used by `benches/sliding_cost.rs`, which prints the table after
//! its criterion groups, and `examples/sliding_ratio.rs`, which compares versions of the engine.
//!
//! The problems: the evaporator from the start of its sliding for 200 time units, the 2-D
//! closed-form system sliding from `t = 1` to `t = 1.7` (also from `t = 1` to `1 + 1e-7`, one
//! step: the fixed cost of a run), and a contact: a mass riding a platform `a sin ωt` after an
//! impact (`e = ½`) from `t = 0` to `0.09`, before its lift-off at `0.0961`, against its
//! contact motion written out as a smooth mode (`y' = v`, `v' = c''(t)`).

use crate::evaporator::{
    Evaporator, EvaporatorMode, EvaporatorOnSurface, EvaporatorOnSurfaceMode, Reference,
};
use crate::filippov2d::{Filippov2d, Filippov2dMode, Filippov2dOnSurface, Filippov2dOnSurfaceMode};
use crate::rider::{Rider, RiderMode, RiderOnPlatform, RiderOnPlatformMode};
use hybrid::{simulate, Motion, Options};
use std::hint::black_box;
use std::time::Instant;

/// The fastest of `rounds` batches of `n` calls of each of `runs`, interleaved, in µs per call.
fn fastest<const K: usize>(rounds: usize, runs: [(usize, &dyn Fn()); K]) -> [f64; K] {
    let mut best = [f64::INFINITY; K];
    for _ in 0..rounds {
        for (k, (n, run)) in runs.iter().enumerate() {
            let start = Instant::now();
            for _ in 0..*n {
                run();
            }
            best[k] = best[k].min(start.elapsed().as_secs_f64() * 1e6 / *n as f64);
        }
    }
    best
}

/// The engine/limit table: evaporator and 2-D system, engine and reduced ODE, each the
/// fastest of `rounds` interleaved batches.
pub fn sliding_ratios(rounds: usize) -> String {
    let opts = Options::default().save_steps(false);
    let m = Evaporator::default();
    let r = Reference::new(&m);
    let (t0, t1) = (r.t_slide, r.t_slide + 200.0);
    let x0 = Evaporator::state(m.lth, r.p_slide);
    let on = EvaporatorOnSurface::default();
    let p0 = EvaporatorOnSurface::state(r.p_slide);
    let y0 = Filippov2d::state(0.0, 0.0);
    let z0 = Filippov2dOnSurface::state(0.0);
    let engine_2d = |t_end: f64| {
        let run = simulate(&Filippov2d, Filippov2dMode::Above, 1.0, y0, t_end, &opts);
        black_box(run.expect("the 2-D system slides"));
    };
    let reduced_2d = |t_end: f64| {
        let mode = Filippov2dOnSurfaceMode::Sliding;
        let run = simulate(black_box(&Filippov2dOnSurface), mode, 1.0, z0, t_end, &opts);
        black_box(run.expect("the reduced ODE runs"));
    };
    let rider = Rider::default();
    let on_platform = RiderOnPlatform::default();
    let c0 = Rider::state(0.0, rider.a * rider.w);
    let engine_contact = || simulate(&rider, RiderMode::Free, 0.0, c0, 0.09, &opts);
    let reduced_contact = || {
        simulate(
            &on_platform,
            RiderOnPlatformMode::Riding,
            0.0,
            c0,
            0.09,
            &opts,
        )
    };
    // Both follow the same motion: checked before timing.
    let (full, red) = (engine_contact().unwrap(), reduced_contact().unwrap());
    assert!(matches!(full.last.motion, Motion::Constrained(_)));
    assert!((full.last.x - red.last.x).amax() < 1e-8);
    let [ev, ev_reduced, d2, d2_reduced, d2_one, d2_one_reduced, ct, ct_reduced] = fastest(
        rounds,
        [
            (200, &|| {
                let run = simulate(black_box(&m), EvaporatorMode::Open, t0, x0, t1, &opts);
                black_box(run.expect("the evaporator slides"));
            }),
            (200, &|| {
                let mode = EvaporatorOnSurfaceMode::Sliding;
                let run = simulate(black_box(&on), mode, t0, p0, t1, &opts);
                black_box(run.expect("the reduced ODE runs"));
            }),
            (2000, &|| engine_2d(1.7)),
            (2000, &|| reduced_2d(1.7)),
            (2000, &|| engine_2d(1.0 + 1e-7)),
            (2000, &|| reduced_2d(1.0 + 1e-7)),
            (1000, &|| {
                black_box(black_box(&engine_contact)().expect("the rider rides"));
            }),
            (1000, &|| {
                black_box(black_box(&reduced_contact)().expect("the smooth mode runs"));
            }),
        ],
    );
    format!(
        "fastest of {rounds} interleaved batches, µs per run (engine / reduced ODE = ratio)\n\
         evaporator, 200 time units: {ev:.3} / {ev_reduced:.3} = {:.3}\n\
         2-D, t = 1 to 1.7:          {d2:.3} / {d2_reduced:.3} = {:.3}\n\
         2-D, one step (fixed cost): {d2_one:.3} / {d2_one_reduced:.3} = {:.3}\n\
         contact, rider to t = 0.09: {ct:.3} / {ct_reduced:.3} = {:.3}\n",
        ev / ev_reduced,
        d2 / d2_reduced,
        d2_one / d2_one_reduced,
        ct / ct_reduced
    )
}
