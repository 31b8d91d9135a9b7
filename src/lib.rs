pub use hybrid_core::*;
