hybrid::model! {
    model Tank {
        param c: f64;
        state level;
        mode Only { d(level) = c; }
    }
}

fn main() {}
