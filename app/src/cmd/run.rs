//! `acoss run <id>...`: compute analyses and write their files atomically.

use crate::catalog::{self, Entry, Product};
use crate::cli::RunArgs;
use crate::context::Ctx;
use crate::error::bad_input;
use crate::timing::{Stopwatch, Timing};
use acoss_viz::Outputs;
use std::path::{Path, PathBuf};

/// Looks up a runnable entry or explains why the id cannot run (exit 2).
pub fn runnable(id: &str) -> anyhow::Result<Entry> {
    match catalog::find(id) {
        None => bad_input(format!("unknown id `{id}` (see `acoss list`)")),
        Some(e) if !e.runnable() => bad_input(format!("`{id}` ({}) is not possible: {}", e.reproduces, e.note)),
        Some(e) => Ok(e),
    }
}

/// The record with the analysis's `timing` member.
fn timed(json: &serde_json::Value, timing: &Timing) -> anyhow::Result<serde_json::Value> {
    let mut j = json.clone();
    if let serde_json::Value::Object(o) = &mut j {
        o.insert("timing".into(), serde_json::to_value(timing)?);
    }
    Ok(j)
}

/// Prepares the files of a product in memory; its JSON records `timing`, the time the
/// analysis took.
pub fn outputs(dir: &Path, product: &Product, timing: &Timing) -> anyhow::Result<Outputs> {
    match product {
        Product::Figure(f) => {
            let meta = acoss_viz::Meta {
                id: &f.id,
                title: &f.title,
                about_md: &f.about_md,
            };
            Ok(acoss_viz::figure_outputs(
                dir,
                &meta,
                &f.figure,
                &timed(&f.json, timing)?,
            )?)
        }
        Product::Table(t) => {
            let mut o = Outputs::new();
            o.add(dir.join(format!("{}.md", t.id)), t.markdown().into_bytes());
            o.add(dir.join(format!("{}.csv", t.id)), t.csv().into_bytes());
            o.add(
                dir.join(format!("{}.json", t.id)),
                acoss_viz::json_bytes(&t.id, &timed(&t.json, timing)?)?,
            );
            o.set_manifest(dir.join(format!("{}.json", t.id)));
            Ok(o)
        }
    }
}

/// What [`run_entry`] wrote and how long it took.
#[derive(Debug, Clone)]
pub struct Written {
    /// The paths written.
    pub paths: Vec<PathBuf>,
    /// The analysis (recorded in its JSON).
    pub analysis: Timing,
    /// Building and writing its files (recording, PNG, CSV, JSON).
    pub files: Timing,
}

/// Computes one entry (on a thread pool of its own, as many threads as the global one,
/// so that its CPU time is its own) and writes its files.
pub fn run_entry(entry: &Entry, ctx: &Ctx, dir: &Path) -> anyhow::Result<Written> {
    let (product, analysis) = crate::timing::measured(rayon::current_num_threads(), || entry.run(ctx))?;
    let product = product?;
    let clock = Stopwatch::start();
    let out = outputs(dir, &product, &analysis)?;
    let paths = out.commit().map_err(crate::error::output_error)?;
    Ok(Written {
        paths,
        analysis,
        files: clock.read(),
    })
}

/// Runs `acoss run`.
pub fn run(args: RunArgs, out: &mut dyn std::io::Write) -> anyhow::Result<()> {
    // Validate every id before computing anything.
    let entries: Vec<Entry> = args.ids.iter().map(|id| runnable(id)).collect::<anyhow::Result<_>>()?;
    for e in &entries {
        e.check_options(&args.options)?;
    }
    let ctx = Ctx::new(args.options)?;
    for e in &entries {
        for p in run_entry(e, &ctx, &args.out)?.paths {
            writeln!(out, "{}", p.display())?;
        }
    }
    Ok(())
}
