//! The text panel of a recording: the study's prose, then its headline results and the
//! comparison with the printed values as Markdown tables (never raw JSON).

use crate::build::Meta;
use crate::text::short;
use serde_json::Value;
use std::fmt::Write;

/// A JSON value as one Markdown table cell.
pub fn cell(v: &Value) -> String {
    let s = match v {
        Value::Null => "—".to_string(),
        Value::Bool(b) => if *b { "yes" } else { "no" }.to_string(),
        Value::Number(n) => match n.as_i64() {
            Some(i) => i.to_string(),
            None => short(n.as_f64().unwrap_or(f64::NAN), 5),
        },
        Value::String(s) => s.clone(),
        Value::Array(a) if a.iter().all(|x| !x.is_object() && !x.is_array()) => {
            let items: Vec<String> = a.iter().take(12).map(cell).collect();
            let more = if a.len() > 12 {
                format!(", … ({} in all)", a.len())
            } else {
                String::new()
            };
            format!("{}{more}", items.join(", "))
        }
        Value::Array(a) => format!("{} entries (see the JSON record)", a.len()),
        Value::Object(o) => o
            .iter()
            .map(|(k, x)| format!("{}: {}", words(k), cell(x)))
            .collect::<Vec<_>>()
            .join("; "),
    };
    s.replace('|', "\\|").replace('\n', " ")
}

/// A snake_case key as words: `max_sigma_l_below_bandwidth` → `max sigma l below bandwidth`.
pub fn words(k: &str) -> String {
    k.replace('_', " ")
}

/// An object as a two-column table, nested objects flattened one level (`a · b`).
fn object_table(o: &serde_json::Map<String, Value>) -> String {
    let mut s = String::from("| quantity | value |\n| --- | --- |\n");
    for (k, v) in o {
        match v {
            Value::Object(inner) if inner.len() <= 12 && inner.values().all(|x| !x.is_object()) => {
                for (k2, v2) in inner {
                    let _ = writeln!(s, "| {} · {} | {} |", words(k), words(k2), cell(v2));
                }
            }
            _ => {
                let _ = writeln!(s, "| {} | {} |", words(k), cell(v));
            }
        }
    }
    s
}

/// An array of objects as a table when it has few columns, else as a list.
fn array_table(a: &[Value]) -> String {
    let mut keys: Vec<String> = Vec::new();
    for v in a {
        if let Value::Object(o) = v {
            for k in o.keys() {
                if !keys.contains(k) {
                    keys.push(k.clone());
                }
            }
        }
    }
    let mut s = String::new();
    // Many fields: the scalar ones that identify a row first (`mode`, `parameter`, …), at
    // most four; the rest is in the JSON.
    let inline = |x: &Value| match x {
        Value::Object(_) => false,
        Value::Array(v) => v.len() <= 6 && v.iter().all(|y| !y.is_array() && !y.is_object()),
        _ => true,
    };
    let scalar = |k: &String| a.iter().all(|v| v.get(k).is_none_or(inline));
    let mut shown: Vec<String> = keys.iter().filter(|k| scalar(k)).cloned().collect();
    let rank = |k: &str| match k {
        "mode" | "parameter" | "id" | "q" => 0,
        "report" => 1,
        k if k.starts_with("printed") => 2,
        k if k.starts_with("acoss") => 3,
        _ => 4,
    };
    shown.sort_by_key(|k| rank(k));
    let trimmed = shown.len() > 4 || shown.len() < keys.len();
    shown.truncate(4);
    let keys = shown;
    // A table only when it is narrow: few columns and no long text cell.
    let long_cell = a.iter().any(|v| {
        v.as_object().is_some_and(|o| {
            keys.iter()
                .any(|k| o.get(k).is_some_and(|x| cell(x).chars().count() > 40))
        })
    });
    if trimmed && !keys.is_empty() {
        let _ = writeln!(
            s,
            "({} entries; the first {} fields shown, all of them in the JSON.)\n",
            a.len(),
            keys.len()
        );
    }
    if !keys.is_empty() && !long_cell && a.iter().all(|v| v.is_object()) {
        let _ = writeln!(
            s,
            "| {} |",
            keys.iter().map(|k| words(k)).collect::<Vec<_>>().join(" | ")
        );
        let _ = writeln!(s, "|{}|", keys.iter().map(|_| " --- ").collect::<Vec<_>>().join("|"));
        for v in a {
            let row: Vec<String> = keys.iter().map(|k| cell(v.get(k).unwrap_or(&Value::Null))).collect();
            let _ = writeln!(s, "| {} |", row.join(" | "));
        }
    } else {
        for v in a.iter().take(12) {
            match v {
                Value::Object(o) => {
                    let parts: Vec<String> = o
                        .iter()
                        .filter(|(k, _)| keys.contains(k))
                        .map(|(k, x)| format!("**{}**: {}", words(k), cell(x)))
                        .collect();
                    let _ = writeln!(s, "- {}", parts.join("; "));
                }
                other => {
                    let _ = writeln!(s, "- {}", cell(other));
                }
            }
        }
    }
    s
}

fn section(title: &str, v: &Value) -> String {
    let body = match v {
        Value::Null => return String::new(),
        Value::Object(o) if o.is_empty() => return String::new(),
        Value::Array(a) if a.is_empty() => return String::new(),
        Value::Object(o) => object_table(o),
        Value::Array(a) => array_table(a),
        other => format!("{}\n", cell(other)),
    };
    format!("\n### {title}\n\n{body}")
}

/// The whole text panel.
pub fn about(meta: &Meta, record: &Value) -> String {
    let mut s = String::new();
    if !meta.about_md.trim_start().starts_with('#') {
        let _ = writeln!(s, "## {}\n", meta.title);
    }
    s.push_str(meta.about_md.trim_end());
    s.push('\n');
    s.push_str(&section("Results", record.get("headline").unwrap_or(&Value::Null)));
    s.push_str(&section(
        "Compared with the source document",
        record.get("comparison").unwrap_or(&Value::Null),
    ));
    let _ = write!(
        s,
        "\n### Data\n\nThe **Data** tab holds the plotted table (the same as `{id}.csv`); hover a curve, point or heat-map cell for its value in real units. Inputs and every number: `{id}.json`.\n",
        id = meta.id
    );
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn json_becomes_tables_not_raw_text() {
        let rec = json!({"headline": {"gap_db": 13.72, "ok": true, "band": [0.1, 30.0]},
                         "comparison": [{"report": "stable", "acoss": "stable"}]});
        let md = about(
            &Meta {
                id: "x",
                title: "X",
                about_md: "What it is.",
            },
            &rec,
        );
        assert!(md.contains("| gap db | 13.72 |"), "{md}");
        assert!(md.contains("| ok | yes |"));
        assert!(md.contains("| report | acoss |"), "{md}");
        assert!(!md.contains('{'), "{md}");
    }
}
