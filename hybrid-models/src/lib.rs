//! The models of the seed paper and beyond, most written with `hybrid::model!`, with their
//! independent references (closed forms, reduced ODEs, semi-analytic solutions), shared by the
//! examples, the tests and the benchmarks of `hybrid` (not published).

pub mod ball;
pub mod cam;
pub mod evaporator;
pub mod filippov2d;
pub mod hand_written;
pub mod interleaved;
pub mod relay;
pub mod relay_array;
pub mod rider;
pub mod roots;
pub mod smc;
pub mod stick_slip;
pub mod switches;
pub mod two_contacts;
