//! Linear time-invariant systems in state-space form.

pub mod ss;

pub use ss::StateSpace;
