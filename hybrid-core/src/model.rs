//! The model contract: what a hybrid model tells the engine.
//!
//! A model has a state `x ∈ ℝᴺ` (a [`State<N>`]), a `Copy` mode type and `S` switching
//! functions `h_i(t, x)`, `i = 0..S`. Each mode has a vector field `x' = f_m(t, x)`.
//! Surfaces take part in two kinds of transition, both declared per mode by
//! [`Model::watch`] and resolved by [`Model::transition`]:
//!
//! 1. **Region switching** (Filippov systems): the sign of `h_i` selects the mode; crossing the
//!    surface changes the field, the state stays continuous ([`Transition::Switch`]).
//! 2. **Guarded jumps** (hybrid automata): crossing a guard in a given direction applies a reset
//!    map and may change the mode ([`Transition::Jump`]).
//!
//! Everything is statically dimensioned (`N`, `S` are const generics) and dispatched statically:
//! the engine is generic over the model, so a `match` on the mode inlines into the stepping loop.

use core::fmt::{Debug, Display};
use nalgebra::SVector;

/// A state vector of dimension `N`.
pub type State<const N: usize> = SVector<f64, N>;

/// A side of a switching surface: where `h < 0` or where `h > 0`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Side {
    /// `h < 0`.
    Negative,
    /// `h > 0`.
    Positive,
}

impl Side {
    /// `−1.0` on the negative side, `+1.0` on the positive one.
    #[inline]
    pub fn sign(self) -> f64 {
        match self {
            Side::Negative => -1.0,
            Side::Positive => 1.0,
        }
    }

    /// The other side.
    #[inline]
    pub fn opposite(self) -> Side {
        match self {
            Side::Negative => Side::Positive,
            Side::Positive => Side::Negative,
        }
    }

    /// The side a crossing in direction `d` ends on: positive after a rising one.
    #[inline]
    pub fn after(d: Direction) -> Side {
        match d {
            Direction::Rising => Side::Positive,
            Direction::Falling => Side::Negative,
        }
    }

    /// `±1`, as the engine keeps sides.
    #[inline]
    pub(crate) fn as_i8(self) -> i8 {
        match self {
            Side::Negative => -1,
            Side::Positive => 1,
        }
    }
}

/// Direction in which a switching function crosses zero.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Direction {
    /// `h` goes from negative to positive.
    Rising,
    /// `h` goes from positive to negative.
    Falling,
}

impl Direction {
    /// The direction of motion of a quantity changing at rate `rate` (`None` when `rate == 0`).
    pub fn of_rate(rate: f64) -> Option<Direction> {
        if rate > 0.0 {
            Some(Direction::Rising)
        } else if rate < 0.0 {
            Some(Direction::Falling)
        } else {
            None
        }
    }

    /// `+1.0` for rising, `-1.0` for falling.
    pub fn sign(self) -> f64 {
        match self {
            Direction::Rising => 1.0,
            Direction::Falling => -1.0,
        }
    }

    /// The opposite direction.
    pub fn reverse(self) -> Direction {
        match self {
            Direction::Rising => Direction::Falling,
            Direction::Falling => Direction::Rising,
        }
    }
}

impl Display for Direction {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            Direction::Rising => "rising",
            Direction::Falling => "falling",
        })
    }
}

/// Which crossings of a surface a mode reacts to (a direction filter).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Watch {
    /// The surface means nothing in this mode; crossings are not events.
    Ignore,
    /// Only crossings from negative to positive are events.
    Rising,
    /// Only crossings from positive to negative are events.
    Falling,
    /// Crossings in both directions are events (region boundaries).
    Either,
}

impl Watch {
    /// Whether a crossing in direction `d` passes this filter.
    pub fn admits(self, d: Direction) -> bool {
        matches!(
            (self, d),
            (Watch::Either, _)
                | (Watch::Rising, Direction::Rising)
                | (Watch::Falling, Direction::Falling)
        )
    }
}

