//! # hybrid-core
//!
//! The engine of the `hybrid` crate: it simulates hybrid dynamical systems — modes with their
//! own vector fields, switching surfaces `h(t, x) = 0` between them, and jumps that reset the
//! state — and it follows motion *on* a switching surface (sliding modes) without chattering.
//!
//! A model implements [`Model`]; [`simulate()`] runs it with [`Options`] and returns a
//! [`Trajectory`] (accepted steps, dense-output samples, the event log, statistics) or a
//! [`Failure`]: the typed [`Error`] with the trajectory up to it.
//!
//! ## What happens at a surface
//!
//! With `fαn`, `fβn` the rates of `h` along the fields on either side (seed Fig. 5):
//!
//! * the fields agree in sign: the state **crosses**, the mode changes;
//! * both push into the surface: the state **slides** with Filippov's equivalent field
//!   `v = r fα + (1 − r) fβ`, `r = fβn/(fβn − fαn)`, integrated by the same stepper at large
//!   steps and projected back onto the surface whenever a step leaves it by more than a
//!   thousandth of the tolerance; sliding ends where `r`
//!   reaches 0 or 1 (a tangency), located as an event, and the motion continues in the mode
//!   that leaves;
//! * both push away: the surface **repels**; the engine logs it and takes the mode on the
//!   positive side.
//!
//! After an impact whose field presses on into the guard, where the impacts accumulate at once
//! (the reset maps the state to itself, or the approach is below resolution, and turns a
//! departure back with a restitution `e ≤ 1`) or at a Zeno point, the engine follows the
//! **contact** `v = f + μ d` on the guard (`d` the impact direction, `μ` the multiplier that
//! keeps it) until the contact force vanishes (see [`Motion::Constrained`]).
//!
//! Sliding on a region surface (or on the intersection of two) that reaches a further one,
//! when the modes beyond it slide back to it, continues on the **intersection** (codimension 2
//! or 3) with the multilinear combination of the fields around it that is tangent to all the
//! surfaces (Dieci and Lopez; see [`Motion::Intersection`]), until a weight reaches 0 or 1
//! and the state leaves one of the surfaces. A fourth region surface reached on a triple
//! intersection is an [`Error::IntersectionSliding`] between declared region modes.
//!
//! ## Sliding on any number of switches
//!
//! A **switch** is a surface whose sign enters the fields directly, `σᵢ = sign(hᵢ)`
//! ([`Model::switch_side`]; the `model!` macro's `sign(s)`). For fields affine in the
//! switches' signs, `f = f₀ + Σᵢ σᵢ gᵢ` (Coulomb friction, relays, sliding-mode control),
//! Filippov's set on the intersection of the switches `A` held is `f₀ + Σ uᵢ gᵢ`,
//! `uᵢ ∈ [−1, 1]`, and the engine slides on any number of them ([`Motion::Held`], switches of
//! index below [`MAX_HELD`]) with Utkin's **equivalent control**: `u` solves `q + M u = 0`,
//! `qⱼ = dhⱼ/dt|f₀`, `Mⱼᵢ = ∇hⱼ · gᵢ`, and the velocity is the field with the held signs at
//! `u` ([`Model::field_with_signs`]). `M` is kept factorised from stage to stage and checked
//! by the residual of the tangency it gives: a stage evaluates the field at the last stage's
//! control, corrects the control by a solve with `M` and the velocity by the field's
//! derivative in the signs ([`Model::field_sign_derivative`], which `model!` generates: the
//! terms a sign enters only), so on a constant `M` it costs one field, one such derivative,
//! `2k` rates and one solve (`O(k)` where `M` is diagonal); a model without the derivative
//! pays a second field instead. A switch is left where its `uᵢ` reaches `±1`, to that side.
//!
//! One switch slides as a region surface does (Filippov's combination of the two sides).
//! Wherever the state is on two or more switches of a mode whose field is affine in the signs
//! of all its switches (checked where it reaches them), and wherever a switch is reached or
//! left while switches are held, the engine decides which switches hold by the **active
//! set** at that instant: `u ∈ [−1, 1]ᵏ` with `w = q + M u` and `wᵢ = 0`
//! where `|uᵢ| < 1`, `wᵢ ≤ 0` where `uᵢ = −1`, `wᵢ ≥ 0` where `uᵢ = 1` (a box-constrained
//! linear complementarity problem over the switches the state is on, Stewart's active-set
//! view of Filippov systems). One event per switch whose motion changed is logged at that
//! instant.
//!
//! The decision has exactly one solution for every state when `−M` is a P-matrix (decoupled
//! relays; friction contacts whose own gains dominate their couplings). Where it is not, the
//! forward solution of Filippov's inclusion may not be unique, and the engine does not pick
//! one: for up to six switches it counts the solutions, and more than one (or none) is an
//! [`Error::IntersectionSliding`] saying so; for more than six it takes the solution its
//! least-index pivoting search reaches, the only one when `−M` is a P-matrix (which it does
//! not verify), and a search that does not settle is the same error. On two or three
//! switches of a mode whose field is not affine in its signs the engine takes the multilinear
//! intersection construction above (which on sign-affine fields is the same motion, at `2ᵏ`
//! fields per stage); beyond three such switches, that error.
//!
//! A region surface between declared modes reached while switches are held is crossed by the
//! held motion where the same switches hold beyond it and that motion goes on across it (one
//! event); where they do not all hold beyond it they are let go there and decided again in
//! the mode beyond. Where the state would slide on that surface and on switches at once (the
//! held motion beyond it presses back into it, or the switches let go and the surface holds
//! the state), the run ends with [`Error::IntersectionSliding`].
//!
//! Events accumulating in finite time (Zeno) end the run with [`Termination::Zeno`] naming the
//! estimated accumulation time, unless [`Model::at_zeno`] says how to continue.

mod engine;
mod error;
mod eval;
mod event;
mod factor;
mod geometry;
mod model;
mod motion;
mod options;
mod root;
mod sliding;
mod stepper;
mod trajectory;

pub use engine::simulate;
pub use error::{At, ChainLink, CsvError, Error, SurfaceRef};
pub use event::{Event, EventKind};
pub use model::{
    rate_by_difference, Direction, FilippovPoint, FilippovVelocity, Model, Side, State, Transition,
    Watch,
};
pub use motion::{Contact, Held, Intersection, Motion, NamedMotion, Slide, MAX_HELD};
pub use nalgebra;
pub use options::{Method, Options, RootFinder, SlidingMethod};
pub use trajectory::{Failure, Sample, Stats, Termination, Trajectory};
