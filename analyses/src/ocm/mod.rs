//! The optimal-control model of the human operator and its identification (seed 001,
//! "Model Estimation and Identification of Manual Controller Objectives in Complex
//! Tracking Tasks").
//!
//! * [`model`] — task, parameters, conventions; gains, delayed Kalman filter and predictor,
//!   the closed-loop covariance $E\{\chi\chi^\mathsf{T}\}$ (eqs. (1), (2)).
//! * [`freq`] — $H(s)$ of (3), $T_{uc}$, $T_{\varepsilon c}$ of (5)–(7), $Y_{p,\mathrm{eff}}$,
//!   the remnant (8).
//! * [`tasks`] — the pursuit tasks with $K/s$ and $K/s^2$.
//! * [`gauss_newton`] — the matching costs $M_T$, $M_F$, the Gauss–Newton search and the
//!   sensitivities $\Delta M_i$ of the paper, with the Jacobian's rank.
//! * [`file`] — the user's task (TOML, schema `acoss-ocm-task/1`) and statistics (CSV).
//! * [`experiment`] — a seeded simulation of the operator in the loop and the statistics
//!   measured from it.

pub mod experiment;
pub mod file;
pub mod freq;
pub mod gauss_newton;
pub mod ident;
pub mod model;
pub mod tasks;
