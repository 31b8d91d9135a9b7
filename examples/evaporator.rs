//! The evaporator with overflow of the seed paper (Fig. 1), simulated by the engine and by
//! naive fixed-step forward Euler; prints both event logs and their statistics.
//!
//! State `x = (L, p)`: tank level and overflow-pipe momentum; surface `h = L − Lth`.
//!
//! * mode `Closed` (`L < Lth`): `p' = −(Rpipe/I) p`, `L' = −L/(Rb C) + fin/C`
//! * mode `Open` (`L > Lth`): `p' = −(Rpipe/I) p + L`, `L' = −p/(I C) − L/(Rb C) + fin/C`
//!
//! With the parameters of seed Fig. 10 and `Lth = 0.15` (between the steady levels of the two
//! modes, 0.0833 and 0.25) both fields push into the surface once `p` is large enough, and the
//! exact solution slides along `L = Lth`.
//!
//! The model is `hybrid-models/src/evaporator.rs`. Run with
//! `cargo run --release --example evaporator`.

use hybrid_models as models;

use hybrid::{simulate, Options, Trajectory};
use models::evaporator::{Evaporator, EvaporatorMode};

fn report(name: &str, traj: &Trajectory<EvaporatorMode, 2>, max_events: usize) {
    println!("== {name}");
    for e in traj.events.iter().take(max_events) {
        println!(
            "  t = {:9.5}  {:<14} {} -> {}   L = {:.6}, p = {:.6}",
            e.t,
            e.kind.to_string(),
            e.before,
            e.after,
            e.x[0],
            e.x[1]
        );
    }
    if traj.events.len() > max_events {
        println!("  ... {} more events", traj.events.len() - max_events);
    }
    let s = &traj.stats;
    println!(
        "  steps {} (+{} rejected), field evaluations {}, mode switches {}, time sliding {:.3}",
        s.steps_accepted, s.steps_rejected, s.field_evaluations, s.mode_switches, s.sliding_time
    );
    println!(
        "  final: t = {}, L = {:.9}, p = {:.9}, {}",
        traj.last.t, traj.last.x[0], traj.last.x[1], traj.last.motion
    );
}

fn main() -> Result<(), hybrid::Error> {
    let model = Evaporator::default();
    let x0 = Evaporator::state(0.0, 0.0);
    let t_end = 60.0;
    let engine = simulate(
        &model,
        EvaporatorMode::Closed,
        0.0,
        x0,
        t_end,
        &Options::default(),
    )?;
    report(
        "engine (Dormand-Prince 5(4), Filippov sliding)",
        &engine,
        20,
    );
    let naive = simulate(
        &model,
        EvaporatorMode::Closed,
        0.0,
        x0,
        t_end,
        &Options::naive_euler(0.025),
    )?;
    report("naive forward Euler, T = 0.025", &naive, 8);
    Ok(())
}
