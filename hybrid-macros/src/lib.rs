//! Procedural macros of the `hybrid` crate. The model DSL lands here (see the DSL issue).
