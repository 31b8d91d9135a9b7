//! Hand-written models implementing the contract, with their closed-form solutions. Each
//! gives its switching functions' rates exactly, as a careful implementation would (and as the
//! macro generates them).

use hybrid::nalgebra::vector;
use hybrid::{Direction, Model, State, Transition, Watch};

/// Region mode on the negative or positive side of a single surface.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Side {
    Neg,
    Pos,
}

/// The region switch of a one-surface Filippov model: the mode on the side the crossing
/// leads to, or nothing if that is the current mode.
pub fn region_switch<const N: usize>(mode: Side, direction: Direction) -> Transition<Side, N> {
    let target = match direction {
        Direction::Rising => Side::Pos,
        Direction::Falling => Side::Neg,
    };
    if target == mode {
        Transition::None
    } else {
        Transition::Switch(target)
    }
}

/// `x' = +1` for `x < 0`, `x' = −1` for `x > 0`: an attracting surface at `x = 0`.
/// From `x(0) = −1` the exact solution reaches 0 at `t = 1` and stays there.
pub struct Attracting;

impl Model<1, 1> for Attracting {
    type Mode = Side;
    fn field(&self, mode: Side, _t: f64, _x: &State<1>) -> State<1> {
        match mode {
            Side::Neg => vector![1.0],
            Side::Pos => vector![-1.0],
        }
    }
    fn surface(&self, _i: usize, _t: f64, x: &State<1>) -> f64 {
        x[0]
    }
    fn surface_rate(&self, _i: usize, _t: f64, _x: &State<1>, f: &State<1>) -> f64 {
        f[0]
    }
    fn watch(&self, _mode: Side, _i: usize) -> Watch {
        Watch::Either
    }
    fn transition(
        &self,
        mode: Side,
        _i: usize,
        d: Direction,
        _t: f64,
        _x: &State<1>,
    ) -> Transition<Side, 1> {
        region_switch(mode, d)
    }
}

/// A 2-D Filippov system with a closed-form sliding solution and an exit by tangency.
///
/// Below (`x₂ < 0`): `f = (2, 1 − x₁)`; above (`x₂ > 0`): `f = (0, −1)`. From `(0, 1)`:
/// * `t ∈ [0, 1]`: above, `x = (0, 1 − t)`; reaches the surface at `t = 1`;
/// * sliding: `fαn = 1 − x₁`, `fβn = −1`, `r = 1/(2 − x₁)`, so `x₁' = 2/(2 − x₁)`, whence
///   `x₁(t) = 2 − 2√(2 − t)`; `fαn` reaches 0 (tangency, `r = 1`) at `x₁ = 1`, `t = 7/4`;
/// * below: `x₁ = 1 + 2(t − 7/4)`, `x₂ = −(t − 7/4)²`.
pub struct Filippov2d;

pub const FILIPPOV_ENTRY: f64 = 1.0;
pub const FILIPPOV_EXIT: f64 = 1.75;

/// The exact solution of [`Filippov2d`] from `(0, 1)`.
pub fn filippov_exact(t: f64) -> State<2> {
    if t <= FILIPPOV_ENTRY {
        vector![0.0, 1.0 - t]
    } else if t <= FILIPPOV_EXIT {
        vector![2.0 - 2.0 * (2.0 - t).sqrt(), 0.0]
    } else {
        let s = t - FILIPPOV_EXIT;
        vector![1.0 + 2.0 * s, -s * s]
    }
}

impl Model<2, 1> for Filippov2d {
    type Mode = Side;
    fn field(&self, mode: Side, _t: f64, x: &State<2>) -> State<2> {
        match mode {
            Side::Neg => vector![2.0, 1.0 - x[0]],
            Side::Pos => vector![0.0, -1.0],
        }
    }
    fn surface(&self, _i: usize, _t: f64, x: &State<2>) -> f64 {
        x[1]
    }
    fn surface_rate(&self, _i: usize, _t: f64, _x: &State<2>, f: &State<2>) -> f64 {
        f[1]
    }
    fn watch(&self, _mode: Side, _i: usize) -> Watch {
        Watch::Either
    }
    fn transition(
        &self,
        mode: Side,
        _i: usize,
        d: Direction,
        _t: f64,
        _x: &State<2>,
    ) -> Transition<Side, 2> {
        region_switch(mode, d)
    }
}

/// Harmonic oscillator `x'' = −x` split into two region modes by the plane `x = 0` (both modes
/// have the same field): from `(1, 0)` it crosses at `t = π/2 + kπ`.
pub struct Oscillator;

impl Model<2, 1> for Oscillator {
    type Mode = Side;
    fn field(&self, _mode: Side, _t: f64, x: &State<2>) -> State<2> {
        vector![x[1], -x[0]]
    }
    fn surface(&self, _i: usize, _t: f64, x: &State<2>) -> f64 {
        x[0]
    }
    fn surface_rate(&self, _i: usize, _t: f64, _x: &State<2>, f: &State<2>) -> f64 {
        f[0]
    }
    fn watch(&self, _mode: Side, _i: usize) -> Watch {
        Watch::Either
    }
    fn transition(
        &self,
        mode: Side,
        _i: usize,
        d: Direction,
        _t: f64,
        _x: &State<2>,
    ) -> Transition<Side, 2> {
        region_switch(mode, d)
    }
}

/// Mode of the bouncing ball.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Ball {
    Flight,
    Rest,
}

/// Bouncing ball: `x' = v`, `v' = −g`; on `x = 0` falling, `v⁺ = −e v⁻`. When `rest` is set the
/// ball comes to rest at the Zeno point and stays there (mode `Rest`, zero field).
pub struct BouncingBall {
    pub g: f64,
    pub e: f64,
    pub rest: bool,
}

