//! The main job: reproduces the seed paper's figures and tables. For the evaporator, the
//! cam-follower (C = 0.02 and C = 0.01) and the bouncing ball it simulates fixed-step forward
//! Euler without sliding handling (the chattering simulation of the seed's Figs. 10, 16, 21
//! left), the seed's Algorithm 1, and the engine (Dormand–Prince with Filippov and constrained
//! sliding), writes SVG plots (and PNG copies) and the CSV of every curve, and prints a table
//! per model: steps, field evaluations, mode switches, time sliding, error against the exact
//! reference (`hybrid-models`) and wall time.
//!
//! `cargo run --release --example seed_figures [output-folder]` (default `out/seed_figures`).

use hybrid_models as models;
mod plot;

use hybrid::{simulate, Options, State, Stats, Trajectory};
use models::ball::{Ball, BallMode};
use models::cam::{CamFollower, CamFollowerMode, Reference as CamReference};
use models::evaporator::{Evaporator, EvaporatorMode, Reference};
use plot::{curve, panel, render, Curve, Figure, Res, ENGINE, EULER, GUIDE, SEED};
use std::fmt::Debug;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// One simulated method: its sampled curve and figures of merit.
struct Run {
    method: String,
    /// `(t, x)` points: every step for fixed-step methods, dense output for the engine.
    points: Vec<(f64, [f64; 2])>,
    stats: Stats,
    wall: f64,
    error: f64,
}

fn samples<M: Copy + Debug>(traj: &Trajectory<M, 2>, dense: bool) -> Vec<(f64, [f64; 2])> {
    let mut pts: Vec<(f64, [f64; 2])> = if dense {
        traj.outputs
            .iter()
            .chain(traj.steps.iter())
            .map(|s| (s.t, [s.x[0], s.x[1]]))
            .collect()
    } else {
        traj.steps.iter().map(|s| (s.t, [s.x[0], s.x[1]])).collect()
    };
    pts.sort_by(|a, b| a.0.total_cmp(&b.0));
    pts
}

/// Simulates and times one method. The error is the largest deviation of an accepted step from
/// the exact state `exact(t)` (both components, absolute). At a jump the engine records the
/// state before and after it at the same time; the one before is skipped, and the one after is
/// compared with the nearest of the exact states at `t` and `t ∓ 1e-8` (event times of the
/// engine at default tolerances agree with the exact ones to ~1e-9, which would otherwise count
/// a whole jump as error).
fn run<Md: hybrid::Model<2, 1>>(
    method: &str,
    model: &Md,
    mode: Md::Mode,
    x0: State<2>,
    t_end: f64,
    opts: &Options,
    exact: &dyn Fn(f64) -> [f64; 2],
) -> Res<Run> {
    let dense = !opts.output_times.is_empty();
    let start = Instant::now();
    let traj = simulate(model, mode, 0.0, x0, t_end, opts).map_err(|f| f.error)?;
    let wall = start.elapsed().as_secs_f64();
    let error = traj
        .steps
        .windows(2)
        .filter(|w| w[1].t > w[0].t)
        .map(|w| &w[0])
        .chain(traj.steps.last())
        .map(|s| {
            [s.t - 1e-8, s.t, s.t + 1e-8]
                .iter()
                .map(|&t| {
                    let e = exact(t.clamp(0.0, t_end));
                    (s.x[0] - e[0]).abs().max((s.x[1] - e[1]).abs())
                })
                .fold(f64::INFINITY, f64::min)
        })
        .fold(0.0, f64::max);
    Ok(Run {
        method: method.to_string(),
        points: samples(&traj, dense),
        stats: traj.stats,
        wall,
        error,
    })
}

/// Fixed-step forward Euler without sliding handling, the seed's Algorithm 1 at the same step,
/// and the engine (dense output on a grid of 3000 intervals), on one model.
#[allow(clippy::too_many_arguments)]
fn three_ways<Md: hybrid::Model<2, 1>>(
    model: &Md,
    mode: Md::Mode,
    x0: State<2>,
    t_end: f64,
    step: f64,
    engine: &str,
    exact: &dyn Fn(f64) -> [f64; 2],
) -> Res<Vec<Run>> {
    let dense = Options::default().output_times(grid(t_end, 3000));
    Ok(vec![
        run(
            &format!("forward Euler, T = {step} (naive)"),
            model,
            mode,
            x0,
            t_end,
            &Options::naive_euler(step),
            exact,
        )?,
        run(
            &format!("seed Algorithm 1 (Euler T = {step}, 20 halvings)"),
            model,
            mode,
            x0,
            t_end,
            &Options::seed_algorithm(step, 20),
            exact,
        )?,
        run(engine, model, mode, x0, t_end, &dense, exact)?,
    ])
}

