//! ACOSS-16 Table 3-2 (hardware requirements) recomputed from the Section 3 equations.

use super::{Entry, Item, Kind, Preset, Product, Status, Table, json_header};
use crate::context::Ctx;
use acoss_analyses::printed::PrintedTable;
use acoss_analyses::section3::{SizingInputs, table_3_2};
use anyhow::Context as _;
use serde_json::{Value, json};

/// The catalogue entry.
pub fn entries() -> Vec<Entry> {
    vec![Entry {
        id: "table-3-2",
        reproduces: "ACOSS-16 Table 3-2 and eqs. 2-3, 3-24..3-33",
        kind: Kind::Table,
        status: Status::Reproduced,
        note: "every printed number recomputed; W2 OCR-resolved (4e-4 -> 4e-2), R1 and omega_s rounded by the report",
        preset: Preset::Table32,
    }]
}

fn fmt(x: f64) -> String {
    if x != 0.0 && (x.abs() < 1e-3 || x.abs() >= 1e5) {
        format!("{x:.4e}")
    } else {
        format!("{}", (x * 1e6).round() / 1e6)
    }
}

/// Computes the table.
pub fn run(_e: &Item<'_>, _ctx: &Ctx) -> anyhow::Result<Product> {
    let printed = PrintedTable::from_toml_str(acoss_assets::TABLE_3_2_PRINTED.text)
        .map_err(|e| anyhow::anyhow!(e))
        .with_context(|| format!("parsing {}", acoss_assets::TABLE_3_2_PRINTED.path))?;
    let inputs = SizingInputs::default();
    let rows = table_3_2(&inputs, &printed).map_err(|e| anyhow::anyhow!(e))?;
    let header = [
        "id",
        "symbol",
        "equation",
        "unit",
        "printed",
        "acoss",
        "acoss_rounded",
        "rel_dev",
        "agrees",
        "criterion",
        "computation",
    ];
    let table_rows: Vec<Vec<String>> = rows
        .iter()
        .map(|r| {
            vec![
                r.id.clone(),
                r.symbol.clone(),
                r.equation.clone(),
                r.unit.clone(),
                fmt(r.comparison.printed),
                fmt(r.comparison.computed),
                fmt(r.comparison.computed_rounded),
                format!("{:+.4}", r.comparison.rel_dev),
                if r.comparison.agrees { "yes".into() } else { "NO".into() },
                r.comparison.criterion.clone(),
                r.computation.clone(),
            ]
        })
        .collect();
    let mut notes = String::from("Notes (OCR resolutions and the report's own rounding):\n\n");
    for r in &rows {
        if let Some(o) = &r.ocr {
            notes.push_str(&format!("- `{}` ({}): {}\n", r.id, r.symbol, o));
        }
        if let Some(t) = &r.tol_reason {
            notes.push_str(&format!("- `{}` ({}): {}\n", r.id, r.symbol, t));
        }
    }
    let n_agree = rows.iter().filter(|r| r.comparison.agrees).count();
    let mut j = json_header(
        "table-3-2",
        "ACOSS-16 Table 3-2",
        "Hardware requirements for identification and control of vibration",
    );
    j.insert("inputs".into(), serde_json::to_value(inputs)?);
    j.insert(
        "headline".into(),
        json!({"rows": rows.len(), "agree_with_printed": n_agree}),
    );
    j.insert("comparison".into(), serde_json::to_value(&rows)?);
    Ok(Product::Table(Table {
        id: "table-3-2".into(),
        title: "Table 3-2 — hardware requirements (printed vs acoss)".into(),
        header: header.iter().map(|s| s.to_string()).collect(),
        rows: table_rows,
        notes_md: notes,
        json: Value::Object(j),
    }))
}