/// What happens when the state crosses a watched surface.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Transition<M, const N: usize> {
    /// Nothing: the crossing is not an event after all (for instance a guard whose condition on
    /// the rest of the state does not hold).
    None,
    /// Region switch: the field changes to that of the given mode, the state is continuous.
    /// The engine compares the normal components of both fields and either crosses, slides
    /// along the surface (Filippov) or reports a repelling surface.
    Switch(M),
    /// Guarded jump: the state is reset to `state` and the mode becomes `mode`.
    Jump {
        /// Mode after the jump.
        mode: M,
        /// State after the reset.
        state: State<N>,
    },
}

/// Both fields at a point of a Filippov sliding motion on surface `i` between modes α and β,
/// with their normal components `fαn = dh_i/dt|fα`, `fβn = dh_i/dt|fβ` (seed eqs. 5–6).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FilippovPoint<const N: usize> {
    /// The field of α.
    pub fa: State<N>,
    /// The field of β.
    pub fb: State<N>,
    /// `fαn`, the rate of `h_i` along `fα`.
    pub na: f64,
    /// `fβn`, the rate of `h_i` along `fβ`.
    pub nb: f64,
}

impl<const N: usize> FilippovPoint<N> {
    /// Filippov's equivalent dynamics `v = r fα + (1 − r) fβ`, `r = fβn / (fβn − fαn)`: the
    /// convex combination of the two fields that is tangent to the surface.
    #[inline]
    pub fn velocity(&self) -> State<N> {
        let r = self.nb / (self.nb - self.na);
        self.fb + (self.fa - self.fb) * r
    }
}

/// Filippov's sliding velocity at a point of surface `i` between modes α and β, with what the
/// engine keeps of it: the difference of the fields (the direction in which it projects the
/// state back onto the surface) and the normal components (the exit functions).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FilippovVelocity<const N: usize> {
    /// `v = fβ + r (fα − fβ)`, `r = fβn / (fβn − fαn)`.
    pub velocity: State<N>,
    /// `fα − fβ`.
    pub diff: State<N>,
    /// `fαn`, the rate of `h_i` along `fα`.
    pub na: f64,
    /// `fβn`, the rate of `h_i` along `fβ`.
    pub nb: f64,
}

impl<const N: usize> From<FilippovPoint<N>> for FilippovVelocity<N> {
    /// The velocity from both fields ([`FilippovPoint::velocity`]).
    #[inline]
    fn from(p: FilippovPoint<N>) -> Self {
        FilippovVelocity {
            velocity: p.velocity(),
            diff: p.fa - p.fb,
            na: p.na,
            nb: p.nb,
        }
    }
}

/// The contract between a hybrid model and the engine.
///
/// Implementations are normally generated by the `model!` macro; hand-written ones are equally
/// welcome. All methods must be pure functions of their arguments.
pub trait Model<const N: usize, const S: usize> {
    /// The discrete mode. `Debug` names the mode in errors and event logs.
    type Mode: Copy + Eq + Debug;

    /// Vector field of `mode`: `x' = f_mode(t, x)`. The engine evaluates every mode's field at
    /// any state (it needs both fields at a surface), so it must be defined off the mode's region.
    fn field(&self, mode: Self::Mode, t: f64, x: &State<N>) -> State<N>;

    /// Switching function `h_i(t, x)` for `i < S`.
    fn surface(&self, i: usize, t: f64, x: &State<N>) -> f64;

    /// Rate of `h_i` along a field value `f`: `dh_i/dt = ∂h_i/∂t + ∇h_i · f`.
    ///
    /// The default is the central difference along the flow direction,
    /// `(h_i(t+δ, x+δf) − h_i(t−δ, x−δf)) / 2δ` with `δ = ε^{1/3} min(1, (1+‖x‖∞)/(1+‖f‖∞))`
    /// ([`rate_by_difference`]), whose error is `O(δ²)` (relative error about `1e-10` for
    /// smooth surfaces of the state's size).
    /// Override it when the gradient is known in closed form (the `model!` macro does, for
    /// every surface whose expression it can differentiate).
    fn surface_rate(&self, i: usize, t: f64, x: &State<N>, f: &State<N>) -> f64 {
        rate_by_difference(self, i, t, x, f)
    }