fn grid(t_end: f64, n: usize) -> Vec<f64> {
    (0..=n).map(|k| t_end * k as f64 / n as f64).collect()
}

fn table(title: &str, runs: &[Run]) {
    println!("\n{title}");
    println!(
        "| {:<50} | {:>7} | {:>11} | {:>8} | {:>7} | {:>9} | {:>9} |",
        "method", "steps", "field evals", "switches", "sliding", "error", "wall"
    );
    println!(
        "|{:-<52}|{:->9}|{:->13}|{:->10}|{:->9}|{:->11}|{:->11}|",
        "", "", "", "", "", "", ""
    );
    for r in runs {
        println!(
            "| {:<50} | {:>7} | {:>11} | {:>8} | {:>7.3} | {:>9.2e} | {:>6.2} ms |",
            r.method,
            r.stats.steps_accepted,
            r.stats.field_evaluations,
            r.stats.mode_switches,
            r.stats.sliding_time,
            r.error,
            r.wall * 1e3
        );
    }
}

fn write_csv(dir: &Path, name: &str, run: &Run, columns: [&str; 2]) -> Res<()> {
    let mut w = csv::Writer::from_path(dir.join(format!("{name}.csv")))?;
    w.write_record(["t", columns[0], columns[1]])?;
    for (t, x) in &run.points {
        w.write_record([t.to_string(), x[0].to_string(), x[1].to_string()])?;
    }
    w.flush()?;
    Ok(())
}

/// The forward-Euler and engine curves of `runs = [euler, engine]`.
fn euler_vs_engine(runs: &[Run], points: impl Fn(&Run) -> Vec<(f64, f64)>) -> Vec<Curve> {
    vec![
        curve("forward Euler", EULER, points(&runs[0])),
        curve("engine", ENGINE, points(&runs[1])),
    ]
}

fn component(run: &Run, i: usize, t_range: (f64, f64)) -> Vec<(f64, f64)> {
    run.points
        .iter()
        .filter(|(t, _)| *t >= t_range.0 && *t <= t_range.1)
        .map(|(t, x)| (*t, x[i]))
        .collect()
}

fn phase(
    run: &Run,
    t_range: (f64, f64),
    f: impl Fn(f64, [f64; 2]) -> (f64, f64),
) -> Vec<(f64, f64)> {
    run.points
        .iter()
        .filter(|(t, _)| *t >= t_range.0 && *t <= t_range.1)
        .map(|(t, x)| f(*t, *x))
        .collect()
}

// ---------------------------------------------------------------------------------------------

