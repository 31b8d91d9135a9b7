hybrid::model! {
    model Ball {
        state height, velocity;
        surface floor = height;
        mode Flight {
            d(height) = velocity;
            d(velocity) = -9.81;
            on floor falling => Flight { speed = -velocity; }
        }
    }
}

fn main() {}
