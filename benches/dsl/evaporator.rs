//! The seed's evaporator written three ways for the generated-code benchmark: with the macro,
//! as a careful hand-written implementation of the contract, and dynamically (boxed closures
//! behind `dyn`, modes as indices into vectors). The macro and the hand-written model perform
//! the same floating-point operations (the exact rate of the surface, `dh/dt = L'`, and the
//! sliding velocity from the difference of the fields worked out by hand, `fOpen − fClosed =
//! (−p/(I C), L)`, as the macro derives it), so their trajectories are bit-identical; the
//! dynamic one gives the library the fields alone and gets Filippov's formula from both
//! fields, which rounds differently.

use hybrid::nalgebra::vector;
use hybrid::{Direction, FilippovVelocity, Model, State, Transition, Watch};

hybrid::model! {
    /// The evaporator with overflow (seed Fig. 1), parameters of Fig. 10, `Lth = 0.15`.
    pub model EvaporatorMacro {
        param rb: f64 = 1.0;
        param rpipe: f64 = 0.5;
        param inertia: f64 = 0.5;
        param c: f64 = 15.0;
        param fin: f64 = 0.25;
        param lth: f64 = 0.15;
        state level, momentum;
        surface overflow = level - lth;
        mode Closed where overflow < 0 {
            d(level) = -level / (rb * c) + fin / c;
            d(momentum) = -rpipe / inertia * momentum;
        }
        mode Open where overflow > 0 {
            d(level) = -level / (rb * c) + fin / c - momentum / (inertia * c);
            d(momentum) = -rpipe / inertia * momentum + level;
        }
    }
}

/// Mode of the hand-written evaporator.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Overflow {
    Closed,
    Open,
}

/// The hand-written evaporator.
pub struct EvaporatorHand {
    pub rb: f64,
    pub rpipe: f64,
    pub inertia: f64,
    pub c: f64,
    pub fin: f64,
    pub lth: f64,
}

impl Default for EvaporatorHand {
    fn default() -> Self {
        EvaporatorHand {
            rb: 1.0,
            rpipe: 0.5,
            inertia: 0.5,
            c: 15.0,
            fin: 0.25,
            lth: 0.15,
        }
    }
}

impl Model<2, 1> for EvaporatorHand {
    type Mode = Overflow;
    #[inline]
    fn field(&self, mode: Overflow, _t: f64, x: &State<2>) -> State<2> {
        let (level, momentum) = (x[0], x[1]);
        match mode {
            Overflow::Closed => vector![
                -level / (self.rb * self.c) + self.fin / self.c,
                -self.rpipe / self.inertia * momentum
            ],
            Overflow::Open => vector![
                -level / (self.rb * self.c) + self.fin / self.c
                    - momentum / (self.inertia * self.c),
                -self.rpipe / self.inertia * momentum + level
            ],
        }
    }
    #[inline]
    fn surface(&self, _i: usize, _t: f64, x: &State<2>) -> f64 {
        x[0] - self.lth
    }
    #[inline]
    fn surface_rate(&self, _i: usize, _t: f64, _x: &State<2>, f: &State<2>) -> f64 {
        f[0]
    }
    /// `v = fβ + (fα − fβ) q fβn`, `q = 1/(−dn)`, with `fOpen − fClosed = (−p/(I C), L)` and
    /// `dn = fαn − fβn` its first component, so `q = ±(I C)/p`; the level's component is
    /// `L' = 0` exactly (the surface `L = Lth` is flat).
    #[inline(always)]
    fn filippov_velocity(
        &self,
        _i: usize,
        alpha: Overflow,
        _beta: Overflow,
        _t: f64,
        x: &State<2>,
    ) -> FilippovVelocity<2> {
        let (level, momentum) = (x[0], x[1]);
        let open_minus_closed = vector![-(momentum / (self.inertia * self.c)), level];
        let (fb, diff, q) = match alpha {
            Overflow::Open => (
                self.field(Overflow::Closed, 0.0, x),
                open_minus_closed,
                (self.inertia * self.c) / momentum,
            ),
            Overflow::Closed => (
                self.field(Overflow::Open, 0.0, x),
                -open_minus_closed,
                -((self.inertia * self.c) / momentum),
            ),
        };
        FilippovVelocity {
            velocity: vector![0.0, fb[1] + diff[1] * q * fb[0]],
            diff,
            na: fb[0] + diff[0],
            nb: fb[0],
        }
    }
    #[inline]
    fn watch(&self, _mode: Overflow, _i: usize) -> Watch {
        Watch::Either
    }
    fn transition(
        &self,
        mode: Overflow,
        _i: usize,
        d: Direction,
        _t: f64,
        _x: &State<2>,
    ) -> Transition<Overflow, 2> {
        match (mode, d) {
            (Overflow::Closed, Direction::Rising) => Transition::Switch(Overflow::Open),
            (Overflow::Open, Direction::Falling) => Transition::Switch(Overflow::Closed),
            _ => Transition::None,
        }
    }
}

type Field = Box<dyn Fn(f64, &State<2>) -> State<2>>;
type Surface = Box<dyn Fn(f64, &State<2>) -> f64>;
type Rate = Box<dyn Fn(f64, &State<2>, &State<2>) -> f64>;

/// The dynamic evaporator: fields and surface as boxed closures, modes as indices.
pub struct EvaporatorDyn {
    fields: Vec<Field>,
    surface: Surface,
    rate: Rate,
}

impl Default for EvaporatorDyn {
    fn default() -> Self {
        let p = EvaporatorHand::default();
        let (rb, rpipe, inertia, c, fin, lth) = (p.rb, p.rpipe, p.inertia, p.c, p.fin, p.lth);
        let closed: Field = Box::new(move |_t, x: &State<2>| {
            vector![-x[0] / (rb * c) + fin / c, -rpipe / inertia * x[1]]
        });
        let open: Field = Box::new(move |_t, x: &State<2>| {
            vector![
                -x[0] / (rb * c) + fin / c - x[1] / (inertia * c),
                -rpipe / inertia * x[1] + x[0]
            ]
        });
        EvaporatorDyn {
            fields: vec![closed, open],
            surface: Box::new(move |_t, x: &State<2>| x[0] - lth),
            rate: Box::new(|_t, _x: &State<2>, f: &State<2>| f[0]),
        }
    }
}

impl Model<2, 1> for EvaporatorDyn {
    type Mode = usize;
    fn field(&self, mode: usize, t: f64, x: &State<2>) -> State<2> {
        (self.fields[mode])(t, x)
    }
    fn surface(&self, _i: usize, t: f64, x: &State<2>) -> f64 {
        (self.surface)(t, x)
    }
    fn surface_rate(&self, _i: usize, t: f64, x: &State<2>, f: &State<2>) -> f64 {
        (self.rate)(t, x, f)
    }
    fn watch(&self, _mode: usize, _i: usize) -> Watch {
        Watch::Either
    }
    fn transition(
        &self,
        mode: usize,
        _i: usize,
        d: Direction,
        _t: f64,
        _x: &State<2>,
    ) -> Transition<usize, 2> {
        match (mode, d) {
            (0, Direction::Rising) => Transition::Switch(1),
            (1, Direction::Falling) => Transition::Switch(0),
            _ => Transition::None,
        }
    }
}
