//! CSV of the data a figure plots: first column the x axis (unit in the header), one
//! column per named curve. Numbers use Rust's shortest round-trip formatting, so the file
//! is deterministic and loses nothing; gaps (NaN) are empty cells.

use crate::figure::Figure;
use std::fmt::Write;

/// Quotes a CSV field if needed (RFC 4180).
pub fn field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// Formats a number for CSV (empty for NaN).
pub fn num(x: f64) -> String {
    if x.is_nan() { String::new() } else { format!("{x}") }
}

/// The CSV text of a figure.
pub fn figure_csv(fig: &Figure) -> String {
    let mut out = String::new();
    let mut header = vec![field(&fig.x_axis.csv_name)];
    for p in &fig.panels {
        for s in &p.series {
            header.push(field(&s.csv_name));
        }
    }
    out.push_str(&header.join(","));
    out.push('\n');
    for (i, x) in fig.x.iter().enumerate() {
        let mut row = vec![num(*x)];
        for p in &fig.panels {
            for s in &p.series {
                row.push(num(s.y[i]));
            }
        }
        let _ = writeln!(out, "{}", row.join(","));
    }
    out
}

/// A table as CSV: header then rows, every field quoted as needed.
pub fn table_csv(header: &[&str], rows: &[Vec<String>]) -> String {
    let mut out = String::new();
    out.push_str(&header.iter().map(|h| field(h)).collect::<Vec<_>>().join(","));
    out.push('\n');
    for r in rows {
        out.push_str(&r.iter().map(|f| field(f)).collect::<Vec<_>>().join(","));
        out.push('\n');
    }
    out
}

/// A table as GitHub-flavoured Markdown.
pub fn table_markdown(title: &str, header: &[&str], rows: &[Vec<String>]) -> String {
    let mut out = String::new();
    if !title.is_empty() {
        let _ = writeln!(out, "### {title}\n");
    }
    let _ = writeln!(out, "| {} |", header.join(" | "));
    let _ = writeln!(
        out,
        "|{}|",
        header.iter().map(|_| " --- ").collect::<Vec<_>>().join("|")
    );
    for r in rows {
        let cells: Vec<String> = r.iter().map(|c| c.replace('|', "\\|")).collect();
        let _ = writeln!(out, "| {} |", cells.join(" | "));
    }
    out
}
