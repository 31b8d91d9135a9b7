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
//! Run with `cargo run --release --example evaporator`.

use hybrid::nalgebra::vector;
use hybrid::{simulate, Direction, Model, Options, State, Trajectory, Transition, Watch};

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Overflow {
    Closed,
    Open,
}

struct Evaporator {
    rb: f64,
    rpipe: f64,
    inertia: f64,
    c: f64,
    fin: f64,
    lth: f64,
}

impl Model<2, 1> for Evaporator {
    type Mode = Overflow;
    fn field(&self, mode: Overflow, _t: f64, x: &State<2>) -> State<2> {
        let (l, p) = (x[0], x[1]);
        let base = -l / (self.rb * self.c) + self.fin / self.c;
        match mode {
            Overflow::Closed => vector![base, -self.rpipe / self.inertia * p],
            Overflow::Open => vector![
                base - p / (self.inertia * self.c),
                -self.rpipe / self.inertia * p + l
            ],
        }
    }
    fn surface(&self, _i: usize, _t: f64, x: &State<2>) -> f64 {
        x[0] - self.lth
    }
    fn watch(&self, _mode: Overflow, _i: usize) -> Watch {
        Watch::Either
    }
    fn transition(
        &self,
        mode: Overflow,
        _i: usize,
        d: Direction,
        _t: f64,
        _x: &State<2>,
    ) -> Transition<Overflow, 2> {
        match (mode, d) {
            (Overflow::Closed, Direction::Rising) => Transition::Switch(Overflow::Open),
            (Overflow::Open, Direction::Falling) => Transition::Switch(Overflow::Closed),
            _ => Transition::None,
        }
    }
    fn visit_parameters(&self, visit: &mut dyn FnMut(&'static str, f64)) {
        for (name, value) in [
            ("rb", self.rb),
            ("rpipe", self.rpipe),
            ("inertia", self.inertia),
            ("c", self.c),
            ("fin", self.fin),
            ("lth", self.lth),
        ] {
            visit(name, value);
        }
    }
}

fn report(name: &str, traj: &Trajectory<Overflow, 2>, max_events: usize) {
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
    let model = Evaporator {
        rb: 1.0,
        rpipe: 0.5,
        inertia: 0.5,
        c: 15.0,
        fin: 0.25,
        lth: 0.15,
    };
    let x0 = vector![0.0, 0.0];
    let t_end = 60.0;
    let engine = simulate(
        &model,
        Overflow::Closed,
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
        Overflow::Closed,
        0.0,
        x0,
        t_end,
        &Options::naive_euler(0.025),
    )?;
    report("naive forward Euler, T = 0.025", &naive, 8);
    Ok(())
}
