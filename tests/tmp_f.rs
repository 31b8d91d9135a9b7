use hybrid::{simulate, Options, State};
hybrid::model! {
    model Follower {
        param g: f64 = 9.81; param e: f64 = 0.5; param a: f64 = 0.1; param w: f64 = 10.0;
        state y, v;
        surface gap = y - a * (1.0 - (w * t).cos());
        mode Free { d(y) = v; d(v) = -g;
            on gap falling => Free { v = a * w * (w * t).sin() - e * (v - a * w * (w * t).sin()); } }
    }
}
#[test]
fn f() {
    let a: f64 = std::env::var("A")
        .map(|v| v.parse().unwrap())
        .unwrap_or(0.4115818747931035);
    let w: f64 = std::env::var("W")
        .map(|v| v.parse().unwrap())
        .unwrap_or(6.25918562164176);
    let e: f64 = std::env::var("E")
        .map(|v| v.parse().unwrap())
        .unwrap_or(0.0);
    let f = Follower {
        a,
        w,
        e,
        ..Follower::default()
    };
    let traj = match simulate(
        &f,
        FollowerMode::Free,
        0.0,
        State::<2>::new(
            std::env::var("Y0")
                .map(|v| v.parse().unwrap())
                .unwrap_or(0.0),
            std::env::var("V0")
                .map(|v| v.parse().unwrap())
                .unwrap_or(0.0),
        ),
        3.0,
        &Options::default(),
    ) {
        Ok(t) => t,
        Err(x) => {
            println!("{}", x.error);
            *x.trajectory
        }
    };
    for ev in traj.events.iter().take(30) {
        let c = a * (1.0 - (w * ev.t).cos());
        println!(
            "{:.10} {:?} {:?} y-c {:.3e} v {:.4}",
            ev.t,
            ev.kind,
            ev.after,
            ev.x[0] - c,
            ev.x[1]
        );
    }
    println!("{:?}", traj.last);
    for o in traj.outputs.iter().filter(|o| o.t > 0.33 && o.t < 0.36) {
        let c = a * (1.0 - (w * o.t).cos());
        println!("O {:.3} {:.3e} {:?}", o.t, o.x[0] - c, o.motion);
    }
    for o in traj.steps.iter().filter(|o| o.t > 0.33 && o.t < 0.36) {
        let c = a * (1.0 - (w * o.t).cos());
        println!("S {:.6} {:.3e} {:?}", o.t, o.x[0] - c, o.motion);
    }
    println!(
        "liftoff exact: cos(wt) = -g/(a w^2) -> t = {}",
        (-f.g / (a * w * w)).acos() / w
    );
}