fn evaporator(dir: &Path) -> Res<()> {
    let m = Evaporator::default();
    let r = Reference::new(&m);
    let t_end = 60.0;
    let exact = |t: f64| r.state(&m, t);
    let exact = &exact;
    let x0 = Evaporator::state(0.0, 0.0);
    let step = 0.025;
    let runs = three_ways(
        &m,
        EvaporatorMode::Closed,
        x0,
        t_end,
        step,
        "engine (Dormand-Prince 5(4), Filippov)",
        exact,
    )?;
    table(
        &format!(
            "Evaporator (seed Fig. 10 parameters, Lth = {}), t in [0, {t_end}], largest error of a step \
             against the closed-form reference",
            m.lth
        ),
        &runs,
    );
    for (run, name) in runs.iter().zip(["euler", "seed", "engine"]) {
        write_csv(
            dir,
            &format!("evaporator_{name}"),
            run,
            ["level", "momentum"],
        )?;
    }
    let reference: Vec<(f64, [f64; 2])> = grid(t_end, 3000)
        .iter()
        .map(|&t| (t, r.state(&m, t)))
        .collect();
    let all = (0.0, t_end);
    let lth = |t0: f64, t1: f64| curve("overflow level Lth", GUIDE, vec![(t0, m.lth), (t1, m.lth)]);
    render(
        dir,
        &Figure {
            name: "evaporator_time".into(),
            rows: 2,
            cols: 2,
            panels: vec![
                panel(
                    "Level, forward Euler T = 0.025 (cf. seed Fig. 10)",
                    "t",
                    "L",
                    vec![
                        lth(0.0, t_end),
                        curve("forward Euler", EULER, component(&runs[0], 0, all)),
                    ],
                ),
                panel(
                    "Level, engine (cf. seed Fig. 20)",
                    "t",
                    "L",
                    vec![
                        lth(0.0, t_end),
                        curve("engine", ENGINE, component(&runs[2], 0, all)),
                    ],
                ),
                panel(
                    "Momentum, forward Euler T = 0.025",
                    "t",
                    "p",
                    vec![curve("forward Euler", EULER, component(&runs[0], 1, all))],
                ),
                panel(
                    "Momentum, engine vs exact",
                    "t",
                    "p",
                    vec![
                        curve(
                            "exact",
                            GUIDE,
                            reference.iter().map(|(t, x)| (*t, x[1])).collect(),
                        ),
                        curve("engine", ENGINE, component(&runs[2], 1, all)),
                    ],
                ),
            ],
        },
    )?;
    let zoom = (14.0, 16.0);
    let mut left = panel(
        "Zoom t in [14, 16]: Euler chatters across L = Lth",
        "t",
        "L",
        vec![
            lth(zoom.0, zoom.1),
            curve("forward Euler", EULER, component(&runs[0], 0, zoom)),
        ],
    );
    let mut right = panel(
        "Zoom t in [14, 16]: engine slides on L = Lth",
        "t",
        "L",
        vec![
            lth(zoom.0, zoom.1),
            curve("engine", ENGINE, component(&runs[2], 0, zoom)),
            curve("seed Algorithm 1", SEED, component(&runs[1], 0, zoom)),
        ],
    );
    left.y_range = Some((0.1496, 0.1504));
    right.y_range = left.y_range;
    render(
        dir,
        &Figure {
            name: "evaporator_zoom".into(),
            rows: 1,
            cols: 2,
            panels: vec![left, right],
        },
    )?;
    let lp = |_t: f64, x: [f64; 2]| (x[0], x[1]);
    let late = (13.0, t_end);
    let mut left = panel(
        "Phase portrait near L = Lth, forward Euler (cf. seed Fig. 21 left)",
        "L",
        "p",
        vec![curve("forward Euler", EULER, phase(&runs[0], late, lp))],
    );
    let mut right = panel(
        "Phase portrait near L = Lth, engine (cf. seed Fig. 21 right)",
        "L",
        "p",
        vec![
            curve("engine", ENGINE, phase(&runs[2], late, lp)),
            curve(
                "rest point on the surface",
                GUIDE,
                vec![
                    (m.lth - 1e-5, m.rest_momentum()),
                    (m.lth + 1e-5, m.rest_momentum()),
                ],
            ),
        ],
    );
    for p in [&mut left, &mut right] {
        p.x_range = Some((m.lth - 3e-4, m.lth + 3e-4));
        p.y_range = Some((0.08, 0.092));
    }
    render(
        dir,
        &Figure {
            name: "evaporator_phase".into(),
            rows: 1,
            cols: 2,
            panels: vec![left, right],
        },
    )?;
    Ok(())
}

