hybrid::model! {
    model Modeless {
        state x;
    }
}

fn main() {}
