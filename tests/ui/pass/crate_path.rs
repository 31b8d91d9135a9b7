// A user who depends on the crate under another name says so with `crate = path;`, and the
// generated code names the crate by that path.
extern crate hybrid as sim;

sim::model! {
    /// A level held at zero by a relay: it drains above zero and fills below.
    pub model Tank {
        crate = ::sim;
        state level;
        surface empty = level;
        mode Draining where empty > 0 {
            d(level) = -1.0;
        }
        mode Filling where empty < 0 {
            d(level) = 1.0;
        }
    }
}

fn main() {
    let x0 = Tank::state(2.0);
    let run = sim::simulate(&Tank::default(), TankMode::Draining, 0.0, x0, 3.0, &sim::Options::default())
        .unwrap();
    // The level reaches zero at t = 2, where both fields press into the surface: it slides
    // there, at rest.
    assert!((run.events[0].t - 2.0).abs() < 1e-9, "{:?}", run.events);
    assert!(run.last.motion.is_sliding() && run.last.x[0].abs() < 1e-9, "{:?}", run.last);
}
