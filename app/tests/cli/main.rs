//! Tests of the `acoss` binary as a process: the help examples, and output sets under
//! kill.
#![forbid(unsafe_code)]

mod help_examples;
mod transactions;