/// Seed Fig. 8: the overflow below the open mode's steady level (`Lth = 0.08 < 0.0833`): one
/// crossing, then the tank settles in the open mode. The exact solution is closed form before
/// the crossing and a linear system after it (`Reference::open_system`).
fn evaporator_settling(dir: &Path) -> Res<()> {
    let m = Evaporator {
        lth: 0.08,
        ..Evaporator::default()
    };
    let t_end = 60.0;
    let t_cross = -m.rb * m.c * (1.0 - m.lth / (m.fin * m.rb)).ln();
    let (a, b) = Reference::open_system(&m);
    let x_star = -a.try_inverse().ok_or("singular open system")? * b;
    let exact = move |t: f64| {
        if t <= t_cross {
            [m.fin * m.rb * (1.0 - (-t / (m.rb * m.c)).exp()), 0.0]
        } else {
            let x0 = hybrid::nalgebra::Vector2::new(m.lth, 0.0);
            let x = x_star + (a * (t - t_cross)).exp() * (x0 - x_star);
            [x[0], x[1]]
        }
    };
    let exact = &exact;
    let x0 = Evaporator::state(0.0, 0.0);
    let runs = vec![
        run(
            "forward Euler, T = 0.025 (naive)",
            &m,
            EvaporatorMode::Closed,
            x0,
            t_end,
            &Options::naive_euler(0.025),
            exact,
        )?,
        run(
            "engine (Dormand-Prince 5(4), Filippov)",
            &m,
            EvaporatorMode::Closed,
            x0,
            t_end,
            &Options::default().output_times(grid(t_end, 1500)),
            exact,
        )?,
    ];
    table(
        &format!(
            "Evaporator, Lth = {} below the open steady level (seed Fig. 8), t in [0, {t_end}], \
             largest error of a step against the exact solution",
            m.lth
        ),
        &runs,
    );
    for (run, name) in runs.iter().zip(["euler", "engine"]) {
        write_csv(
            dir,
            &format!("evaporator_fig8_{name}"),
            run,
            ["level", "momentum"],
        )?;
    }
    let all = (0.0, t_end);
    let lth = curve(
        "overflow level Lth",
        GUIDE,
        vec![(0.0, m.lth), (t_end, m.lth)],
    );
    render(
        dir,
        &Figure {
            name: "evaporator_fig8".into(),
            rows: 1,
            cols: 2,
            panels: vec![
                panel(
                    "Lth = 0.08: level (cf. seed Fig. 8)",
                    "t",
                    "L",
                    vec![
                        curve("overflow level Lth", GUIDE, lth.points.clone()),
                        curve("forward Euler", EULER, component(&runs[0], 0, all)),
                        curve("engine", ENGINE, component(&runs[1], 0, all)),
                    ],
                ),
                panel(
                    "Lth = 0.08: momentum",
                    "t",
                    "p",
                    vec![
                        curve("forward Euler", EULER, component(&runs[0], 1, all)),
                        curve("engine", ENGINE, component(&runs[1], 1, all)),
                    ],
                ),
            ],
        },
    )?;
    Ok(())
}

fn cam(dir: &Path, c: f64) -> Res<()> {
    let m = CamFollower {
        c,
        ..CamFollower::default()
    };
    let t_end = 1.0;
    let r = CamReference::new(&m, t_end);
    let exact = |t: f64| r.state(t);
    let exact = &exact;
    let x0 = CamFollower::state(0.0, 0.0);
    let step = 0.01;
    let runs = three_ways(
        &m,
        CamFollowerMode::Free,
        x0,
        t_end,
        step,
        "engine (Dormand-Prince 5(4), constrained)",
        exact,
    )?;
    table(
        &format!(
            "Cam-follower (R = {}, m = {}, C = {c}), t in [0, {t_end}], largest error of a step \
             against the semi-analytic reference",
            m.r, m.m
        ),
        &runs,
    );
    let tag = if c == 0.02 { "c002" } else { "c001" };
    for (run, name) in runs.iter().zip(["euler", "seed", "engine"]) {
        write_csv(
            dir,
            &format!("cam_{tag}_{name}"),
            run,
            ["v_rod", "f_spring"],
        )?;
    }
    let cam_x: Vec<(f64, f64)> = grid(t_end, 2000).iter().map(|&t| (t, m.cam(t).0)).collect();
    let cam_v: Vec<(f64, f64)> = grid(t_end, 2000).iter().map(|&t| (t, m.cam(t).1)).collect();
    let all = (0.0, t_end);
    let pos = |run: &Run| phase(run, all, |t, x| (t, m.c * x[1]));
    let fig = if c == 0.02 { "15" } else { "16" };
    render(
        dir,
        &Figure {
            name: format!("cam_{tag}"),
            rows: 2,
            cols: 2,
            panels: vec![
                panel(
                    &format!("C = {c}: positions, forward Euler T = 0.01 (cf. seed Fig. {fig})"),
                    "t",
                    "x",
                    vec![
                        curve("cam", GUIDE, cam_x.clone()),
                        curve("rod, Euler", EULER, pos(&runs[0])),
                    ],
                ),
                panel(
                    &format!("C = {c}: positions, engine (cf. seed Figs. 22, 23)"),
                    "t",
                    "x",
                    vec![
                        curve("cam", GUIDE, cam_x),
                        curve("rod, engine", ENGINE, pos(&runs[2])),
                    ],
                ),
                panel(
                    "velocities, forward Euler",
                    "t",
                    "v",
                    vec![
                        curve("cam", GUIDE, cam_v.clone()),
                        curve("rod, Euler", EULER, component(&runs[0], 0, all)),
                    ],
                ),
                panel(
                    "velocities, engine: sliding along v_rod = v_cam",
                    "t",
                    "v",
                    vec![
                        curve("cam", GUIDE, cam_v),
                        curve("rod, engine", ENGINE, component(&runs[2], 0, all)),
                    ],
                ),
            ],
        },
    )?;
    Ok(())
}

