hybrid::model! {
    model Relay {
        state x;
        surface s = x;
        mode Neg where x < 0 { d(x) = 1.0; }
        mode Pos where s > 0 { d(x) = -1.0; }
    }
}

fn main() {}
