//! # acoss-analyses
//!
//! Numerics and analyses of the acoss workbench for the identification and control of
//! flexible space structures. Every function returns plain result structs; nothing here
//! knows about Rerun, files or paths.
//!
//! * [`model`] — modal models (2-6), (4-3), (5-26) and their file format.
//! * [`freq`] — $G(j\omega)$, singular values, Bode magnitude and phase.
//! * [`section3`] — test-signal and noise arithmetic of ACOSS-16 Section 3, Table 3-2.
//! * [`linalg`] — dense kernels (small SVD, …).
//! * [`lti`] — state-space systems and the modal realisation (4-3).
//! * [`cases`] — the CASES on-orbit workflow: boom model, simulator, ERA, LQG.
//! * [`control`] — loop analysis and LQG design of ACOSS-16 Section 6, the certified
//!   Nyquist test.
//! * [`formats`] — universal files (UFF), NASTRAN OP4 and MATLAB MAT files in and out.
//! * [`records`] — measured records (CSV with a time column) for ERA and identification.
//! * [`random`] — seeded normal deviates for the simulations.
//! * [`memo`] — results computed once per process (shared Monte-Carlo runs).
//! * [`printed`] — printed values of the source documents and comparisons with them.
//! * [`synthetic`] — seeded synthetic modal models of any size (tests, benchmarks, examples).
//! * [`plot`] — what a study plots: named series, quantities and roles (drawn by `acoss-viz`).
#![forbid(unsafe_code)]

pub mod cases;
pub mod control;
pub mod fmt;
pub mod formats;
pub mod freq;
pub mod ident;
pub mod likelihood;
pub mod linalg;
pub mod lti;
pub mod memo;
pub mod mle;
pub mod model;
pub mod ocm;
pub mod plot;
pub mod printed;
pub mod random;
pub mod records;
pub mod section3;
pub mod studies;
pub mod synthetic;
