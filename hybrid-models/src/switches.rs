//! Hand-written models with many switches (`Model::switch_side`, `Model::field_with_signs`),
//! generic in their number: decoupled relays and chains of masses on a belt with Coulomb
//! friction, the reduced ODE of a chain whose contacts all stick, and a stack of masses
//! rubbing on one another (coupled contacts).

use hybrid::{Direction, Model, Side, State, Transition, Watch};

/// The sides of up to 64 switches, bit `i` set on the positive side of switch `i`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Sides(pub u64);

impl Sides {
    /// `±1` by the side of switch `i`.
    pub fn sign(self, i: usize) -> f64 {
        if self.0 >> i & 1 == 1 {
            1.0
        } else {
            -1.0
        }
    }

    /// The side of switch `i`.
    pub fn side(self, i: usize) -> Side {
        if self.0 >> i & 1 == 1 {
            Side::Positive
        } else {
            Side::Negative
        }
    }

    /// The sides with switch `i` on `side`.
    pub fn with(self, i: usize, side: Side) -> Sides {
        match side {
            Side::Positive => Sides(self.0 | 1 << i),
            Side::Negative => Sides(self.0 & !(1 << i)),
        }
    }

    /// All of `k` switches on their positive sides.
    pub fn all_positive(k: usize) -> Sides {
        Sides(if k == 64 { u64::MAX } else { (1 << k) - 1 })
    }

    /// The crossing of switch `i` in direction `d`: the side flips (no switch towards the
    /// side it is on).
    pub fn cross<const N: usize>(self, i: usize, d: Direction) -> Transition<Sides, N> {
        let next = self.with(i, Side::after(d));
        if next == self {
            Transition::None
        } else {
            Transition::Switch(next)
        }
    }
}

/// `K` decoupled relays with ramping drifts, `xᵢ' = cᵢ + b t − sign(xᵢ)`.
pub struct Relays<const K: usize> {
    /// The drifts at `t = 0`.
    pub c: [f64; K],
    /// Their rate of change.
    pub b: f64,
}

impl<const K: usize> Relays<K> {
    /// Drifts spread over `(−0.9, 0.5)` in an order unlike the index, ramping at `b`.
    pub fn spread(b: f64) -> Self {
        let c = core::array::from_fn(|i| -0.9 + 1.4 * ((i * 37 % K) as f64 + 0.5) / K as f64);
        Relays { c, b }
    }

    fn drifts(&self, signs: impl Fn(usize) -> f64, t: f64) -> State<K> {
        State::<K>::from_fn(|i, _| self.c[i] + self.b * t - signs(i))
    }
}

impl<const K: usize> Model<K, K> for Relays<K> {
    type Mode = Sides;

    fn field(&self, mode: Sides, t: f64, _x: &State<K>) -> State<K> {
        self.drifts(|i| mode.sign(i), t)
    }

    fn field_with_signs(
        &self,
        _mode: Sides,
        t: f64,
        _x: &State<K>,
        signs: &[f64; K],
    ) -> Option<State<K>> {
        Some(self.drifts(|i| signs[i], t))
    }

    fn field_sign_derivative(
        &self,
        _mode: Sides,
        _t: f64,
        _x: &State<K>,
        _signs: &[f64; K],
        dsigns: &[f64; K],
    ) -> Option<State<K>> {
        Some(State::<K>::from_fn(|i, _| -dsigns[i]))
    }

    fn switch_side(&self, mode: Sides, i: usize) -> Option<Side> {
        Some(mode.side(i))
    }

    fn surface(&self, i: usize, _t: f64, x: &State<K>) -> f64 {
        x[i]
    }

    fn surface_rate(&self, i: usize, _t: f64, _x: &State<K>, f: &State<K>) -> f64 {
        f[i]
    }

    fn watch(&self, _mode: Sides, _i: usize) -> Watch {
        Watch::Either
    }

    fn transition(
        &self,
        mode: Sides,
        i: usize,
        d: Direction,
        _t: f64,
        _x: &State<K>,
    ) -> Transition<Sides, K> {
        mode.cross(i, d)
    }
}

/// `N/2` unit masses in a row on a belt moving at `vb`, the first tied to a wall by a spring
/// `kw`, neighbours by springs `k`; `K` of them (every `N/(2K)`-th, from the first) pressed on
/// the belt with Coulomb friction `−fs sign(vᵢ − vb)`. State `(x₀ … x_{N/2−1}, v₀ …)`; switch
/// `i` the slip of contact mass `i N/(2K)`.
pub struct Chain<const K: usize, const N: usize> {
    /// Spring between neighbours.
    pub k: f64,
    /// Spring to the wall.
    pub kw: f64,
    /// Friction force.
    pub fs: f64,
    /// Belt speed.
    pub vb: f64,
}

