//! The models of the seed paper and beyond, most written with `hybrid::model!`, shared by the
//! examples, the tests and the benchmarks.
#![allow(dead_code)]

pub mod ball;
pub mod cam;
pub mod evaporator;
pub mod filippov2d;
pub mod relay;
pub mod relay_array;
pub mod rider;
pub mod roots;
pub mod smc;
pub mod stick_slip;
pub mod two_contacts;
