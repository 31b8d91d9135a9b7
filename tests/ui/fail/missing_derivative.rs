hybrid::model! {
    model Tank {
        state level, momentum;
        mode Only {
            d(level) = 1.0;
        }
    }
}

fn main() {}
