hybrid::model! {
    model Ball {
        state height, velocity;
        surface floor = height;
        mode Flight {
            d(height) = velocity;
            d(velocity) = -9.81;
            on ground falling => Flight { velocity = -velocity; }
        }
    }
}

fn main() {}
