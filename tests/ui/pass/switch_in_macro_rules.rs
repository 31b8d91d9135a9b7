//! A model with a switch written by a `macro_rules!` that takes the surface's name as input:
//! the name of `sign($s)` and the binding the macro generates for it resolve alike.

macro_rules! relay {
    ($model:ident, $s:ident) => {
        hybrid::model! {
            model $model {
                state x;
                surface $s = x;
                mode On { d(x) = -sign($s) + 0.5; }
            }
        }
    };
}

relay!(Relay, s);

fn main() {
    let m = Relay;
    let x0 = Relay::state(1.0);
    let mode = m.start(RelayMode::On, 0.0, &x0);
    let traj = hybrid::simulate(&m, mode, 0.0, x0, 3.0, &hybrid::Options::default()).unwrap();
    // x' = −0.5 from x = 1 reaches the surface at t = 2 and slides there.
    assert!(traj.last.motion.is_sliding());
    assert!(traj.last.x[0].abs() < 1e-12);
}
