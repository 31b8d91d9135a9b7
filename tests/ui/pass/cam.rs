//! A guarded jump with conditions, time-dependent surfaces and resets, and an inelastic branch.

fn cam_position(a: f64, omega: f64, t: f64) -> f64 {
    a * (1.0 - (omega * t).cos())
}

hybrid::model! {
    pub model Cam {
        param a: f64 = 0.04;
        param omega: f64 = 25.0;
        param eps: f64 = 0.5;
        param threshold: f64 = 0.05;
        param stiffness: usize = 3;
        state x, v;
        surface contact = x - cam_position(a, omega, t);
        mode Free {
            let spring = stiffness as f64 * x;
            d(x) = v;
            d(v) = -spring - 9.81;
            on contact falling if a * omega * (omega * t).sin() - v > threshold => Free {
                let v_cam = a * omega * (omega * t).sin();
                v = v_cam + eps * (v_cam - v);
            }
            on contact falling => Free { v = a * omega * (omega * t).sin(); }
        }
    }
}

fn main() {
    let m = Cam::default().with_stiffness(10);
    let traj = hybrid::simulate(&m, CamMode::Free, 0.0, Cam::state(0.2, 0.0), 1.0, &hybrid::Options::default())
        .unwrap();
    assert!(!traj.events.is_empty());
}
