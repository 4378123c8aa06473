//! What `acoss inspect` reports: one JSON object per dataset or matrix, in file order,
//! with the fields the peer readers (pyuff 2.5.8, pyyeti 1.4.7) give, arrays summarised
//! as `{n, sum, abs_sum, first, last}` (complex: `{n, re_sum, im_sum, abs_sum, first}` with
//! `[re, im]` pairs); and one item as a CSV table.

use super::mat::MatArray;
use super::op4::Op4Matrix;
use super::uff::{Dataset, UffFile};
use serde_json::{Map, Value, json};

/// Summary of a real array.
pub fn stats(v: &[f64]) -> Value {
    let n = v.len();
    json!({
        "n": n,
        "sum": v.iter().sum::<f64>(),
        "abs_sum": v.iter().map(|x| x.abs()).sum::<f64>(),
        "first": v.iter().take(5).collect::<Vec<_>>(),
        "last": v.iter().skip(n.saturating_sub(3)).collect::<Vec<_>>(),
    })
}

/// Summary of a complex array given as (re, im) pairs.
pub fn stats_c(v: &[(f64, f64)]) -> Value {
    json!({
        "n": v.len(),
        "re_sum": v.iter().map(|z| z.0).sum::<f64>(),
        "im_sum": v.iter().map(|z| z.1).sum::<f64>(),
        "abs_sum": v.iter().map(|z| z.0.hypot(z.1)).sum::<f64>(),
        "first": v.iter().take(5).map(|z| vec![z.0, z.1]).collect::<Vec<_>>(),
    })
}

fn ints(v: &[i64]) -> Value {
    stats(&v.iter().map(|x| *x as f64).collect::<Vec<_>>())
}

fn pairs(v: &[f64]) -> Vec<(f64, f64)> {
    v.chunks(2).map(|c| (c[0], c.get(1).copied().unwrap_or(0.0))).collect()
}

/// Component `j` of node-major values with `per` values per node.
fn component(values: &[f64], per: usize, j: usize) -> Vec<f64> {
    values.iter().skip(j).step_by(per.max(1)).copied().collect()
}

fn component_c(values: &[f64], per: usize, j: usize) -> Vec<(f64, f64)> {
    let p = pairs(values);
    p.iter().skip(j).step_by(per.max(1)).copied().collect()
}

