hybrid::model! {
    model Relays {
        param c: f64 = 0.5;
        state x, y;
        surface sx = x;
        surface sy = y;
        // Only a mode reads `sign(..)`, and only of a declared surface.
        surface bad = x - sign(sy);
        mode Free where sy < 0 {
            d(x) = -sign(sx) + c * sign(x);
            d(y) = 1.0;
            on sx rising => Free { x = 0.0; }
        }
        mode Up where sy > 0 {
            d(x) = -sign(sx);
            d(y) = -sign(sy);
        }
    }
}

fn main() {}
