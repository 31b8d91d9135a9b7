hybrid::model! {
    model Broken {
        state x, y;
        surface s = x;
        mode A where s < 0 {
            d(x) = 1.0;
            d(z) = 0.0;
        }
        mode B where s > 0 {
            d(x) = -1.0;
            d(y) = 0.0;
            on s sideways => C {}
        }
    }
}

fn main() {
    // No follow-on errors from using the broken model.
    let _ = Broken::state(1.0, 2.0);
    let _: BrokenMode = BrokenMode::A;
}
