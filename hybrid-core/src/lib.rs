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
//! intersection is an [`Error::IntersectionSliding`]: sliding on four or more surfaces at once
//! is not implemented.
//!
//! Events accumulating in finite time (Zeno) end the run with [`Termination::Zeno`] naming the
//! estimated accumulation time, unless [`Model::at_zeno`] says how to continue.

mod engine;
mod error;
mod eval;
mod event;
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
    rate_by_difference, Direction, FilippovPoint, FilippovVelocity, Model, State, Transition, Watch,
};
pub use motion::{Contact, Intersection, Motion, NamedMotion, Side, Slide};
pub use nalgebra;
pub use options::{Method, Options, RootFinder, SlidingMethod};
pub use trajectory::{Failure, Sample, Stats, Termination, Trajectory};
