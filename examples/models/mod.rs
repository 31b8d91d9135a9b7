//! The models of the seed paper and beyond, written with `hybrid::model!`, shared by the
//! examples (`seed_figures`) and the tests (`tests/seed.rs`, `tests/more_models.rs`).
#![allow(dead_code)]

pub mod ball;
pub mod cam;
pub mod evaporator;
pub mod relay;
pub mod roots;
pub mod smc;
pub mod stick_slip;
pub mod two_contacts;
