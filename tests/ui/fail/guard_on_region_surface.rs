hybrid::model! {
    model Relay {
        state x;
        surface s = x;
        mode Neg where s < 0 {
            d(x) = 1.0;
            on s rising => Neg { x = -1.0; }
        }
        mode Pos where s > 0 { d(x) = -1.0; }
    }
}

fn main() {}