fn ball(dir: &Path) -> Res<()> {
    let x0 = Ball::state(1.0, 0.0);
    let t_end = 5.0;
    let mut all_runs = Vec::new();
    for e in [0.8, 1.0] {
        let m = Ball {
            e,
            ..Ball::default()
        };
        let exact = |t: f64| {
            if e < 1.0 {
                m.inelastic_state(1.0, t)
            } else {
                m.elastic_state(1.0, t)
            }
        };
        let exact = &exact;
        let runs = vec![
            run(
                &format!("forward Euler, T = 0.01 (naive), e = {e}"),
                &m,
                BallMode::Flight,
                x0,
                t_end,
                &Options::naive_euler(0.01),
                exact,
            )?,
            run(
                &format!("engine (Dormand-Prince 5(4)), e = {e}"),
                &m,
                BallMode::Flight,
                x0,
                t_end,
                &Options::default().output_times(grid(t_end, 3000)),
                exact,
            )?,
        ];
        all_runs.push((e, runs));
    }
    for (e, runs) in &all_runs {
        table(
            &format!(
                "Bouncing ball (e = {e}), t in [0, {t_end}], largest error of a step against \
                 the closed form"
            ),
            runs,
        );
        for (run, name) in runs.iter().zip(["euler", "engine"]) {
            write_csv(
                dir,
                &format!("ball_e{}_{name}", if *e < 1.0 { "08" } else { "1" }),
                run,
                ["height", "velocity"],
            )?;
        }
    }
    let all = (0.0, t_end);
    let [(_, inelastic), (_, elastic)] = &all_runs[..] else {
        unreachable!()
    };
    render(
        dir,
        &Figure {
            name: "ball".into(),
            rows: 2,
            cols: 2,
            panels: vec![
                panel(
                    "e = 0.8: height (cf. seed Fig. 3); the engine rests past the Zeno time",
                    "t",
                    "x",
                    euler_vs_engine(inelastic, |r| component(r, 0, all)),
                ),
                panel(
                    "e = 0.8: phase portrait (cf. seed Fig. 4)",
                    "x",
                    "v",
                    euler_vs_engine(inelastic, |r| phase(r, all, |_, x| (x[0], x[1]))),
                ),
                panel(
                    "e = 1: height; Euler gains energy at every bounce",
                    "t",
                    "x",
                    euler_vs_engine(elastic, |r| component(r, 0, all)),
                ),
                panel(
                    "e = 1: phase portrait",
                    "x",
                    "v",
                    euler_vs_engine(elastic, |r| phase(r, all, |_, x| (x[0], x[1]))),
                ),
            ],
        },
    )?;
    Ok(())
}

fn main() -> Res<()> {
    let dir = PathBuf::from(
        std::env::args()
            .nth(1)
            .unwrap_or_else(|| "out/seed_figures".into()),
    );
    std::fs::create_dir_all(&dir)?;
    plot::register_font()?;
    evaporator(&dir)?;
    evaporator_settling(&dir)?;
    cam(&dir, 0.02)?;
    cam(&dir, 0.01)?;
    ball(&dir)?;
    println!("\nfigures and CSV in {}", dir.display());
    Ok(())
}

#[cfg(test)]
mod tests {
    use crate::plot::clip;

    #[test]
    fn clip_keeps_pieces_inside() {
        let pts = vec![(-1.0, 0.5), (0.5, 0.5), (0.6, 2.0), (0.7, 0.5), (2.0, 0.5)];
        let pieces = clip(&pts, (0.0, 1.0, 0.0, 1.0));
        for p in &pieces {
            for q in p {
                assert!(
                    q.0 >= -1e-12 && q.0 <= 1.0 + 1e-12 && q.1 >= -1e-12 && q.1 <= 1.0 + 1e-12,
                    "{pieces:?}"
                );
            }
        }
        assert_eq!(pieces.len(), 2, "{pieces:?}");
    }
}
