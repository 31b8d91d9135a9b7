hybrid::model! {
    model Tank {
        param on: bool = true;
        state level;
        surface full = level - 1.0;
        /// A model-level `let` takes doc comments, and no other attributes.
        #[allow(unused)]
        let inflow = 1.0;
        mode Filling where full < 0 { d(level) = inflow; }
        mode Spilling where full > 0 { d(level) = -inflow; }
    }
}

hybrid::model! {
    model Pump {
        param on: bool = true;
        state level;
        surface full = level - 1.0;
        // A type error in a shared `let` points at it (once, though every mode shares it).
        let inflow: f64 = on;
        mode Filling where full < 0 { d(level) = inflow; }
        mode Spilling where full > 0 { d(level) = -inflow; }
    }
}

fn main() {}
