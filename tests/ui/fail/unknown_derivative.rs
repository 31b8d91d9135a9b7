hybrid::model! {
    model Tank {
        state level;
        mode Only {
            d(level) = 1.0;
            d(levle) = 2.0;
        }
    }
}

fn main() {}
