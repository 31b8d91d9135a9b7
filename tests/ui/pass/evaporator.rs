hybrid::model! {
    /// Evaporator vessel with an overflow pipe (seed Fig. 1).
    #[derive(Copy)]
    pub model Evaporator {
        /// Bernoulli resistance of the outflow.
        param rb: f64 = 1.0;
        param rpipe: f64 = 0.5;
        param inertia: f64 = 0.5;
        param c: f64 = 15.0;
        param fin: f64 = 0.25;
        param lth: f64 = 0.15;
        /// Level, then momentum.
        state level, momentum;
        /// Overflow threshold.
        surface overflow = level - lth;
        /// Overflow inactive.
        mode Closed where overflow < 0 {
            d(momentum) = -rpipe / inertia * momentum;
            d(level) = -level / (rb * c) + fin / c;
        }
        /// Overflow active.
        mode Open where overflow > 0 {
            let outflow = momentum / inertia;
            d(momentum) = -rpipe / inertia * momentum + level;
            d(level) = -outflow / c - level / (rb * c) + fin / c;
        }
    }
}

fn main() {
    let m = Evaporator::default();
    let copy = m;
    let x0 = Evaporator::state(0.0, 0.0);
    assert_eq!(copy.mode_at(0.0, &x0), Some(EvaporatorMode::Closed));
    let traj = hybrid::simulate(&m, EvaporatorMode::Closed, 0.0, x0, 30.0, &hybrid::Options::default())
        .unwrap();
    assert!(traj.last.motion.is_sliding());
}
