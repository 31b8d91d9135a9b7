hybrid::model! {
    model Relay {
        state x, y;
        surface s = x;
        surface r = y;
        mode A where s < 0 { d(x) = 1.0; d(y) = 0.0; }
        mode B where s > 0 { d(x) = -1.0; d(y) = 0.0; }
        mode C where s < 0, r > 0 { d(x) = 1.0; d(y) = 1.0; }
    }
}

fn main() {}
