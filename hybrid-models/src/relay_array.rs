//! An array of `K` relays with a bitmask mode (bit `i` set: `xᵢ > 0`), written by hand (the
//! macro names modes one by one; `2ᴷ` of them are better generated):
//!
//! ```text
//! xᵢ' = −sign(xᵢ) + dᵢ + ramp·t·[i = 0] + coupling·sign(x_{i+1 mod K}),   i < K,
//! ```
//!
//! surfaces `hᵢ = xᵢ`, and, when the state has a component `K` (`N = K + 1`), a witness
//! `x_K' = c + 1` in corner `c`, whose growth on an intersection reveals the weights of the
//! sliding field. With `|dᵢ| + |coupling| < 1` every surface attracts: the relays hold.

use hybrid::{Direction, Model, State, Transition, Watch};

/// `K` relays; see the module docs.
pub struct RelayArray<const K: usize> {
    /// Drifts `dᵢ`.
    pub drift: [f64; K],
    /// Rate of the ramp added to relay 0's drift.
    pub ramp: f64,
    /// Coupling of each relay to the sign of the next.
    pub coupling: f64,
}

impl<const K: usize> RelayArray<K> {
    /// Decoupled relays with the given drifts.
    pub fn decoupled(drift: [f64; K]) -> Self {
        RelayArray {
            drift,
            ramp: 0.0,
            coupling: 0.0,
        }
    }

    /// `sign(xᵢ)` in `mode`.
    pub fn sign(mode: u8, i: usize) -> f64 {
        if mode & (1 << i) != 0 {
            1.0
        } else {
            -1.0
        }
    }
}

impl<const K: usize, const N: usize> Model<N, K> for RelayArray<K> {
    type Mode = u8;
    fn field(&self, mode: u8, t: f64, _x: &State<N>) -> State<N> {
        State::<N>::from_fn(|i, _| {
            if i == K {
                return f64::from(mode) + 1.0;
            }
            let ramp = if i == 0 { self.ramp * t } else { 0.0 };
            let next = if i + 1 == K { 0 } else { i + 1 };
            -Self::sign(mode, i) + self.drift[i] + ramp + self.coupling * Self::sign(mode, next)
        })
    }
    fn surface(&self, i: usize, _t: f64, x: &State<N>) -> f64 {
        x[i]
    }
    fn surface_rate(&self, i: usize, _t: f64, _x: &State<N>, f: &State<N>) -> f64 {
        f[i]
    }
    fn watch(&self, _mode: u8, _i: usize) -> Watch {
        Watch::Either
    }
    fn transition(
        &self,
        mode: u8,
        i: usize,
        d: Direction,
        _t: f64,
        _x: &State<N>,
    ) -> Transition<u8, N> {
        match d {
            Direction::Rising => Transition::Switch(mode | (1 << i)),
            Direction::Falling => Transition::Switch(mode & !(1 << i)),
        }
    }
}