    /// The derivative of the rate `r(t, x) = dh_i/dt|f_mode(t, x)` (the rate of `h_i` along
    /// `mode`'s own field) in the direction `(dt, w)` of time and state:
    ///
    /// ```text
    /// D r = ∂r/∂t · dt + ∇r · w.
    /// ```
    ///
    /// Along the flow (`dt = 1`, `w = f_mode(t, x)`) it is the second derivative `d²h_i/dt²`;
    /// along an impact direction (`dt = 0`, `w = d`) it is what the multiplier of a contact
    /// acts on. The engine asks for it on the guards of jumps: whether a rebound comes back,
    /// the multiplier `μ = −D_f r / D_d r` of a position-level contact, and where that
    /// contact lifts off (where `D_f r` changes sign); and, along the flow, on every surface
    /// a mode watches, to check that a step's model of the surface has its curvature at the
    /// step's ends (a guard oscillating inside a long step).
    ///
    /// `None` (the default) lets the engine difference the rate: Richardson-extrapolated
    /// central differences with a time step `τ = ε^{1/4} min(1, (1+‖x‖∞)/(1+‖f‖∞))`, at most
    /// `ε^{1/4}` whatever the offset of the geometry. The `model!` macro generates it for every
    /// guard of a mode's jumps whose surface, field and `let` bindings it can differentiate.
    fn rate_derivative(
        &self,
        mode: Self::Mode,
        i: usize,
        t: f64,
        x: &State<N>,
        dt: f64,
        w: &State<N>,
    ) -> Option<f64> {
        let _ = (mode, i, t, x, dt, w);
        None
    }

    /// Both fields and their normal components at `(t, x)` for Filippov sliding on surface `i`
    /// between `alpha` and `beta`: `fα = f_α(t, x)`, `fβ = f_β(t, x)`, `fαn = dh_i/dt|fα`,
    /// `fβn = dh_i/dt|fβ`. The engine calls it at every stage of a sliding step.
    ///
    /// The default evaluates [`Model::field`] twice and [`Model::surface_rate`] twice. The
    /// `model!` macro overrides it with one straight-line function per pair of neighbouring
    /// modes, so that subexpressions the two fields share are computed once.
    #[inline]
    fn filippov_point(
        &self,
        i: usize,
        alpha: Self::Mode,
        beta: Self::Mode,
        t: f64,
        x: &State<N>,
    ) -> FilippovPoint<N> {
        let fa = self.field(alpha, t, x);
        let fb = self.field(beta, t, x);
        FilippovPoint {
            na: self.surface_rate(i, t, x, &fa),
            nb: self.surface_rate(i, t, x, &fb),
            fa,
            fb,
        }
    }

    /// Filippov's sliding velocity on surface `i` between `alpha` and `beta` at `(t, x)`, with
    /// `fα − fβ` and the normal components ([`FilippovVelocity`]). The engine calls it at every
    /// stage of a step that slides on one surface; its result must agree with
    /// [`Model::filippov_point`] to rounding.
    ///
    /// The default computes it from [`Model::filippov_point`]. The `model!` macro overrides it
    /// for pairs of modes whose fields it can subtract symbolically: terms the two fields share
    /// cancel in `fα − fβ` before anything is evaluated, so the sliding velocity costs the field
    /// of β plus the (often small) difference, and `1/(fβn − fαn)` does not wait for `fβn`.
    #[inline(always)]
    fn filippov_velocity(
        &self,
        i: usize,
        alpha: Self::Mode,
        beta: Self::Mode,
        t: f64,
        x: &State<N>,
    ) -> FilippovVelocity<N> {
        self.filippov_point(i, alpha, beta, t, x).into()
    }

    /// The side of switch `i` in `mode`, or `None` (the default) when surface `i` is not a
    /// switch of the model.
    ///
    /// A *switch* is a surface whose sign enters the fields directly: a field written with
    /// `σᵢ = sign(hᵢ)` (dry friction `−F sign(v − v_belt)`, a relay `−sign(e)`), which the
    /// mode carries as `σᵢ = ±1` ([`Model::field_with_signs`] evaluates it with any `σᵢ`).
    /// A switch is watched both ways in every mode, and its crossing towards the other side
    /// is the [`Transition::Switch`] to the mode with that side flipped (and nothing else
    /// changed); towards the side the mode is on it is [`Transition::None`]. The `model!`
    /// macro declares every surface written as `sign(s)` in a field.
    fn switch_side(&self, mode: Self::Mode, i: usize) -> Option<Side> {
        let _ = (mode, i);
        None
    }

