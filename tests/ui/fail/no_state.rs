hybrid::model! {
    model Empty {
        mode Only {}
    }
}

fn main() {}
