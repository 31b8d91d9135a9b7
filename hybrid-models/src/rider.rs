//! A mass riding a platform `off + a sin ωt` under gravity, Newton's impact law with
//! restitution `e` relative to the platform, and its contact motion written out as a smooth
//! mode. While the platform's deceleration is below `g` the mass rides it with `v = c'(t)`;
//! it lifts off where `c''(t) = −g`, at `t = asin(g/(a ω²))/ω` from a start on the platform at
//! `t = 0`.

hybrid::model! {
    /// A mass over a platform `off + a sin ωt`, restitution `e` relative to the platform.
    pub model Rider {
        param g: f64 = 9.81;
        param e: f64 = 0.5;
        param a: f64 = 0.5;
        param w: f64 = 6.0;
        param off: f64 = 0.0;
        state y, v;
        surface gap = y - off - a * (w * t).sin();
        mode Free {
            d(y) = v;
            d(v) = -g;
            on gap falling => Free {
                v = a * w * (w * t).cos() - e * (v - a * w * (w * t).cos());
            }
        }
    }
}

hybrid::model! {
    /// The rider's contact motion as a smooth mode: `y' = v`, `v' = c''(t) = −a ω² sin ωt`.
    pub model RiderOnPlatform {
        param a: f64 = 0.5;
        param w: f64 = 6.0;
        state y, v;
        mode Riding {
            d(y) = v;
            d(v) = -a * w * w * (w * t).sin();
        }
    }
}
