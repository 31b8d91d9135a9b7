hybrid::model! {
    pub model Tank {
        crate = ::hybrid;
        crate = ::hybrid;
        state level;
        surface empty = level;
        mode Draining {
            d(level) = -1.0;
        }
    }
}

fn main() {}
