//! Linear time-invariant systems: state space, discretisation, poles and zeros, LQR and
//! Kalman gains.

pub mod discretize;
pub mod file;
pub mod lqg;
pub mod ss;
pub mod zeros;

pub use ss::StateSpace;
