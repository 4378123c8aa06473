//! End-to-end tests of acoss in one test binary: one link of the Rerun SDK, and one
//! process, so that the Monte-Carlo runs the reproduction and the acceptance tests share
//! are computed once (`acoss_analyses::memo`).
#![forbid(unsafe_code)]

/// The allocator the `acoss` binary uses, so that times measured here are the product's.
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

mod cases;
mod cli;
mod control;
mod formats;
mod hardening;
mod identifiability;
mod likelihood;
mod mle_acceptance;
mod ocm_acceptance;
mod ocm_cli;
mod own_structure;
mod recordings;
mod records_cli;
mod section3_figures;
