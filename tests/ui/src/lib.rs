//! Host of the `model!` ui tests; see `tests/compile.rs`.