    /// The field of `mode` with `sign(hᵢ)` replaced by `signs[i]` for every switch `i` of the
    /// model ([`Model::switch_side`]; the other entries are not read), or `None` (the default)
    /// for a model without switches. With `signs[i]` the mode's own sides it is
    /// [`Model::field`].
    ///
    /// The engine slides on the intersection of any number of switches with it, for fields
    /// affine in the signs, `f = f₀ + Σᵢ σᵢ gᵢ`: there Filippov's set is `f₀ + Σᵢ uᵢ gᵢ`,
    /// `uᵢ ∈ [−1, 1]`, and the sliding motion is the one with the *equivalent control* `u`
    /// that keeps every held `hᵢ` at zero (see the crate docs).
    fn field_with_signs(
        &self,
        mode: Self::Mode,
        t: f64,
        x: &State<N>,
        signs: &[f64; S],
    ) -> Option<State<N>> {
        let _ = (mode, t, x, signs);
        None
    }

    /// The change of [`Model::field_with_signs`] for a change `dsigns` of the signs at
    /// `signs`, its derivative in that direction:
    ///
    /// ```text
    /// Σᵢ dσᵢ ∂f/∂σᵢ (t, x, σ),   for a field affine in the signs  Σᵢ dσᵢ gᵢ,
    /// ```
    ///
    /// which is `field_with_signs(signs + dsigns) − field_with_signs(signs)` where the field is
    /// affine in the signs `dsigns` changes. `None` (the default) where the model does not
    /// provide it: the engine then evaluates the field again. `model!` generates it by
    /// differentiating the modes' expressions in their `sign(..)`s (`gᵢ` is the coefficient of
    /// `sign(hᵢ)`), so that it costs only the terms a sign enters.
    ///
    /// The engine calls it while sliding on several switches (`Motion::Held`): to correct the
    /// velocity for a new equivalent control, and for the Newton step back onto the switches.
    /// It does not evaluate the field at the corrected signs then, so give it only for fields
    /// affine in the signs (`model!` gives it only for modes it sees are: no derivative that
    /// names a sign): where the field is affine where a motion begins (which the engine
    /// checks) but not further along, the correction is the linearisation and goes unnoticed.
    /// It is not counted in [`crate::Stats::field_evaluations`].
    fn field_sign_derivative(
        &self,
        mode: Self::Mode,
        t: f64,
        x: &State<N>,
        signs: &[f64; S],
        dsigns: &[f64; S],
    ) -> Option<State<N>> {
        let _ = (mode, t, x, signs, dsigns);
        None
    }

    /// Which crossings of surface `i` are events while in `mode`.
    fn watch(&self, mode: Self::Mode, i: usize) -> Watch;

    /// What a crossing of surface `i` in direction `direction` at `(t, x)` does in `mode`.
    /// Called only for crossings that [`Model::watch`] admits, and, while the engine follows a
    /// sliding motion after a jump, at states near the point of contact (see the crate docs).
    ///
    /// For a region switch, the mode entered should be found from `mode`'s own sides of the
    /// other surfaces that bound its region, not from their signs at `x`: the state may sit
    /// exactly on one of them (sliding along it) where its sign says nothing. The `model!`
    /// macro does so.
    fn transition(
        &self,
        mode: Self::Mode,
        i: usize,
        direction: Direction,
        t: f64,
        x: &State<N>,
    ) -> Transition<Self::Mode, N>;

    /// The direction `d` in which the jump of `mode` on guard `i` in `direction` changes the
    /// state at `(t, x)` (an impact law's direction: for Newton's law on a velocity, along that
    /// velocity), for the contact motion `f + μ d` that follows an impact whose field presses
    /// on into the guard (see the crate docs). Only its direction matters (the engine scales
    /// it to max-norm 1). `None` (the default) lets the engine take it from the reset: the
    /// column of `DR − I` (the reset's change per unit change of one state) that moves the
    /// contact's constraint most. Declare it where that change does not show it (a reset that
    /// also moves other states), or where the reset is not defined along the contact (a guard
    /// that fails there); it also saves the `N + 1` resets the engine's own choice costs at
    /// every stage. The `model!` macro declares it from a jump's `impact { … }` block.
    fn impact_direction(
        &self,
        mode: Self::Mode,
        i: usize,
        direction: Direction,
        t: f64,
        x: &State<N>,
    ) -> Option<State<N>> {
        let _ = (mode, i, direction, t, x);
        None
    }

