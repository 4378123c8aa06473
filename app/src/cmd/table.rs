//! `acoss table <id>`: print a table as Markdown or CSV.

use crate::catalog::{Kind, Product};
use crate::cli::{TableArgs, TableFormat};
use crate::cmd::run::runnable;
use crate::context::Ctx;
use crate::error::bad_input;

/// Runs `acoss table`.
pub fn run(args: TableArgs, out: &mut dyn std::io::Write) -> anyhow::Result<()> {
    let e = runnable(&args.id)?;
    if e.kind != Kind::Table {
        return bad_input(format!(
            "`{}` is a figure, not a table (use `acoss run {}`)",
            e.id, e.id
        ));
    }
    e.check_options(&args.options)?;
    let ctx = Ctx::new(args.options)?;
    match e.run(&ctx)? {
        Product::Table(t) => {
            match args.format {
                TableFormat::Md => write!(out, "{}", t.markdown())?,
                TableFormat::Csv => write!(out, "{}", t.csv())?,
            }
            Ok(())
        }
        Product::Figure(..) => {
            anyhow::bail!("`{}` produced a figure", e.id)
        }
    }
}