impl<const K: usize, const N: usize> Chain<K, N> {
    /// The number of masses.
    pub const MASSES: usize = N / 2;

    /// The mass of contact `i`.
    pub fn contact(i: usize) -> usize {
        i * (N / 2 / K)
    }

    /// The spring force on mass `i` at the positions `x`.
    pub fn spring(&self, i: usize, x: &[f64]) -> f64 {
        let m = N / 2;
        let left = if i == 0 {
            -self.kw * x[0]
        } else {
            -self.k * (x[i] - x[i - 1])
        };
        let right = if i + 1 < m {
            self.k * (x[i + 1] - x[i])
        } else {
            0.0
        };
        left + right
    }

    fn chain_field(&self, x: &State<N>, signs: impl Fn(usize) -> f64) -> State<N> {
        let m = N / 2;
        let stride = m / K;
        let pos = &x.as_slice()[..m];
        State::<N>::from_fn(|r, _| {
            if r < m {
                x[m + r]
            } else {
                let j = r - m;
                let friction = if j.is_multiple_of(stride) {
                    self.fs * signs(j / stride)
                } else {
                    0.0
                };
                self.spring(j, pos) - friction
            }
        })
    }
}

impl<const K: usize, const N: usize> Model<N, K> for Chain<K, N> {
    type Mode = Sides;

    fn field(&self, mode: Sides, _t: f64, x: &State<N>) -> State<N> {
        self.chain_field(x, |i| mode.sign(i))
    }

    fn field_with_signs(
        &self,
        _mode: Sides,
        _t: f64,
        x: &State<N>,
        signs: &[f64; K],
    ) -> Option<State<N>> {
        Some(self.chain_field(x, |i| signs[i]))
    }

    fn field_sign_derivative(
        &self,
        _mode: Sides,
        _t: f64,
        _x: &State<N>,
        _signs: &[f64; K],
        dsigns: &[f64; K],
    ) -> Option<State<N>> {
        let m = N / 2;
        let stride = m / K;
        Some(State::<N>::from_fn(|r, _| {
            if r >= m && (r - m).is_multiple_of(stride) {
                -self.fs * dsigns[(r - m) / stride]
            } else {
                0.0
            }
        }))
    }

    fn switch_side(&self, mode: Sides, i: usize) -> Option<Side> {
        Some(mode.side(i))
    }

    fn surface(&self, i: usize, _t: f64, x: &State<N>) -> f64 {
        x[N / 2 + Self::contact(i)] - self.vb
    }

    fn surface_rate(&self, i: usize, _t: f64, _x: &State<N>, f: &State<N>) -> f64 {
        f[N / 2 + Self::contact(i)]
    }

    fn watch(&self, _mode: Sides, _i: usize) -> Watch {
        Watch::Either
    }

    fn transition(
        &self,
        mode: Sides,
        i: usize,
        d: Direction,
        _t: f64,
        _x: &State<N>,
    ) -> Transition<Sides, N> {
        mode.cross(i, d)
    }
}

/// The reduced ODE of a [`Chain`] of `2K` masses with contacts on the even ones, while every
/// contact sticks: the stuck masses ride the belt, `x_{2i} = x_{2i}(0) + vb t`, and the odd
/// ones move under the springs alone. State `(x₁, x₃, …, v₁, v₃, …)`, `R = 2K`.
pub struct ChainReduced<const K: usize, const R: usize> {
    /// Spring between neighbours.
    pub k: f64,
    /// Belt speed.
    pub vb: f64,
    /// The stuck masses' positions at `t = 0`.
    pub stuck0: [f64; K],
}

impl<const K: usize, const R: usize> Model<R, 0> for ChainReduced<K, R> {
    type Mode = ();

    fn field(&self, _mode: (), t: f64, x: &State<R>) -> State<R> {
        let m = 2 * K;
        let pos = |j: usize| {
            if j.is_multiple_of(2) {
                self.stuck0[j / 2] + self.vb * t
            } else {
                x[j / 2]
            }
        };
        State::<R>::from_fn(|r, _| {
            if r < K {
                x[K + r]
            } else {
                let j = 2 * (r - K) + 1;
                let right = if j + 1 < m {
                    self.k * (pos(j + 1) - pos(j))
                } else {
                    0.0
                };
                -self.k * (pos(j) - pos(j - 1)) + right
            }
        })
    }

    fn surface(&self, _i: usize, _t: f64, _x: &State<R>) -> f64 {
        f64::NAN
    }

    fn watch(&self, _mode: (), _i: usize) -> Watch {
        Watch::Ignore
    }

    fn transition(
        &self,
        _mode: (),
        _i: usize,
        _d: Direction,
        _t: f64,
        _x: &State<R>,
    ) -> Transition<(), R> {
        Transition::None
    }
}

