//! The readers against the established readers on files other programs wrote.
//!
//! `tests/fixtures/{uff,nastran}` are copies of `../shared/fixtures` (pyuff's and pyyeti's
//! test data, MIT and BSD-3, licences alongside). `peer-reading.json` in each folder is what
//! pyuff 2.5.8 and pyyeti 1.4.7 read from every file. Every key the peer gives must be in
//! our summary with the same value:
//! * sizes, ids, strings and integers exactly;
//! * values to 1e-12 relative (the files hold decimal text or IEEE doubles; both readers
//!   convert the same digits, so only the last bit may differ) and 1e-6 for single
//!   precision binaries (the peer widens the same f32, our value must be that f32 widened:
//!   1e-6 is the bound the issue names);
//! * sums to 1e-12 of the absolute sum (the summation order is the readers' own: the
//!   rounding of a sum of n terms is bounded by n·u·Σ|x|, here ≤ 8e4 · 1.1e-16 ≈ 1e-11
//!   in the worst case, and well under 1e-12 in practice for these files).

use acoss_analyses::formats::{op4, summary, uff};
use serde_json::Value;
use std::path::{Path, PathBuf};

fn fixtures() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/fixtures")
}

fn close(a: f64, b: f64, tol: f64, scale: f64) -> bool {
    (a - b).abs() <= tol * a.abs().max(b.abs()).max(scale) || (a.is_nan() && b.is_nan())
}

/// Compares `ours` with `peer` under `path`, collecting every disagreement.
fn compare(ours: &Value, peer: &Value, path: &str, tol: f64, scale: f64, bad: &mut Vec<String>) {
    match (ours, peer) {
        (_, Value::Object(p)) => {
            let Value::Object(o) = ours else {
                bad.push(format!("{path}: ours is {ours}, peer an object"));
                return;
            };
            let abs_sum = p.get("abs_sum").and_then(Value::as_f64).unwrap_or(0.0);
            for (k, pv) in p {
                if k == "index" || k == "reader" {
                    continue;
                }
                match o.get(k) {
                    None => bad.push(format!("{path}.{k}: missing in ours (peer {pv})")),
                    Some(ov) => {
                        let s = if k.ends_with("sum") { abs_sum } else { 0.0 };
                        compare(ov, pv, &format!("{path}.{k}"), tol, s, bad)
                    }
                }
            }
        }
        (Value::Array(o), Value::Array(p)) => {
            if o.len() != p.len() {
                bad.push(format!("{path}: {} values, peer {}", o.len(), p.len()));
                return;
            }
            for (i, (ov, pv)) in o.iter().zip(p).enumerate() {
                compare(ov, pv, &format!("{path}[{i}]"), tol, scale, bad);
            }
        }
        (Value::Number(o), Value::Number(p)) => {
            let (a, b) = (o.as_f64().unwrap(), p.as_f64().unwrap());
            if !close(a, b, tol, scale) {
                bad.push(format!("{path}: ours {a:e}, peer {b:e}"));
            }
        }
        (o, p) => {
            if o != p {
                bad.push(format!("{path}: ours {o}, peer {p}"));
            }
        }
    }
}

fn peer(folder: &str) -> serde_json::Map<String, Value> {
    let text = std::fs::read_to_string(fixtures().join(folder).join("peer-reading.json")).unwrap();
    match serde_json::from_str(&text).unwrap() {
        Value::Object(m) => m,
        _ => panic!("peer-reading.json is not an object"),
    }
}

#[test]
fn every_uff_fixture_agrees_with_pyuff() {
    let peers = peer("uff");
    assert_eq!(peers.len(), 8, "eight UFF fixtures");
    let mut bad = Vec::new();
    for (file, p) in &peers {
        let bytes = std::fs::read(fixtures().join("uff").join(file)).unwrap();
        let f = uff::read(&bytes, file).unwrap_or_else(|e| panic!("{e}"));
        let ours = Value::Array(summary::uff_summary(&f));
        let items = &p["items"];
        assert_eq!(
            ours.as_array().unwrap().len(),
            items.as_array().unwrap().len(),
            "{file}: dataset count"
        );
        compare(&ours, items, file, 1e-12, 0.0, &mut bad);
    }
    assert!(bad.is_empty(), "{} disagreements:\n{}", bad.len(), bad.join("\n"));
}

#[test]
fn every_op4_fixture_agrees_with_pyyeti() {
    let peers = peer("nastran");
    assert_eq!(peers.len(), 14, "fourteen OP4 fixtures");
    let mut bad = Vec::new();
    for (file, p) in &peers {
        let bytes = std::fs::read(fixtures().join("nastran").join(file)).unwrap();
        let mats = op4::read(&bytes, file).unwrap_or_else(|e| panic!("{e}"));
        let listed = summary::op4_summary(&mats);
        // pyyeti reads into a dict: a name written twice (nas2cam.op4 writes `se_start`
        // before `ulvs` and again before `lambda`) keeps its first position and its last
        // value. Our listing has every matrix in file order; apply the same rule to compare.
        let mut ours: Vec<Value> = Vec::new();
        for m in listed.iter() {
            match ours.iter_mut().find(|o| o["name"] == m["name"]) {
                Some(o) => *o = m.clone(),
                None => ours.push(m.clone()),
            }
        }
        if file == "nas2cam.op4" {
            assert_eq!(listed.len(), 7, "nas2cam.op4 holds seven matrices, se_start twice");
        }
        let items = &p["items"];
        assert_eq!(ours.len(), items.as_array().unwrap().len(), "{file}: matrix count");
        for (o, q) in ours.iter().zip(items.as_array().unwrap()) {
            let tol = if o["precision"] == "single" { 1e-6 } else { 1e-12 };
            compare(o, q, &format!("{file}:{}", q["name"]), tol, 0.0, &mut bad);
        }
    }
    assert!(bad.is_empty(), "{} disagreements:\n{}", bad.len(), bad.join("\n"));
}
