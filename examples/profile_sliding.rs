//! A fixed workload for profiling the sliding path, `runs` times (default 200):
//!
//! * `evaporator` (default): the evaporator from the start of its sliding motion for 200 time
//!   units; `evaporator-reduced`: the reduced ODE on the surface over the same interval;
//! * `2d`: the 2-D Filippov system sliding from `(0, 0)` at `t = 1` to `t = 1.7`;
//!   `2d-reduced`: its reduced ODE.
//!
//! A third argument replaces the end time (to separate the fixed cost of a run from that of
//! its steps). Instruction counts are repeatable under
//! `valgrind --tool=callgrind target/release/examples/profile_sliding [runs] [problem] [t_end]`
//! (see BENCHMARKS.md).

use hybrid_models as models;

use hybrid::{simulate, Options};
use models::evaporator::{
    Evaporator, EvaporatorMode, EvaporatorOnSurface, EvaporatorOnSurfaceMode, Reference,
};
use models::filippov2d::{
    Filippov2d, Filippov2dMode, Filippov2dOnSurface, Filippov2dOnSurfaceMode,
};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let opts = Options::default().save_steps(false);
    let mut args = std::env::args().skip(1);
    let runs: usize = match args.next() {
        Some(a) => a.parse()?,
        None => 200,
    };
    let problem = args.next().unwrap_or_else(|| "evaporator".into());
    let t_end: Option<f64> = args.next().map(|a| a.parse()).transpose()?;
    let m = Evaporator::default();
    let r = Reference::new(&m);
    let (t0, t1) = (r.t_slide, t_end.unwrap_or(r.t_slide + 200.0));
    let t2 = t_end.unwrap_or(1.7);
    let mut sum = 0.0;
    for _ in 0..runs {
        sum += match problem.as_str() {
            "evaporator" => {
                let x0 = Evaporator::state(m.lth, r.p_slide);
                simulate(&m, EvaporatorMode::Open, t0, x0, t1, &opts)?
                    .last
                    .x[1]
            }
            "evaporator-reduced" => {
                let p0 = EvaporatorOnSurface::state(r.p_slide);
                let on = EvaporatorOnSurface::default();
                simulate(&on, EvaporatorOnSurfaceMode::Sliding, t0, p0, t1, &opts)?
                    .last
                    .x[0]
            }
            "2d" => {
                let x0 = Filippov2d::state(0.0, 0.0);
                simulate(&Filippov2d, Filippov2dMode::Above, 1.0, x0, t2, &opts)?
                    .last
                    .x[0]
            }
            "2d-reduced" => {
                let x0 = Filippov2dOnSurface::state(0.0);
                let mode = Filippov2dOnSurfaceMode::Sliding;
                simulate(&Filippov2dOnSurface, mode, 1.0, x0, t2, &opts)?
                    .last
                    .x[0]
            }
            other => return Err(format!("unknown problem {other:?}").into()),
        };
    }
    println!("sum of final values: {sum}");
    Ok(())
}
