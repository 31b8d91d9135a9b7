hybrid::model! {
    model Ball {
        state height, velocity;
        surface floor = height;
        mode Flight {
            d(height) = velocity;
            d(velocity) = -9.81;
            on floor either => Flight { velocity = -velocity; }
            on floor falling => Flight { velocity = 0.0; }
        }
    }
}

fn main() {}
