hybrid::model! {
    model Tank {
        state level;
        mode Only {
            d(level) = 1.0;
            d(level) = 2.0;
        }
    }
}

fn main() {}
