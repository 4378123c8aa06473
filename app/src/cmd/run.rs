//! `acoss run <id>...`: compute analyses and write their files atomically.

use crate::catalog::{self, Entry, Product};
use crate::cli::RunArgs;
use crate::context::Ctx;
use crate::error::bad_input;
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

/// Prepares the files of a product in memory.
pub fn outputs(dir: &Path, product: &Product) -> anyhow::Result<Outputs> {
    match product {
        Product::Figure(f) => {
            let meta = acoss_viz::Meta {
                id: &f.id,
                title: &f.title,
                about_md: &f.about_md,
            };
            Ok(acoss_viz::figure_outputs(dir, &meta, &f.figure, &f.json)?)
        }
        Product::Table(t) => {
            let mut o = Outputs::new();
            o.add(dir.join(format!("{}.md", t.id)), t.markdown().into_bytes());
            o.add(dir.join(format!("{}.csv", t.id)), t.csv().into_bytes());
            o.add(
                dir.join(format!("{}.json", t.id)),
                acoss_viz::json_bytes(&t.id, &t.json)?,
            );
            o.set_manifest(dir.join(format!("{}.json", t.id)));
            Ok(o)
        }
    }
}

/// Computes one entry and writes its files; returns the paths written.
pub fn run_entry(entry: &Entry, ctx: &Ctx, dir: &Path) -> anyhow::Result<Vec<PathBuf>> {
    let product = entry.run(ctx)?;
    let out = outputs(dir, &product)?;
    out.commit().map_err(crate::error::output_error)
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
        for p in run_entry(e, &ctx, &args.out)? {
            writeln!(out, "{}", p.display())?;
        }
    }
    Ok(())
}