/// The summaries of a universal file's datasets.
pub fn uff_summary(f: &UffFile) -> Vec<Value> {
    f.datasets
        .iter()
        .enumerate()
        .map(|(i, d)| {
            let mut m = Map::new();
            m.insert("index".into(), json!(i));
            m.insert("type".into(), json!(d.number()));
            match d {
                Dataset::Header151(lines) => {
                    m.insert(
                        "model_name".into(),
                        json!(lines.first().map(|s| s.trim()).unwrap_or("")),
                    );
                    m.insert("program".into(), json!(lines.get(2).map(|s| s.trim()).unwrap_or("")));
                }
                Dataset::Units164(u) => {
                    m.insert("units_code".into(), json!(u.code));
                    m.insert("units_description".into(), json!(u.description));
                    m.insert("length".into(), json!(u.length));
                    m.insert("force".into(), json!(u.force));
                    m.insert("temp".into(), json!(u.temp));
                    m.insert("temp_offset".into(), json!(u.temp_offset));
                }
                Dataset::Nodes { nodes, .. } => {
                    m.insert(
                        "node_nums".into(),
                        ints(&nodes.iter().map(|n| n.id).collect::<Vec<_>>()),
                    );
                    for (k, ax) in ["x", "y", "z"].iter().enumerate() {
                        m.insert((*ax).into(), stats(&nodes.iter().map(|n| n.xyz[k]).collect::<Vec<_>>()));
                    }
                }
                Dataset::CoordSystems { systems, .. } => {
                    m.insert("n_systems".into(), json!(systems.len()));
                    m.insert(
                        "names".into(),
                        json!(systems.iter().map(|s| s.name.clone()).collect::<Vec<_>>()),
                    );
                }
                Dataset::TraceLine {
                    trace,
                    id,
                    nodes,
                    written,
                    ..
                } => {
                    m.insert("trace_num".into(), json!(trace));
                    m.insert("id".into(), json!(id));
                    m.insert("n_nodes".into(), json!(nodes.len()));
                    // As the file writes them: the announced nodes, then the zero padding
                    // of the last line (pyuff's `nodes`).
                    let mut all = nodes.clone();
                    all.resize((*written).max(nodes.len()), 0);
                    m.insert("nodes".into(), ints(&all));
                }
                Dataset::Elements(els) => {
                    m.insert("n_elements".into(), json!(els.len()));
                    m.insert(
                        "element_nums".into(),
                        ints(&els.iter().map(|e| e.id).collect::<Vec<_>>()),
                    );
                    let mut types: Vec<i64> = els.iter().map(|e| e.fe_type).collect();
                    types.sort();
                    types.dedup();
                    m.insert("fe_types".into(), json!(types));
                }
                Dataset::Modal(d) => {
                    m.insert("id1".into(), json!(d.ids[0]));
                    m.insert("id2".into(), json!(d.ids[1]));
                    m.insert("analysis_type".into(), json!(d.analysis_type()));
                    m.insert("data_type".into(), json!(d.header[4]));
                    m.insert("n_data_per_node".into(), json!(d.per_node()));
                    m.insert("node_nums".into(), ints(&d.nodes));
                    let per = d.per_node();
                    for j in 0..per {
                        let key = format!("r{}", j + 1);
                        if d.is_complex() {
                            m.insert(key, stats_c(&component_c(&d.values, per, j)));
                        } else {
                            m.insert(key, stats(&component(&d.values, per, j)));
                        }
                    }
                    match d.analysis_type() {
                        2 => {
                            for (k, key) in ["freq", "modal_m", "modal_damp_vis", "modal_damp_his"]
                                .iter()
                                .enumerate()
                            {
                                m.insert((*key).into(), json!(d.reals.get(k).copied().unwrap_or(0.0)));
                            }
                            m.insert("mode_n".into(), json!(d.ints.get(1).copied().unwrap_or(0)));
                        }
                        3 | 7 => {
                            let e = (
                                d.reals.first().copied().unwrap_or(0.0),
                                d.reals.get(1).copied().unwrap_or(0.0),
                            );
                            m.insert("eig".into(), stats_c(&[e]));
                            m.insert("mode_n".into(), json!(d.ints.get(1).copied().unwrap_or(0)));
                        }
                        5 => {
                            m.insert("freq".into(), json!(d.reals.first().copied().unwrap_or(0.0)));
                        }
                        _ => {}
                    }
                }
                Dataset::Function(r) => {
                    m.insert("id1".into(), json!(r.ids[0]));
                    m.insert("id2".into(), json!(r.ids[1]));
                    m.insert("func_type".into(), json!(r.func_type));
                    m.insert("num_pts".into(), json!(r.num_pts));
                    m.insert("rsp_node".into(), json!(r.rsp.1));
                    m.insert("rsp_dir".into(), json!(r.rsp.2));
                    m.insert("ref_node".into(), json!(r.reference.1));
                    m.insert("ref_dir".into(), json!(r.reference.2));
                    m.insert("ord_data_type".into(), json!(r.ord_data_type));
                    m.insert("binary".into(), json!(r.binary));
                    m.insert("abscissa_min".into(), json!(r.abscissa_min));
                    m.insert("abscissa_inc".into(), json!(r.abscissa_inc));
                    m.insert("abscissa_units".into(), json!(r.axes[0].1));
                    m.insert("ordinate_units".into(), json!(r.axes[1].1));
                    m.insert("x".into(), stats(&r.x));
                    if r.is_complex() {
                        m.insert("data".into(), stats_c(&pairs(&r.data)));
                    } else {
                        m.insert("data".into(), stats(&r.data));
                    }
                }
                Dataset::Results(r) => {
                    m.insert("id1".into(), json!(r.ids[0]));
                    m.insert("id2".into(), json!(r.ids[1]));
                    m.insert("name".into(), json!(r.name));
                    m.insert("location".into(), json!(r.location));
                    m.insert("analysis_type".into(), json!(r.header[1]));
                    m.insert("data_characteristic".into(), json!(r.header[2]));
                    m.insert("n_data_per_node".into(), json!(r.per_node()));
                    m.insert("node_nums".into(), ints(&r.nodes));
                    if r.is_complex() {
                        m.insert("values".into(), stats_c(&pairs(&r.values)));
                    } else {
                        m.insert("values".into(), stats(&r.values));
                    }
                }
                Dataset::Other { lines, .. } => {
                    m.insert("lines".into(), json!(lines.len()));
                    m.insert("read".into(), json!(false));
                }
            }
            Value::Object(m)
        })
        .collect()
}

