//! # acoss
//!
//! The command-line workbench: runs named analyses and writes reviewable recordings.
//! `acoss list` shows every figure and table id, `acoss run <id>` writes
//! `<id>.rrd`, `.png`, `.csv` and `.json`, `acoss reproduce` writes all of them,
//! `acoss table <id>` prints a table, `acoss model show FILE` describes a model.
#![forbid(unsafe_code)]

pub mod catalog;
pub mod cli;
pub mod cmd;
pub mod context;
pub mod error;
pub mod ranges;
pub mod timing;

use clap::Parser;
use std::ffi::OsString;
use std::io::{IsTerminal, Write};

/// Runs the process's command line and returns its exit code.
pub fn main_with_exit_code() -> i32 {
    // A panic is reported as one line by `run_args`; the default hook's message and
    // backtrace only with RUST_BACKTRACE set. (Only the binary: tests keep the default hook
    // so that a failing assertion shows.)
    if std::env::var_os("RUST_BACKTRACE").is_none() {
        std::panic::set_hook(Box::new(|_| {}));
    }
    run_args(
        std::env::args_os(),
        &mut std::io::stdout().lock(),
        &mut std::io::stderr(),
    )
}

/// Parses `args` (including the program name), runs the command with its normal output
/// on `out` and error messages on `err`, and returns the exit code: 0 success, 2 bad
/// input (or usage error), 1 internal failure. Never panics: a panic inside a command is
/// reported as an internal failure.
pub fn run_args<I, T>(args: I, out: &mut dyn Write, err: &mut dyn Write) -> i32
where
    I: IntoIterator<Item = T>,
    T: Into<OsString> + Clone,
{
    let cli = match cli::Cli::try_parse_from(args) {
        Ok(c) => c,
        Err(e) => {
            // Help and version go to `out` with exit 0; usage errors to `err` with exit 2.
            let code = e.exit_code();
            // Colours only on a terminal and without NO_COLOR (https://no-color.org).
            let to_out = code == 0;
            let tty = if to_out {
                std::io::stdout().is_terminal()
            } else {
                std::io::stderr().is_terminal()
            };
            let colour = tty && std::env::var_os("NO_COLOR").is_none_or(|v| v.is_empty());
            let mut text = if colour {
                e.render().ansi().to_string()
            } else {
                e.render().to_string()
            };
            // A value out of its range is one line (option, value, range); other usage
            // errors keep clap's possible values, usage and hints.
            if e.kind() == clap::error::ErrorKind::ValueValidation
                && let Some(first) = text.lines().next()
            {
                text = format!("{first}\n");
            }
            let _ = if code == 0 {
                write!(out, "{text}")
            } else {
                write!(err, "{text}")
            };
            return code;
        }
    };
    let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| run(cli, out)));
    match result {
        Ok(Ok(())) => 0,
        Ok(Err(e)) if error::is_broken_pipe(&e) => 0,
        Ok(Err(e)) => {
            let _ = writeln!(err, "error: {e:#}");
            error::exit_code(&e)
        }
        Err(_) => {
            let _ = writeln!(
                err,
                "error: internal failure (a bug in acoss); please report the command that caused it"
            );
            1
        }
    }
}

/// Runs a parsed command, writing its normal output to `out`.
pub fn run(cli: cli::Cli, out: &mut dyn Write) -> anyhow::Result<()> {
    match cli.command {
        cli::Command::List(a) => cmd::list::run(a, out),
        cli::Command::Run(a) => cmd::run::run(a, out),
        cli::Command::Reproduce(a) => cmd::reproduce::run(a, out),
        cli::Command::Table(a) => cmd::table::run(a, out),
        cli::Command::Model(a) => cmd::model::run(a, out),
        cli::Command::Sigma(a) => cmd::verbs::sigma(a, out),
        cli::Command::Bode(a) => cmd::verbs::bode(a, out),
        cli::Command::Pzmap(a) => cmd::verbs::pzmap(a, out),
        cli::Command::Nyquist(a) => cmd::verbs::nyquist(a, out),
        cli::Command::Lqg(a) => cmd::verbs::lqg(a, out),
        cli::Command::Identifiability(a) => cmd::verbs::identifiability(a, out),
        cli::Command::Likelihood(a) => cmd::verbs::likelihood(a, out),
        cli::Command::Era(a) => cmd::verbs::era(a, out),
        cli::Command::Modes(a) => cmd::verbs::modes(a, out),
        cli::Command::Ocm(a) => cmd::ocm::run(a, out),
        cli::Command::Simulate(a) => cmd::records::simulate(a, out),
        cli::Command::Identify(a) => cmd::records::identify(a, out),
        cli::Command::Inspect(a) => cmd::files::inspect(a, out),
        cli::Command::Verify(a) => cmd::files::verify(&a.dir, out),
    }
}