    /// What happens at a Zeno point: events of `mode` on surface `i` accumulate at time `t`,
    /// where the state is (approximately) `x`. Return the mode and state with which the
    /// simulation continues past the accumulation point (a ball at rest on the floor), or
    /// `None` (the default): impacts whose flight presses back into the guard then continue
    /// as the contact motion from the accumulation point (or leave the guard at once where
    /// the field no longer presses there), and other accumulations end the run with
    /// [`crate::Termination::Zeno`].
    fn at_zeno(
        &self,
        mode: Self::Mode,
        i: usize,
        t: f64,
        x: &State<N>,
    ) -> Option<(Self::Mode, State<N>)> {
        let _ = (mode, i, t, x);
        None
    }

    /// The name of surface `i` for messages (errors name surfaces by it), or `None` (the
    /// default) to name it by its index. The `model!` macro gives the declared name.
    fn surface_name(&self, i: usize) -> Option<&'static str> {
        let _ = i;
        None
    }

    /// Calls `visit(name, value)` for every real parameter, so the engine can reject non-finite
    /// parameters before it starts. The default visits nothing.
    fn visit_parameters(&self, visit: &mut dyn FnMut(&'static str, f64)) {
        let _ = visit;
    }
}

/// `ε^{1/3}` (`ε = f64::EPSILON`), the relative step of central differences: `f64::cbrt` is not
/// a `const fn`, and the engine would otherwise compute it at every difference.
pub(crate) const EPS_CBRT: f64 = 6.055_454_452_393_339_5e-6;

/// `ε^{1/4} = 2⁻¹³`, the relative step of second differences.
pub(crate) const EPS_QUARTER: f64 = 1.220_703_125e-4;

/// The time scale `min(1, (1+‖x‖∞)/(1+‖f‖∞))` of a field `f` at `x`: the time it takes to move
/// the state by its own size, at most 1, so that a geometry offset far from the origin (a
/// large `‖x‖`) does not stretch the differences taken over it.
pub(crate) fn time_scale<const N: usize>(x: &State<N>, f: &State<N>) -> f64 {
    ((1.0 + x.amax()) / (1.0 + f.amax())).min(1.0)
}

/// The rate `dh_i/dt` along `f` by the central difference along the flow direction,
/// `(h_i(t+δ, x+δf) − h_i(t−δ, x−δf)) / 2δ`, `δ = ε^{1/3} min(1, (1+‖x‖∞)/(1+‖f‖∞))` (a
/// time of the field's own scale: the time the state takes to move by its own size, at most
/// 1): the default of [`Model::surface_rate`], available to implementations that know only
/// some rates exactly. Its truncation is
/// `δ² |d³h/dt³| / 6`, its rounding `ε |h|ₜₑᵣₘₛ / δ` (the size of the terms `h` is a
/// difference of: about `1e-10` relative for a surface of the state's size, `4e-7` for a
/// guard offset by `10⁴`).
pub fn rate_by_difference<Md, const N: usize, const S: usize>(
    model: &Md,
    i: usize,
    t: f64,
    x: &State<N>,
    f: &State<N>,
) -> f64
where
    Md: Model<N, S> + ?Sized,
{
    let delta = EPS_CBRT * time_scale(x, f);
    let plus = model.surface(i, t + delta, &(x + f * delta));
    let minus = model.surface(i, t - delta, &(x - f * delta));
    (plus - minus) / (2.0 * delta)
}

#[cfg(test)]
mod tests {
    #[test]
    fn difference_steps_are_the_powers_of_epsilon() {
        assert_eq!(super::EPS_CBRT, f64::EPSILON.cbrt());
        assert_eq!(super::EPS_QUARTER, f64::EPSILON.powf(0.25));
    }
}