/// The summaries of OP4 matrices.
pub fn op4_summary(mats: &[Op4Matrix]) -> Vec<Value> {
    mats.iter()
        .map(|m| {
            let n = m.rows * m.cols;
            let mut o = json!({"name": m.name, "rows": m.rows, "cols": m.cols, "complex": m.is_complex(),
                               "form": m.form, "precision": if m.kind.is_single() { "single" } else { "double" },
                               "storage": m.storage, "nonzeros": m.entries.len(), "n": n});
            // First and last values in row-major order (numpy's `ravel`, the order the
            // peer readings are in; the fixture README says column-major, but rd.op4's
            // r1 shows row 1 first: 1.2331, 0, -1.4474, 0, -1.3121).
            let rm = |k: usize| m.at((k % m.cols.max(1)) * m.rows + k / m.cols.max(1));
            let first: Vec<(f64, f64)> = (0..n.min(5)).map(rm).collect();
            if m.is_complex() {
                o["re_sum"] = json!(m.entries.iter().map(|e| e.2).sum::<f64>());
                o["im_sum"] = json!(m.entries.iter().map(|e| e.3).sum::<f64>());
                o["abs_sum"] = json!(m.entries.iter().map(|e| e.2.hypot(e.3)).sum::<f64>());
                o["first"] = json!(first.iter().map(|z| vec![z.0, z.1]).collect::<Vec<_>>());
            } else {
                o["sum"] = json!(m.entries.iter().map(|e| e.2).sum::<f64>());
                o["abs_sum"] = json!(m.entries.iter().map(|e| e.2.abs()).sum::<f64>());
                o["first"] = json!(first.iter().map(|z| z.0).collect::<Vec<_>>());
                o["last"] = json!((n.saturating_sub(3)..n).map(|k| rm(k).0).collect::<Vec<_>>());
            }
            o
        })
        .collect()
}

/// The summaries of MAT arrays (first and last values in row-major order, as for OP4).
pub fn mat_summary(arrays: &[MatArray]) -> Vec<Value> {
    arrays
        .iter()
        .map(|a| {
            let mut o = json!({"name": a.name, "rows": a.rows, "cols": a.cols, "complex": a.im.is_some()});
            let row_major = |v: &[f64]| -> Vec<f64> {
                (0..a.rows * a.cols)
                    .map(|k| v[(k % a.cols) * a.rows + k / a.cols])
                    .collect()
            };
            let re = row_major(&a.re);
            let s = match &a.im {
                Some(im) => {
                    let im = row_major(im);
                    stats_c(&re.iter().zip(&im).map(|(r, i)| (*r, *i)).collect::<Vec<_>>())
                }
                None => stats(&re),
            };
            if let (Value::Object(o), Value::Object(s)) = (&mut o, s) {
                o.extend(s);
            }
            o
        })
        .collect()
}

fn num(v: f64) -> String {
    format!("{v:e}")
}

fn cnum(re: f64, im: f64) -> String {
    format!(
        "{re:e}{}{:e}j",
        if im < 0.0 || (im == 0.0 && im.is_sign_negative()) {
            "-"
        } else {
            "+"
        },
        im.abs()
    )
}

/// One matrix as CSV: a header line, then `rows` lines of `cols` numbers (complex
/// entries as `re+imj`).
pub fn matrix_csv(rows: usize, cols: usize, at: &dyn Fn(usize, usize) -> (f64, f64), complex: bool) -> String {
    let mut s = (1..=cols).map(|c| format!("col{c}")).collect::<Vec<_>>().join(",");
    s.push('\n');
    for r in 0..rows {
        let line: Vec<String> = (0..cols)
            .map(|c| {
                let (re, im) = at(r, c);
                if complex { cnum(re, im) } else { num(re) }
            })
            .collect();
        s.push_str(&line.join(","));
        s.push('\n');
    }
    s
}

