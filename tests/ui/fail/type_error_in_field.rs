hybrid::model! {
    model Tank {
        param on: bool = true;
        state level;
        mode Only { d(level) = on; }
    }
}

fn main() {}
