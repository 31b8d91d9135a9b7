hybrid::model! {
    model Clash {
        state a, modes;
        surface A = a;
        mode Only { d(a) = 1.0; d(modes) = 0.0; }
    }
}

fn main() {}
