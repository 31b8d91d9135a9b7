hybrid::model! {
    pub struct Tank {
        state level;
    }
}

fn main() {}
