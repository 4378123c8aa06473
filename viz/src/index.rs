//! `index.html` of a directory of recordings: every item with its thumbnail, source item,
//! status, headline numbers, worst deviation from the printed values, links to its files
//! and the command that regenerates it. Plain static HTML with inline CSS: no scripts, no
//! network, readable from the file system without a server.

use crate::about::{cell, words};
use serde_json::Value;
use std::fmt::Write;

/// One item of the index.
#[derive(Debug, Clone)]
pub struct IndexEntry {
    /// Id (file stem).
    pub id: String,
    /// `figure` or `table`.
    pub kind: String,
    /// The source item.
    pub reproduces: String,
    /// reproduced / approximated / not possible.
    pub status: String,
    /// What differs or why it is not possible.
    pub note: String,
    /// The command that regenerates it (empty when not possible).
    pub command: String,
    /// Files of the item that exist in the directory (names only).
    pub files: Vec<String>,
    /// The JSON record, when written.
    pub record: Option<Value>,
    /// Wall-clock and CPU time of the analysis (s), from its record.
    pub time_s: Option<(f64, Option<f64>)>,
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// Up to `n` scalar entries of `record.headline`, as `(name, value)`.
pub fn headline(record: &Value, n: usize) -> Vec<(String, String)> {
    let mut v = Vec::new();
    if let Some(Value::Object(o)) = record.get("headline") {
        for (k, x) in o {
            if v.len() >= n {
                break;
            }
            match x {
                Value::Number(_) | Value::Bool(_) | Value::String(_) => v.push((words(k), cell(x))),
                Value::Array(a) if a.len() <= 4 && a.iter().all(|y| y.is_number()) => v.push((words(k), cell(x))),
                _ => {}
            }
        }
    }
    v
}

/// The largest |deviation| anywhere in the record: every number under a key that names a
/// deviation (`rel_dev`, `max_rel_dev`, `deviation`, `…_dev_pct`), with its path.
pub fn worst_deviation(record: &Value) -> Option<(f64, String)> {
    fn walk(v: &Value, path: &str, best: &mut Option<(f64, String)>) {
        match v {
            Value::Object(o) => {
                for (k, x) in o {
                    let p = if path.is_empty() {
                        k.clone()
                    } else {
                        format!("{path}.{k}")
                    };
                    let named = k.contains("dev") && !k.contains("device");
                    if named
                        && let Some(f) = x.as_f64()
                        && f.is_finite()
                        && best.as_ref().is_none_or(|b| f.abs() > b.0)
                    {
                        *best = Some((f.abs(), p.clone()));
                    }
                    walk(x, &p, best);
                }
            }
            Value::Array(a) => {
                for (i, x) in a.iter().enumerate() {
                    walk(x, &format!("{path}[{i}]"), best);
                }
            }
            _ => {}
        }
    }
    let mut best = None;
    walk(record.get("comparison").unwrap_or(record), "", &mut best);
    best
}

/// The HTML page.
pub fn index_html(title: &str, entries: &[IndexEntry]) -> String {
    let mut s = String::new();
    let _ = write!(
        s,
        r#"<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>{t}</title>
<style>
body {{ font-family: sans-serif; margin: 1.5em; color: #222; background: #fafafa; }}
h1 {{ font-size: 1.4em; }}
.grid {{ display: grid; grid-template-columns: repeat(auto-fill, minmax(360px, 1fr)); gap: 14px; }}
.card {{ background: #fff; border: 1px solid #ddd; border-radius: 6px; padding: 10px; }}
.card img {{ width: 100%; height: 210px; object-fit: contain; background: #fff; border: 1px solid #eee; }}
.id {{ font-weight: bold; font-family: monospace; font-size: 1.05em; }}
.status {{ display: inline-block; padding: 1px 6px; border-radius: 3px; font-size: 0.8em; margin-left: 6px; }}
.reproduced {{ background: #d7f0d7; }} .approximated {{ background: #fbeccb; }} .notpossible {{ background: #eee; color: #777; }}
.src {{ color: #555; font-size: 0.9em; margin: 3px 0; }}
table {{ font-size: 0.82em; border-collapse: collapse; margin: 4px 0; }}
td {{ padding: 1px 6px 1px 0; vertical-align: top; }}
code {{ font-size: 0.82em; background: #f3f3f3; padding: 1px 3px; }}
.links a {{ margin-right: 8px; font-size: 0.9em; }}
.note {{ font-size: 0.82em; color: #666; }}
</style></head><body>
<h1>{t}</h1>
<p>{n} items. Open a recording with <code>rerun FILE.rrd</code> (rerun-sdk 0.36.3); every figure's data is also in its CSV and JSON.</p>
<div class="grid">
"#,
        t = esc(title),
        n = entries.len()
    );
    for e in entries {
        let status_class = e.status.replace(' ', "");
        let _ = write!(
            s,
            "<div class=\"card\" id=\"{id}\"><div><span class=\"id\">{id}</span><span class=\"status {sc}\">{st}</span> <span class=\"note\">{kind}</span></div>\n<div class=\"src\">{src}</div>\n",
            id = esc(&e.id),
            sc = esc(&status_class),
            st = esc(&e.status),
            kind = esc(&e.kind),
            src = esc(&e.reproduces)
        );
        let png = format!("{}.png", e.id);
        if e.files.contains(&png) {
            let _ = writeln!(
                s,
                "<a href=\"{p}\"><img src=\"{p}\" alt=\"{id}\" loading=\"eager\"></a>",
                p = esc(&png),
                id = esc(&e.id)
            );
        }
        if let Some((wall, cpu)) = e.time_s {
            let cpu = cpu.map_or(String::new(), |c| format!(", CPU {}", crate::text::short(c, 3)));
            let _ = writeln!(
                s,
                "<div class=\"note\">analysis {} s{cpu} s</div>",
                esc(&crate::text::short(wall, 3))
            );
        }
        if let Some(r) = &e.record {
            let h = headline(r, 5);
            if !h.is_empty() {
                s.push_str("<table>");
                for (k, v) in h {
                    let _ = write!(s, "<tr><td>{}</td><td>{}</td></tr>", esc(&k), esc(&v));
                }
                s.push_str("</table>\n");
            }
            if let Some((d, p)) = worst_deviation(r) {
                let _ = writeln!(
                    s,
                    "<div class=\"note\">worst deviation from the printed values: {} (<code>{}</code>)</div>",
                    esc(&crate::text::short(d, 3)),
                    esc(&p)
                );
            }
        }
        if !e.note.is_empty() {
            let _ = writeln!(s, "<div class=\"note\">{}</div>", esc(&e.note));
        }
        if !e.files.is_empty() {
            s.push_str("<div class=\"links\">");
            for f in &e.files {
                let _ = write!(s, "<a href=\"{f}\">{f}</a>", f = esc(f));
            }
            s.push_str("</div>\n");
        }
        if !e.command.is_empty() {
            let _ = writeln!(s, "<div><code>{}</code></div>", esc(&e.command));
        }
        s.push_str("</div>\n");
    }
    s.push_str("</div>\n</body></html>\n");
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn worst_deviation_finds_the_largest() {
        let r = json!({"comparison": [{"rel_dev": 0.01}, {"rel_dev": -0.2}, {"x": 9.0}]});
        let (d, p) = worst_deviation(&r).unwrap();
        assert!((d - 0.2).abs() < 1e-12);
        assert!(p.contains("[1]"));
    }

    #[test]
    fn html_escapes_and_links() {
        let e = IndexEntry {
            id: "fig-1".into(),
            kind: "figure".into(),
            reproduces: "A <b>".into(),
            status: "reproduced".into(),
            note: String::new(),
            command: "acoss run fig-1".into(),
            files: vec!["fig-1.png".into(), "fig-1.rrd".into()],
            record: None,
            time_s: Some((12.34, Some(24.5))),
        };
        let h = index_html("t", &[e]);
        assert!(h.contains("analysis 12.3 s, CPU 24.5 s"), "{h}");
        assert!(h.contains("A &lt;b&gt;"));
        assert!(h.contains("<img src=\"fig-1.png\""));
        assert!(h.contains("href=\"fig-1.rrd\""));
    }
}
