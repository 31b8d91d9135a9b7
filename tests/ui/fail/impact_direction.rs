hybrid::model! {
    model Ball {
        state height, velocity;
        surface floor = height;
        mode Flight {
            d(height) = velocity;
            d(velocity) = -9.81;
            on floor falling => Flight { velocity = -0.5 * velocity; }
                impact { speed = 1.0; velocity = 1.0; velocity = 2.0; }
            on floor rising => Flight { height = 0.0; } impact { let k = 1.0; }
        }
    }
}

fn main() {}
