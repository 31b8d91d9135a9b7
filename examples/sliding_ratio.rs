//! Engine against the reduced ODE on the surface, timed interleaved (see
//! `hybrid-models/src/interleaved.rs`): the measure for comparing two versions of the engine
//! (BENCHMARKS.md, section 2). `cargo bench --bench sliding_cost` prints the same table after
//! its criterion groups.
//!
//! `cargo run --release --example sliding_ratio [rounds]` (default 400, about 40 s).

use hybrid_models::interleaved;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let rounds: usize = match std::env::args().nth(1) {
        Some(a) => a.parse()?,
        None => 400,
    };
    print!("{}", interleaved::sliding_ratios(rounds));
    Ok(())
}
