hybrid::model! {
    model Clash {
        param level: f64 = 1.0;
        state level, speed;
        surface speed = level;
        mode Open { d(level) = 1.0; d(speed) = 0.0; }
        mode Open { d(level) = 2.0; d(speed) = 0.0; }
    }
}

fn main() {}
