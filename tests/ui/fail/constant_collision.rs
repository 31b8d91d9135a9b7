hybrid::model! {
    model Clash {
        state a, modes;
        surface A = a;
        mode Only { d(a) = 1.0; d(modes) = 0.0; }
    }
}

hybrid::model! {
    model Relay {
        state x;
        // `SWITCHES` lists the switches of a model with `sign(..)`.
        surface switches = x;
        mode Only { d(x) = -sign(switches); }
    }
}

fn main() {}
