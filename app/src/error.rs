//! Exit-code classification.
//!
//! * 0 — success;
//! * 2 — bad input: a malformed or invalid model file, an unknown id, an option value out
//!   of range. The message names the file, field and value.
//! * 1 — internal failure (I/O, a numerical method that did not converge, a bug).

use std::fmt;

/// An error caused by the user's input; the CLI exits with code 2.
#[derive(Debug)]
pub struct BadInput(pub String);

impl fmt::Display for BadInput {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for BadInput {}

/// Shorthand for returning a [`BadInput`] error.
pub fn bad_input<T>(msg: impl Into<String>) -> anyhow::Result<T> {
    Err(anyhow::Error::new(BadInput(msg.into())))
}

/// Exit code for an error.
pub fn exit_code(e: &anyhow::Error) -> i32 {
    if e.chain().any(|c| c.downcast_ref::<BadInput>().is_some()) {
        2
    } else {
        1
    }
}

/// Whether the error is a closed output pipe (`acoss list | head`): not a failure.
pub fn is_broken_pipe(e: &anyhow::Error) -> bool {
    e.chain().any(|c| {
        c.downcast_ref::<std::io::Error>()
            .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe)
    })
}

/// The message for an out-of-range setting a library reports by its field name: the
/// command-line flag it came from (`t_id_s` → `--t-id`), the value as the flag reads it
/// (a sample time as `--sample-rate` in Hz) and the library's reason.
pub fn option_message(field: &str, value: &str, reason: &str) -> String {
    let flag = match field {
        "t_id_s" => "--t-id",
        "u0" => "--u0",
        "r0" => "--r0",
        "w0" => "--w0",
        "w0_filter" => "--w0-filter",
        "bandwidth_rad_per_s" => "--bandwidth",
        "q" => "--q",
        "rom_cutoff_rad_per_s" => "--rom-cutoff",
        "rom_tol" => "--rom-tol",
        "discretization" => "--discretization",
        "output" => "--output",
        "model" => "--model",
        "sample_time_s" => {
            let hz = value
                .parse::<f64>()
                .ok()
                .filter(|t| *t != 0.0)
                .map(|t| acoss_analyses::fmt::short(1.0 / t, 4));
            return match hz {
                Some(hz) => format!("option --sample-rate = {hz} Hz (sample time {value} s): {reason}"),
                None => format!("option --sample-rate (sample time {value} s): {reason}"),
            };
        }
        other => return format!("{other} = {value}: {reason}"),
    };
    format!("option {flag} = {value}: {reason}")
}

/// An output set that could not be written: the path and the reason, exit 2 (the output
/// place is the user's choice: an unwritable, missing or file-typed `--out`).
pub fn output_error(e: acoss_viz::CommitError) -> anyhow::Error {
    anyhow::Error::new(BadInput(e.to_string()))
}
