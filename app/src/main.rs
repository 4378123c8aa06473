//! The `acoss` binary: `main → run() → Result`, exit codes 0 / 1 / 2.
#![forbid(unsafe_code)]

/// mimalloc: faer's aligned temporaries are cheap there (see the workspace manifest).
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn main() {
    std::process::exit(acoss::main_with_exit_code());
}
