//! The integration tests of `acoss-analyses` in one test binary: one link, and one
//! process, so that what several tests need (`acoss_analyses::memo`) is computed once.
#![forbid(unsafe_code)]

/// The allocator the `acoss` binary uses, so that times measured here are the product's.
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

mod acoss_models;
mod cases;
mod control;
mod formats_import;
mod identifiability_bias;
mod identifiability_stability;
mod identifiability_tables;
mod likelihood;
mod mle;
mod nyquist_certified;
mod ocm;
mod parsers_properties;
mod riccati_scaling;
mod slicot_riccati;
