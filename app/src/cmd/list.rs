//! `acoss list`: every id, the source item it reproduces, its status.

use crate::catalog::{Kind, entries};
use crate::cli::{ListArgs, ListFormat};

/// Runs `acoss list`.
pub fn run(args: ListArgs, out: &mut dyn std::io::Write) -> anyhow::Result<()> {
    let es = entries();
    match args.format {
        ListFormat::Text => {
            let w = es.iter().map(|e| e.id.len()).max().unwrap_or(2);
            let r = es.iter().map(|e| e.reproduces.len()).max().unwrap_or(2);
            for e in &es {
                writeln!(
                    out,
                    "{:<w$}  {:<6}  {:<r$}  {:<12}  {}",
                    e.id,
                    kind(e.kind),
                    e.reproduces,
                    e.status.as_str(),
                    e.note
                )?;
            }
        }
        ListFormat::Md => {
            writeln!(out, "| source item | id | command | status | notes |")?;
            writeln!(out, "| --- | --- | --- | --- | --- |")?;
            for e in &es {
                let cmd = match (e.runnable(), e.kind) {
                    (false, _) => "—".to_string(),
                    (true, Kind::Figure) => format!("`acoss run {}`", e.id),
                    (true, Kind::Table) => format!("`acoss table {}`", e.id),
                };
                writeln!(
                    out,
                    "| {} | `{}` | {} | {} | {} |",
                    e.reproduces,
                    e.id,
                    cmd,
                    e.status.as_str(),
                    e.note
                )?;
            }
        }
    }
    Ok(())
}

fn kind(k: Kind) -> &'static str {
    match k {
        Kind::Figure => "figure",
        Kind::Table => "table",
    }
}
