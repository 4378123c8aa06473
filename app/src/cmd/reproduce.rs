//! `acoss reproduce`: every runnable id into one directory, with a progress bar.

use crate::catalog::{Kind, entries};
use crate::cli::ReproduceArgs;
use crate::cmd::run::run_entry;
use crate::context::{AnalysisOptions, Ctx};
use acoss_viz::index::{IndexEntry, index_html};
use indicatif::{ProgressBar, ProgressStyle};

/// Runs `acoss reproduce`.
pub fn run(args: ReproduceArgs, out: &mut dyn std::io::Write) -> anyhow::Result<()> {
    let mut ctx = Ctx::new(AnalysisOptions::default())?;
    ctx.show_progress = false;
    let todo: Vec<_> = entries()
        .into_iter()
        .filter(|e| e.runnable())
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
    write_index(&args.out, args.only.as_deref())?;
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

/// Writes `index.html`: every catalogue item (runnable or not) with the files present.
pub fn write_index(dir: &std::path::Path, only: Option<&str>) -> anyhow::Result<()> {
    let items: Vec<IndexEntry> = entries()
        .into_iter()
        .filter(|e| only.is_none_or(|p| e.id.starts_with(p)))
        .map(|e| {
            let exts: &[&str] = match e.kind {
                Kind::Figure => &["png", "rrd", "csv", "json"],
                Kind::Table => &["md", "csv", "json"],
            };
            let files: Vec<String> = exts
                .iter()
                .map(|x| format!("{}.{x}", e.id))
                .filter(|f| dir.join(f).exists())
                .collect();
            let record = std::fs::read_to_string(dir.join(format!("{}.json", e.id)))
                .ok()
                .and_then(|t| serde_json::from_str(&t).ok());
            IndexEntry {
                id: e.id.to_string(),
                kind: e.kind.as_str().to_string(),
                reproduces: e.reproduces.to_string(),
                status: e.status.as_str().to_string(),
                note: e.note.to_string(),
                command: match (e.runnable(), e.kind) {
                    (false, _) => String::new(),
                    (true, Kind::Figure) => format!("acoss run {}", e.id),
                    (true, Kind::Table) => format!("acoss table {}", e.id),
                },
                files,
                record,
            }
        })
        .collect();
    let html = index_html("acoss recordings", &items);
    acoss_viz::write_atomic(&dir.join("index.html"), html.as_bytes()).map_err(crate::error::output_error)
}
