hybrid::model! {
    model Relay {
        state x;
        surface s = x;
        mode Low where s < 0.5 { d(x) = 1.0; }
    }
}

fn main() {}
