//! The `acoss` binary: `main → run() → Result`, exit codes 0 / 1 / 2.
#![forbid(unsafe_code)]

fn main() {
    std::process::exit(acoss::main_with_exit_code());
}
