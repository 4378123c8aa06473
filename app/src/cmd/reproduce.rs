//! `acoss reproduce`: every runnable id into one directory, with a progress bar.

use crate::catalog::entries;
use crate::cli::ReproduceArgs;
use crate::cmd::run::run_entry;
use crate::context::{AnalysisOptions, Ctx};
use indicatif::{ProgressBar, ProgressStyle};

/// Runs `acoss reproduce`.
pub fn run(args: ReproduceArgs, out: &mut dyn std::io::Write) -> anyhow::Result<()> {
    let mut ctx = Ctx::new(AnalysisOptions::default())?;
    ctx.show_progress = false;
    let todo: Vec<_> = entries()
        .into_iter()
        .filter(|e| e.run.is_some())
        .filter(|e| args.only.as_deref().is_none_or(|p| e.id.starts_with(p)))
        .collect();
    let bar = ProgressBar::new(todo.len() as u64);
    bar.set_style(
        ProgressStyle::with_template("{elapsed_precise} [{bar:40}] {pos}/{len} {msg}")
            .expect("valid template")
            .progress_chars("=> "),
    );
    let mut failures = Vec::new();
    let mut written = 0usize;
    for e in &todo {
        bar.set_message(e.id.to_string());
        match run_entry(e, &ctx, &args.out) {
            Ok(paths) => written += paths.len(),
            Err(err) => failures.push(format!("{}: {err:#}", e.id)),
        }
        bar.inc(1);
    }
    bar.finish_and_clear();
    writeln!(
        out,
        "{} analyses, {written} files in {}",
        todo.len(),
        args.out.display()
    )?;
    if failures.is_empty() {
        Ok(())
    } else {
        anyhow::bail!(
            "{} of {} analyses failed:\n  {}",
            failures.len(),
            todo.len(),
            failures.join("\n  ")
        )
    }
}
