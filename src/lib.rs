//! # hybrid
//!
//! Simulation of hybrid dynamical systems — modes with their own vector fields, switching
//! surfaces, and jumps that reset the state — with chatter-free handling of sliding motion.
//! This facade re-exports the engine ([`hybrid_core`]) and the [`model!`] macro; depend on it
//! alone.
//!
//! See the README for the engine's semantics and options, and [`model!`] for the language.

pub use hybrid_core::*;

/// Declares a hybrid model. The block holds one model:
///
/// ```
/// hybrid::model! {
///     /// A ball bouncing on a floor with restitution `e`.
///     pub model BouncingBall {
///         /// Gravity.
///         param g: f64 = 9.81;
///         /// Restitution coefficient.
///         param e: f64 = 0.8;
///         state height, velocity;
///         surface floor = height;
///         mode Flight {
///             d(height) = velocity;
///             d(velocity) = -g;
///             on floor falling => Flight { velocity = -e * velocity; }
///             zeno floor => Rest { height = 0.0; velocity = 0.0; }
///         }
///         mode Rest {
///             d(height) = 0.0;
///             d(velocity) = 0.0;
///         }
///     }
/// }
///
/// let ball = BouncingBall::default().with_e(0.5);
/// let x0 = BouncingBall::state(1.0, 0.0);
/// let traj = hybrid::simulate(&ball, BouncingBallMode::Flight, 0.0, x0, 3.0,
///                             &hybrid::Options::default()).unwrap();
/// assert_eq!(traj.last.motion, hybrid::Motion::Mode(BouncingBallMode::Rest));
/// assert_eq!(traj.last.x[BouncingBall::HEIGHT], 0.0);
/// ```
///
/// ## Items
///
/// | item | meaning |
/// |---|---|
/// | `param name: Type = default;` | a parameter: a public field of the model struct, with its default (`Default`) and a builder `with_name(value)`; `f64` parameters are checked for finiteness before a run; parameter types must be `Copy` |
/// | `state a, b, c;` | state components, in state-vector order; `Model::A`, … are their indices and `Model::state(a, b, c)` builds a state vector |
/// | `surface name = expr;` | a switching function `h(t, x)`; `Model::NAME` is its index |
/// | `mode Name { ... }` | a mode: a variant of the generated enum `ModelMode` |
/// | `mode Name where s < 0, r > 0 { ... }` | a region mode: active where the signs of the named surfaces are as given (`,` or `&&` between conditions); crossing one of them switches to the region mode on the other side, and the engine slides along the surface when both fields push into it |
/// | `let pat = expr;` | a binding every mode shares (a spring force written once): each mode's body, each jump's guard, reset and impact block and each `zeno` reset sees it as its own first `let` (after the parameters and states; a mode's own `let` may shadow it). Surfaces do not see it. Doc comments only |
/// | `crate = path;` | the path the generated code names this crate by (`::hybrid` without it), for a dependency renamed in `Cargo.toml` (`crate = ::sim;`) or a re-export (`crate = ::my_lib::hybrid;`) |
///
/// Inside a mode:
///
/// | item | meaning |
/// |---|---|
/// | `let pat = expr;` | a local binding, visible to the items after it |
/// | `d(state) = expr;` | the derivative of `state` (every state exactly once) |
/// | `sign(surface)` in an expression | `±1.0` by the side of `surface`, which becomes a *switch*: the mode stands for every sign pattern of its switches, and the generated mode type carries their sides (below). Only declared surfaces, only inside modes (not inside a macro call such as `format!`); a switch cannot also bound a region mode (`where`) or guard a jump or a `zeno` clause. A function of your own named `sign` cannot be called in a model |
/// | `on surface rising => Target { state = expr; ... }` | a guarded jump when `surface` crosses zero upwards (`falling`, `either`), optionally `on surface falling if condition => ...`; the assignments are simultaneous (right-hand sides see the state before the jump) and unassigned states keep their values; the first jump whose direction and condition hold fires |
/// | `on surface falling => Target { ... } impact { state = expr; ... }` | the jump's impact direction `d` (components not given are 0, only the direction matters): the contact that follows inelastic impacts moves with `f + μ d` ([`Model::impact_direction`]); without it, a reset that assigns one state acts along that state (every column of its `DR − I` does), and for other resets the engine takes the column of `DR − I` that moves the guard most. When no jump's guard holds at a contact state, the first jump in that direction with an impact direction gives it |
/// | `zeno surface => Target { ... }` | how to continue when jumps on `surface` accumulate (Zeno): the mode and the state past the accumulation point |
///
/// Expressions are ordinary Rust over the states, the parameters, the time `t` and local
/// bindings. Doc comments and attributes on the model and its items carry over to the generated
/// items. Mistakes are compile errors pointing at the offending token (all of them at once):
/// missing, duplicate or unknown derivatives; unknown states, surfaces, modes or directions;
/// duplicate names; overlapping regions; unreachable jumps; a surface that reads neither a state
/// nor `t`; a model without states or modes.
///
/// ## What it generates
///
/// For `model Name` with `N` states and `S` surfaces: `struct Name` (the parameters, `Clone`,
/// `Debug`, `PartialEq`, `Default`), `enum NameMode` (`Clone`, `Copy`, `Debug`, `Display`,
/// `PartialEq`, `Eq`, `Hash`), the index constants, `STATE_NAMES`, `SURFACE_NAMES`, `MODES`,
/// `Name::state(..)`, `Name::mode_at(t, x)` for region models, and
/// `impl hybrid::Model<N, S> for Name`. With switches (`sign(s)`), `Model::Mode` is
/// `struct NameSwitched { pub mode: NameMode, .. }`, the declared mode with the side of every
/// switch (`side(s)`, `with_side(s, side)`, `Debug` as `Mode[s+ r-]`), `Name::SWITCHES`
/// lists the switches and `Name::start(&self, mode, t, x)` gives the mode with each switch on
/// the side of its surface at `(t, x)`; a crossing of a switch flips its side (in every mode), a
/// jump takes each switch's side from the state after the reset. The Model implementation is
/// `impl hybrid::Model<N, S> for Name` as straight-line code: a `match` on the mode, the user's
/// expressions inline, no allocation, no `dyn`. `surface_rate` is generated exactly by
/// differentiating each surface's expression along the flow (`+ − * /`, `sin`, `cos`, `tan`,
/// `exp`, `ln`, `sqrt`, `abs`, `powi`, `powf`, `sin_cos`, states, parameters and `t`); a surface
/// it cannot differentiate (a call of a function of your own) falls back to
/// [`rate_by_difference`]. On the guards of every mode's jumps, `rate_derivative` is the
/// derivative of that rate along any direction `(dt, w)` of time and state (`d²h/dt²` along the
/// flow), by forward symbolic differentiation of the mode's `let`s and field components; a
/// value it cannot differentiate leaves the guards that need it to the engine's difference,
/// and a `let` with a pattern other than a name (a tuple) the whole mode. For every surface and pair of region modes that meet across it,
/// `filippov_point` evaluates both fields in one function, and `filippov_velocity` gives
/// Filippov's sliding velocity from the symbolic difference of the two fields: terms they share
/// cancel before anything is evaluated (when both modes bind the same `let`s), so a sliding
/// stage costs one field and the difference (see [`Model::filippov_velocity`]); a component
/// whose numerator `fα_k fβn − fβ_k fαn` expands to a single product is that product over
/// `fβn − fαn` (constant fields give the reduced field, e.g. `2/(2 − x₁)`), and
/// `1/(fβn − fαn)` is computed beside `fβn` instead of after it (for the seed's evaporator the
/// difference is `(−p/(I C), L)` and its reciprocal one division, `I C/p`). Along a flat
/// surface (`h = ±x_k + g(t)`) the sliding velocity keeps `h` exactly: `x_k' = ∓g'(t)`.
pub use hybrid_macros::model;

/// The README's examples, compiled and run as doc tests.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;