/// A [`Chain`] whose contacts all stick, in the chain's own coordinates: the equivalent
/// control written out by hand, so the contact masses' velocities stay at the belt's
/// (`vᵢ' = 0`) and the others move under the springs. The same `N` states as the chain, with
/// no switches: the limit of the engine's held motion without its machinery.
pub struct ChainHeld<const K: usize, const N: usize> {
    /// Spring between neighbours.
    pub k: f64,
    /// Spring to the wall.
    pub kw: f64,
}

impl<const K: usize, const N: usize> Model<N, 0> for ChainHeld<K, N> {
    type Mode = ();

    fn field(&self, _mode: (), _t: f64, x: &State<N>) -> State<N> {
        let chain = Chain::<K, N> {
            k: self.k,
            kw: self.kw,
            fs: 0.0,
            vb: 0.0,
        };
        let m = N / 2;
        let stride = m / K;
        let pos = &x.as_slice()[..m];
        State::<N>::from_fn(|r, _| {
            if r < m {
                x[m + r]
            } else if (r - m).is_multiple_of(stride) {
                0.0
            } else {
                chain.spring(r - m, pos)
            }
        })
    }

    fn surface(&self, _i: usize, _t: f64, _x: &State<N>) -> f64 {
        f64::NAN
    }

    fn watch(&self, _mode: (), _i: usize) -> Watch {
        Watch::Ignore
    }

    fn transition(
        &self,
        _mode: (),
        _i: usize,
        _d: Direction,
        _t: f64,
        _x: &State<N>,
    ) -> Transition<(), N> {
        Transition::None
    }
}

/// `N/2` unit masses stacked on one another, the lowest tied to a wall by a spring `kw`, each
/// rubbing on the one below with Coulomb friction `fs`: contact `i` (of `K = N/2 − 1`) between
/// masses `i` and `i + 1`, its slip `vᵢ₊₁ − vᵢ`, pushes mass `i + 1` by `−fs sign` and mass `i`
/// by `+fs sign`. The gains couple neighbouring contacts: `M = fs · tridiag(1, −2, 1)`, the
/// banded matrix of a chain. State `(x₀ … x_{N/2−1}, v₀ …)`.
pub struct Stack<const K: usize, const N: usize> {
    /// Spring of the lowest mass to the wall.
    pub kw: f64,
    /// Friction force of each contact.
    pub fs: f64,
}

impl<const K: usize, const N: usize> Stack<K, N> {
    /// The friction forces for the contacts' signs `sign`, with the wall spring's force.
    fn stack_field(&self, x: &State<N>, sign: impl Fn(usize) -> f64) -> State<N> {
        let m = N / 2;
        State::<N>::from_fn(|r, _| {
            if r < m {
                return x[m + r];
            }
            let j = r - m;
            let below = if j > 0 { -self.fs * sign(j - 1) } else { 0.0 };
            let above = if j < K { self.fs * sign(j) } else { 0.0 };
            let wall = if j == 0 { -self.kw * x[0] } else { 0.0 };
            wall + below + above
        })
    }
}

impl<const K: usize, const N: usize> Model<N, K> for Stack<K, N> {
    type Mode = Sides;

    fn field(&self, mode: Sides, _t: f64, x: &State<N>) -> State<N> {
        self.stack_field(x, |i| mode.sign(i))
    }

    fn field_with_signs(
        &self,
        _mode: Sides,
        _t: f64,
        x: &State<N>,
        signs: &[f64; K],
    ) -> Option<State<N>> {
        Some(self.stack_field(x, |i| signs[i]))
    }

    fn field_sign_derivative(
        &self,
        _mode: Sides,
        _t: f64,
        _x: &State<N>,
        _signs: &[f64; K],
        dsigns: &[f64; K],
    ) -> Option<State<N>> {
        let with = Stack::<K, N> {
            kw: 0.0,
            fs: self.fs,
        };
        // At zero state the positions' rates and the wall spring vanish: the friction alone.
        Some(with.stack_field(&State::<N>::zeros(), |i| dsigns[i]))
    }

    fn switch_side(&self, mode: Sides, i: usize) -> Option<Side> {
        Some(mode.side(i))
    }

    fn surface(&self, i: usize, _t: f64, x: &State<N>) -> f64 {
        x[N / 2 + i + 1] - x[N / 2 + i]
    }

    fn surface_rate(&self, i: usize, _t: f64, _x: &State<N>, f: &State<N>) -> f64 {
        f[N / 2 + i + 1] - f[N / 2 + i]
    }

    fn watch(&self, _mode: Sides, _i: usize) -> Watch {
        Watch::Either
    }

    fn transition(
        &self,
        mode: Sides,
        i: usize,
        d: Direction,
        _t: f64,
        _x: &State<N>,
    ) -> Transition<Sides, N> {
        mode.cross(i, d)
    }
}
