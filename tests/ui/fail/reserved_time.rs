hybrid::model! {
    model Clock {
        state t;
        mode Only { d(t) = 1.0; }
    }
}

fn main() {}
