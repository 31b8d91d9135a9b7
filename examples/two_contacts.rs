//! Two friction contacts that stick at once: two masses on one belt (`examples/models/
//! two_contacts.rs`), simulated by the engine — which slides on each contact's surface and on
//! their intersection — and by fixed-step forward Euler without sliding handling, which
//! chatters on both. Prints the engine's event log and the counts, and writes a figure of the
//! velocities.
//!
//! `cargo run --release --example two_contacts [output-folder]` (default `out/two_contacts`).

mod models;

use hybrid::{simulate, Options, Trajectory};
use models::two_contacts::{TwoContacts, TwoContactsMode};
use plotters::prelude::*;
use std::error::Error;
use std::path::PathBuf;

type Curve = (String, RGBColor, Vec<(f64, f64)>);

/// A panel: title, time range, velocity range (`None`: from the data, with room for the
/// legend) and curves.
type Panel = (String, (f64, f64), Option<(f64, f64)>, Vec<Curve>);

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

fn draw<DB: DrawingBackend>(
    root: DrawingArea<DB, plotters::coord::Shift>,
    panels: &[Panel],
) -> Result<(), Box<dyn Error>>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    for (area, (title, (t0, t1), range, curves)) in
        root.split_evenly((panels.len(), 1)).iter().zip(panels)
    {
        let inside = |p: &&(f64, f64)| p.0 >= *t0 && p.0 <= *t1;
        let (lo, hi) = range.unwrap_or_else(|| {
            let values = curves
                .iter()
                .flat_map(|c| c.2.iter().filter(inside).map(|p| p.1));
            let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                (a.min(v), b.max(v))
            });
            (lo - 0.05 * (hi - lo), hi + 0.5 * (hi - lo))
        });
        let (t0, t1) = (*t0, *t1);
        let mut chart = ChartBuilder::on(area)
            .caption(title, ("sans-serif", 18))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(64)
            .build_cartesian_2d(t0..t1, lo..hi)?;
        chart
            .configure_mesh()
            .x_desc("t")
            .y_desc("velocity")
            .label_style(("sans-serif", 13))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()?;
        for (label, color, points) in curves {
            let color = *color;
            // Runs of points inside the panel, drawn apart: plotters would pull the points
            // outside onto the border and draw them there.
            let shown = |p: &(f64, f64)| inside(&p) && (lo..=hi).contains(&p.1);
            let runs = points
                .chunk_by(|a, b| shown(a) == shown(b))
                .filter(|run| shown(&run[0]));
            for (k, run) in runs.enumerate() {
                let series = chart
                    .draw_series(LineSeries::new(run.iter().copied(), color.stroke_width(1)))?;
                if k == 0 {
                    series.label(label.as_str()).legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 18, y)], color.stroke_width(2))
                    });
                }
            }
        }
        chart
            .configure_series_labels()
            .label_font(("sans-serif", 13))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .position(SeriesLabelPosition::UpperRight)
            .draw()?;
    }
    root.present()?;
    Ok(())
}

fn main() -> Result<(), Box<dyn Error>> {
    plotters::style::register_font("sans-serif", FontStyle::Normal, dejavu::sans::regular())
        .map_err(|_| "cannot register the font")?;
    let dir = PathBuf::from(
        std::env::args()
            .nth(1)
            .unwrap_or_else(|| "out/two_contacts".into()),
    );
    std::fs::create_dir_all(&dir)?;
    let m = TwoContacts::default();
    let t_end = 30.0;
    let x0 = TwoContacts::state(0.0, 0.0, 0.0, 0.0);
    let engine_opts = Options {
        output_times: (0..=3000).map(|k| f64::from(k) * 0.01).collect(),
        ..Options::default()
    };
    let engine = simulate(
        &m,
        TwoContactsMode::BehindBehind,
        0.0,
        x0,
        t_end,
        &engine_opts,
    )?;
    let euler = simulate(
        &m,
        TwoContactsMode::BehindBehind,
        0.0,
        x0,
        t_end,
        &Options::naive_euler(0.01),
    )?;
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
    let belt = vec![(0.0, m.vb), (t_end, m.vb)];
    let grey = RGBColor(150, 150, 150);
    let (orange, blue) = (RGBColor(220, 120, 40), RGBColor(30, 90, 200));
    let euler_label = "forward Euler, T = 0.01".to_string();
    let panel = |i: usize, name: &str| -> Panel {
        (
            format!("{name}: velocity"),
            (0.0, t_end),
            None,
            vec![
                ("belt".to_string(), grey, belt.clone()),
                (euler_label.clone(), orange, velocities(&euler, i)),
                ("engine".to_string(), blue, velocities(&engine, i)),
            ],
        )
    };
    let zoom: Panel = (
        "both masses on the belt (t < 4): Euler chatters, the engine sticks".to_string(),
        (0.0, 4.0),
        Some((m.vb - 0.012, m.vb + 0.006)),
        vec![
            ("belt".to_string(), grey, belt.clone()),
            ("Euler, mass 1".to_string(), orange, velocities(&euler, 1)),
            (
                "Euler, mass 2".to_string(),
                RGBColor(200, 60, 60),
                velocities(&euler, 3),
            ),
            ("engine, mass 1".to_string(), blue, velocities(&engine, 1)),
            (
                "engine, mass 2".to_string(),
                RGBColor(40, 160, 90),
                velocities(&engine, 3),
            ),
        ],
    );
    let panels = [panel(1, "mass 1"), panel(3, "mass 2"), zoom];
    let size = (900, 960);
    let svg = dir.join("two_contacts.svg");
    draw(SVGBackend::new(&svg, size).into_drawing_area(), &panels)?;
    let png = dir.join("two_contacts.png");
    draw(BitMapBackend::new(&png, size).into_drawing_area(), &panels)?;
    println!("wrote {}", svg.display());
    Ok(())
}
