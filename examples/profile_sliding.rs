//! A fixed workload for profiling the sliding path: the evaporator from the start of its sliding
//! motion for 200 time units, 200 times. Instruction counts are repeatable under
//! `valgrind --tool=callgrind target/release/examples/profile_sliding` (see BENCHMARKS.md).

mod models;

use hybrid::{simulate, Options};
use models::evaporator::{Evaporator, EvaporatorMode, Reference};

fn main() -> Result<(), hybrid::Error> {
    let m = Evaporator::default();
    let r = Reference::new(&m);
    let opts = Options {
        save_steps: false,
        ..Options::default()
    };
    let x0 = Evaporator::state(m.lth, r.p_slide);
    let mut sum = 0.0;
    let runs: usize = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(200);
    for _ in 0..runs {
        let traj = simulate(
            &m,
            EvaporatorMode::Open,
            r.t_slide,
            x0,
            r.t_slide + 200.0,
            &opts,
        )?;
        sum += traj.last.x[1];
    }
    println!("sum of final momenta: {sum}");
    Ok(())
}