/// A UFF dataset's main numeric table as CSV.
pub fn dataset_csv(d: &Dataset) -> String {
    let mut s = String::new();
    let mut row = |cells: Vec<String>| {
        s.push_str(&cells.join(","));
        s.push('\n');
    };
    match d {
        Dataset::Header151(lines) => {
            row(vec!["line".into()]);
            for l in lines {
                row(vec![format!("\"{}\"", l.trim().replace('"', "'"))]);
            }
        }
        Dataset::Units164(u) => {
            row(vec!["quantity".into(), "factor".into()]);
            row(vec!["length".into(), num(u.length)]);
            row(vec!["force".into(), num(u.force)]);
            row(vec!["temperature".into(), num(u.temp)]);
            row(vec!["temperature_offset".into(), num(u.temp_offset)]);
        }
        Dataset::Nodes { nodes, .. } => {
            row(vec!["node".into(), "x".into(), "y".into(), "z".into()]);
            for n in nodes {
                row(vec![n.id.to_string(), num(n.xyz[0]), num(n.xyz[1]), num(n.xyz[2])]);
            }
        }
        Dataset::CoordSystems { systems, .. } => {
            let w = systems.iter().map(|s| s.values.len()).max().unwrap_or(0);
            let mut h = vec!["id".to_string(), "kind".into(), "name".into()];
            h.extend((1..=w).map(|k| format!("v{k}")));
            row(h);
            for c in systems {
                let mut r = vec![c.id.to_string(), c.kind.to_string(), format!("\"{}\"", c.name)];
                r.extend(c.values.iter().map(|v| num(*v)));
                row(r);
            }
        }
        Dataset::TraceLine { nodes, .. } => {
            row(vec!["node".into()]);
            for n in nodes {
                row(vec![n.to_string()]);
            }
        }
        Dataset::Elements(els) => {
            let w = els.iter().map(|e| e.nodes.len()).max().unwrap_or(0);
            let mut h = vec!["element".to_string(), "fe_type".into()];
            h.extend((1..=w).map(|k| format!("node{k}")));
            row(h);
            for e in els {
                let mut r = vec![e.id.to_string(), e.fe_type.to_string()];
                r.extend(e.nodes.iter().map(|n| n.to_string()));
                r.resize(w + 2, String::new());
                row(r);
            }
        }
        Dataset::Modal(m) => {
            let per = m.per_node();
            let mut h = vec!["node".to_string()];
            h.extend((1..=per).map(|k| format!("r{k}")));
            row(h);
            for (i, n) in m.nodes.iter().enumerate() {
                let mut r = vec![n.to_string()];
                for j in 0..per {
                    if m.is_complex() {
                        let k = 2 * (i * per + j);
                        r.push(cnum(m.values[k], m.values[k + 1]));
                    } else {
                        r.push(num(m.values[i * per + j]));
                    }
                }
                row(r);
            }
        }
        Dataset::Function(f) => {
            if f.is_complex() {
                row(vec!["x".into(), "re".into(), "im".into()]);
                for (x, z) in f.x.iter().zip(f.data.chunks(2)) {
                    row(vec![num(*x), num(z[0]), num(z.get(1).copied().unwrap_or(0.0))]);
                }
            } else {
                row(vec!["x".into(), "data".into()]);
                for (x, y) in f.x.iter().zip(&f.data) {
                    row(vec![num(*x), num(*y)]);
                }
            }
        }
        Dataset::Results(r) => {
            let per = r.per_node();
            let mut h = vec!["node".to_string()];
            h.extend((1..=per).map(|k| format!("v{k}")));
            row(h);
            for (i, n) in r.nodes.iter().enumerate() {
                let mut cells = vec![n.to_string()];
                for j in 0..per {
                    if r.is_complex() {
                        let k = 2 * (i * per + j);
                        cells.push(cnum(r.values[k], r.values[k + 1]));
                    } else {
                        cells.push(num(r.values[i * per + j]));
                    }
                }
                row(cells);
            }
        }
        Dataset::Other { lines, .. } => {
            row(vec!["line".into()]);
            for l in lines {
                row(vec![format!("\"{}\"", l.trim().replace('"', "'"))]);
            }
        }
    }
    s
}