impl Model<2, 1> for BouncingBall {
    type Mode = Ball;
    fn field(&self, mode: Ball, _t: f64, x: &State<2>) -> State<2> {
        match mode {
            Ball::Flight => vector![x[1], -self.g],
            Ball::Rest => vector![0.0, 0.0],
        }
    }
    fn surface(&self, _i: usize, _t: f64, x: &State<2>) -> f64 {
        x[0]
    }
    fn surface_rate(&self, _i: usize, _t: f64, _x: &State<2>, f: &State<2>) -> f64 {
        f[0]
    }
    /// `D r = w_v` of the rate `r = v` in flight, the guard's mode (as the macro generates it).
    fn rate_derivative(
        &self,
        mode: Ball,
        _i: usize,
        _t: f64,
        _x: &State<2>,
        _dt: f64,
        w: &State<2>,
    ) -> Option<f64> {
        (mode == Ball::Flight).then_some(w[1])
    }
    /// The reset assigns `v` alone: the impact acts along it (as the macro declares it).
    fn impact_direction(
        &self,
        mode: Ball,
        _i: usize,
        _d: Direction,
        _t: f64,
        _x: &State<2>,
    ) -> Option<State<2>> {
        (mode == Ball::Flight).then_some(vector![0.0, 1.0])
    }
    fn watch(&self, mode: Ball, _i: usize) -> Watch {
        match mode {
            Ball::Flight => Watch::Falling,
            Ball::Rest => Watch::Ignore,
        }
    }
    fn transition(
        &self,
        _mode: Ball,
        _i: usize,
        _d: Direction,
        _t: f64,
        x: &State<2>,
    ) -> Transition<Ball, 2> {
        Transition::Jump {
            mode: Ball::Flight,
            state: vector![x[0], -self.e * x[1]],
        }
    }
    fn at_zeno(&self, _mode: Ball, _i: usize, _t: f64, _x: &State<2>) -> Option<(Ball, State<2>)> {
        self.rest.then_some((Ball::Rest, vector![0.0, 0.0]))
    }
    fn visit_parameters(&self, visit: &mut dyn FnMut(&'static str, f64)) {
        visit("g", self.g);
        visit("e", self.e);
    }
}

/// A rod falling under gravity onto a floor that oscillates as `y_f(t) = A sin ωt`, with a
/// perfectly inelastic impact. State `(y, v)`; one guard, the gap `y − y_f(t)`, falling, whose
/// reset sets `v = y_f'(t)`.
///
/// After impact the rod rides the floor (constrained sliding of second order: the gap's rate is
/// zero and gravity presses it on) as long as the floor does not fall away faster than
/// gravity: `y_f'' ≥ −g`, i.e. `sin ωt ≤ g/(Aω²)`. It leaves when `sin ωt` rises through
/// `g/(Aω²)`.
pub struct RodOnFloor {
    pub g: f64,
    pub a: f64,
    pub omega: f64,
}

impl RodOnFloor {
    pub fn floor(&self, t: f64) -> (f64, f64, f64) {
        let (s, c) = (self.omega * t).sin_cos();
        (
            self.a * s,
            self.a * self.omega * c,
            -self.a * self.omega * self.omega * s,
        )
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Free;

impl Model<2, 1> for RodOnFloor {
    type Mode = Free;
    fn field(&self, _mode: Free, _t: f64, x: &State<2>) -> State<2> {
        vector![x[1], -self.g]
    }
    fn surface(&self, _i: usize, t: f64, x: &State<2>) -> f64 {
        x[0] - self.floor(t).0
    }
    /// `d/dt (y − A sin ωt) = v − A ω cos ωt`, in the operation order the macro generates.
    fn surface_rate(&self, _i: usize, t: f64, _x: &State<2>, f: &State<2>) -> f64 {
        f[0] - self.a * ((self.omega * t).sin_cos().1 * (self.omega * 1.0))
    }
    /// `D r = w_v + A ω² sin(ωt) dt` of that rate along the flow of `v' = −g`, in the
    /// operation order the macro generates.
    fn rate_derivative(
        &self,
        _mode: Free,
        _i: usize,
        t: f64,
        _x: &State<2>,
        dt: f64,
        w: &State<2>,
    ) -> Option<f64> {
        Some(
            w[1] - self.a
                * ((-(self.omega * t).sin_cos().0 * (self.omega * dt)) * (self.omega * 1.0)),
        )
    }
    /// The reset assigns `v` alone: the impact acts along it (as the macro declares it).
    fn impact_direction(
        &self,
        _mode: Free,
        _i: usize,
        _d: Direction,
        _t: f64,
        _x: &State<2>,
    ) -> Option<State<2>> {
        Some(vector![0.0, 1.0])
    }
    fn watch(&self, _mode: Free, _i: usize) -> Watch {
        Watch::Falling
    }
    fn transition(
        &self,
        _mode: Free,
        _i: usize,
        _d: Direction,
        t: f64,
        x: &State<2>,
    ) -> Transition<Free, 2> {
        Transition::Jump {
            mode: Free,
            state: vector![x[0], self.floor(t).1],
        }
    }
}

/// Relative error `|a − b| / max(1, |b|)`, componentwise maximum.
pub fn rel_err<const N: usize>(a: &State<N>, b: &State<N>) -> f64 {
    (a - b)
        .iter()
        .zip(b.iter())
        .map(|(d, r)| d.abs() / r.abs().max(1.0))
        .fold(0.0, f64::max)
}
