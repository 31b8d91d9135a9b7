//! Two friction contacts that stick at once: two masses on one belt (`hybrid-models/src/
//! two_contacts.rs`), simulated by the engine — which slides on each contact's surface and on
//! their intersection — and by fixed-step forward Euler without sliding handling, which
//! chatters on both. Prints the engine's event log and the counts, and writes a figure of the
//! velocities.
//!
//! `cargo run --release --example two_contacts [output-folder]` (default `out/two_contacts`).

use hybrid_models as models;
mod plot;

use hybrid::{simulate, Options, Trajectory};
use models::two_contacts::{TwoContacts, TwoContactsMode};
use plot::{curve, panel, render, Figure, Res, ENGINE, EULER, GUIDE, SEED};
use plotters::style::RGBColor;
use std::path::PathBuf;

/// Velocity `i` of a trajectory: its accepted steps and dense output, in time order.
fn velocities(traj: &Trajectory<TwoContactsMode, 4>, i: usize) -> Vec<(f64, f64)> {
    let mut pts: Vec<(f64, f64)> = traj
        .outputs
        .iter()
        .chain(&traj.steps)
        .map(|s| (s.t, s.x[i]))
        .collect();
    pts.sort_by(|a, b| a.0.total_cmp(&b.0));
    pts
}

fn main() -> Res<()> {
    plot::register_font()?;
    let dir = PathBuf::from(
        std::env::args()
            .nth(1)
            .unwrap_or_else(|| "out/two_contacts".into()),
    );
    std::fs::create_dir_all(&dir)?;
    let m = TwoContacts::default();
    let t_end = 30.0;
    let x0 = TwoContacts::state(0.0, 0.0, 0.0, 0.0);
    let engine_opts = Options::default().output_times((0..=3000).map(|k| f64::from(k) * 0.01));
    let start = TwoContactsMode::BehindBehind;
    let engine = simulate(&m, start, 0.0, x0, t_end, &engine_opts)?;
    let euler = simulate(&m, start, 0.0, x0, t_end, &Options::naive_euler(0.01))?;
    println!("engine events:");
    for e in &engine.events {
        println!(
            "  t = {:9.5}  {:<13} {} -> {}",
            e.t,
            e.kind.to_string(),
            e.before,
            e.after
        );
    }
    for (name, t) in [("engine", &engine), ("forward Euler, T = 0.01", &euler)] {
        println!(
            "{name}: {} steps, {} field evaluations, {} mode switches, {:.2} time units sliding",
            t.stats.steps_accepted,
            t.stats.field_evaluations,
            t.stats.mode_switches,
            t.stats.sliding_time
        );
    }
    let belt = || curve("belt", GUIDE, vec![(0.0, m.vb), (t_end, m.vb)]);
    let mass = |i: usize, name: &str| {
        panel(
            &format!("{name}: velocity"),
            "t",
            "v",
            vec![
                belt(),
                curve("forward Euler, T = 0.01", EULER, velocities(&euler, i)),
                curve("engine", ENGINE, velocities(&engine, i)),
            ],
        )
    };
    let mut zoom = panel(
        "both on the belt: Euler chatters, the engine sticks",
        "t",
        "v",
        vec![
            belt(),
            curve("Euler, mass 1", EULER, velocities(&euler, 1)),
            curve(
                "Euler, mass 2",
                RGBColor(240, 150, 40),
                velocities(&euler, 3),
            ),
            curve("engine, mass 1", ENGINE, velocities(&engine, 1)),
            curve("engine, mass 2", SEED, velocities(&engine, 3)),
        ],
    );
    zoom.x_range = Some((0.0, 4.0));
    zoom.y_range = Some((m.vb - 0.012, m.vb + 0.006));
    render(
        &dir,
        &Figure {
            name: "two_contacts".into(),
            rows: 3,
            cols: 1,
            panels: vec![mass(1, "mass 1"), mass(3, "mass 2"), zoom],
        },
    )?;
    Ok(())
}
