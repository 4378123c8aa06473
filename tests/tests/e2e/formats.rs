//! Files other programs wrote, through the command line (issue 13): `acoss inspect
//! --format json` against the established readers, `--item K --format csv`, `acoss model
//! import` (nas2cam.op4 → 68 modes, then sigma and pzmap), `acoss modes` and `acoss era`
//! on universal files, MAT controllers, and malformed files (exit 2 naming the place).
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

use acoss_tests::acoss;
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

fn inspect_json(path: &Path) -> Vec<Value> {
    let r = acoss(&["inspect", path.to_str().unwrap(), "--format", "json"]);
    assert_eq!(r.code, 0, "inspect {}: {}", path.display(), r.stderr);
    match serde_json::from_str(&r.stdout).unwrap() {
        Value::Array(a) => a,
        other => panic!("not an array: {other}"),
    }
}

#[test]
fn every_uff_fixture_agrees_with_pyuff() {
    let peers = peer("uff");
    assert_eq!(peers.len(), 8, "eight UFF fixtures");
    let mut bad = Vec::new();
    for (file, p) in &peers {
        let ours = Value::Array(inspect_json(&fixtures().join("uff").join(file)));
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
        let listed = inspect_json(&fixtures().join("nastran").join(file));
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

/// `--item K --format csv`: a header line, then `rows` lines of `cols` numbers that are
/// the matrix (rd.op4's r1, 5×6) and, for a UFF dataset, its table.
#[test]
fn inspect_item_csv() {
    let rd = fixtures().join("nastran/rd.op4");
    let r = acoss(&["inspect", rd.to_str().unwrap(), "--item", "0", "--format", "csv"]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let lines: Vec<&str> = r.stdout.lines().collect();
    assert_eq!(lines.len(), 1 + 5);
    let row0: Vec<f64> = lines[1].split(',').map(|x| x.parse().unwrap()).collect();
    // pyyeti: r1[0, :] = 1.2331408332821889, 0, -1.4473698825832426, 0, -1.3121443168504712, …
    assert_eq!(
        &row0[..5],
        &[1.233140833282189, 0.0, -1.4473698825832426, 0.0, -1.3121443168504712]
    );
    let cd = fixtures().join("nastran/cd.op4");
    let r = acoss(&["inspect", cd.to_str().unwrap(), "--item", "2", "--format", "csv"]);
    assert_eq!(r.stdout.lines().nth(1), Some("3e0+7e0j"), "c3 = 3 + 7j");
    let u = fixtures().join("uff/uff55_translation.uff");
    let r = acoss(&["inspect", u.to_str().unwrap(), "--item", "0", "--format", "csv"]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert_eq!(r.stdout.lines().count(), 1 + 4, "four nodes");
    for bad in [vec!["--item", "99", "--format", "csv"], vec!["--format", "csv"]] {
        let mut args = vec!["inspect", rd.to_str().unwrap()];
        args.extend(bad.iter().copied());
        let r = acoss(&args);
        assert_eq!(r.code, 2, "{args:?}: {}", r.stderr);
        assert!(r.stderr.contains("--item"), "{}", r.stderr);
    }
}

/// `acoss model import nas2cam.op4` with three g-set rows in and out: 68 modes at
/// √λ/2π of the file (1e-9: a square root and a division, rounding 2e-16), then
/// `acoss sigma` and `acoss pzmap` on the model.
#[test]
fn nas2cam_import_then_sigma_and_pzmap() {
    let dir = tempfile::tempdir().unwrap();
    let model = dir.path().join("nas2cam.toml");
    let op4 = fixtures().join("nastran/nas2cam.op4");
    let r = acoss(&[
        "model",
        "import",
        op4.to_str().unwrap(),
        "--inputs",
        "1,2,3",
        "--outputs",
        "1,2,3:rate",
        "--out",
        model.to_str().unwrap(),
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert!(
        r.stdout.contains("68 modes") && r.stdout.contains("--modes 7-68"),
        "{}",
        r.stdout
    );
    let m = acoss_analyses::model::ModalModel::parse(
        &std::fs::read_to_string(&model).unwrap(),
        acoss_analyses::model::ModelFormat::Toml,
    )
    .unwrap();
    assert_eq!(m.n_modes(), 68);
    let peer = peer("nastran");
    // The peer's first five eigenvalues, and our own reading of all 68.
    let first: Vec<f64> = peer["nas2cam.op4"]["items"][2]["first"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    let r = acoss(&["inspect", op4.to_str().unwrap(), "--item", "3", "--format", "csv"]);
    let mut lam: Vec<f64> = r.stdout.lines().skip(1).map(|l| l.parse().unwrap()).collect();
    assert_eq!(&lam[..5], &first[..]);
    lam.sort_by(f64::total_cmp);
    for (md, l) in m.modes.iter().zip(&lam) {
        let f = md.omega_rad_per_s / (2.0 * std::f64::consts::PI);
        let want = l.sqrt() / (2.0 * std::f64::consts::PI);
        assert!((f - want).abs() <= 1e-9 * want, "mode {}: {f} Hz vs {want} Hz", md.id);
    }
    assert_eq!(m.outputs[2].kind, acoss_analyses::model::OutputKind::Rate);
    for verb in ["sigma", "pzmap"] {
        let r = acoss(&[verb, model.to_str().unwrap(), "--out", dir.path().to_str().unwrap()]);
        assert_eq!(r.code, 0, "{verb}: {}", r.stderr);
        assert!(dir.path().join(format!("{verb}.rrd")).exists());
    }
    // Bad DOFs and ranges: exit 2 naming the option.
    for (args, needle) in [
        (vec!["--inputs", "179", "--outputs", "1"], "row 179"),
        (vec!["--inputs", "1", "--outputs", "1:sideways"], "--outputs"),
        (vec!["--inputs", "1", "--outputs", "1", "--modes", "60-70"], "1-68"),
        (vec!["--inputs", "1", "--outputs", "1", "--damping", "1.5"], "--damping"),
    ] {
        let mut a = vec![
            "model",
            "import",
            op4.to_str().unwrap(),
            "--out",
            model.to_str().unwrap(),
        ];
        a.extend(args.iter().copied());
        let r = acoss(&a);
        assert_eq!(r.code, 2, "{args:?}: {}", r.stderr);
        assert!(r.stderr.contains(needle), "{args:?}: {}", r.stderr);
    }
}

/// The mode viewer on universal files: points only, a mesh with a scalar result, and a
/// pyuff-written 2414 normal-modes file (one view per mode, each with its frequency).
#[test]
fn modes_from_universal_files() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().to_str().unwrap();
    for (file, name, modes) in [
        ("uff/uff55_translation_rotation.uff", "m55", vec![97.013]),
        ("uff/heat_engine_housing.uff", "heat", vec![0.0]),
        (
            "generated/heat_engine_modes_2414.uff",
            "heat2414",
            vec![12.5, 31.0, 47.25],
        ),
    ] {
        let p = fixtures().join(file);
        let r = acoss(&["modes", p.to_str().unwrap(), "--out", out, "--name", name]);
        assert_eq!(r.code, 0, "{file}: {}", r.stderr);
        let j: Value =
            serde_json::from_str(&std::fs::read_to_string(dir.path().join(format!("{name}.json"))).unwrap()).unwrap();
        let f: Vec<f64> = j["headline"]["modes"]
            .as_array()
            .unwrap()
            .iter()
            .map(|m| m["freq_hz"].as_f64().unwrap())
            .collect();
        assert_eq!(f, modes, "{file}");
        let s =
            acoss_viz::readback::summarize(&std::fs::read(dir.path().join(format!("{name}.rrd"))).unwrap()).unwrap();
        assert_eq!(
            s.entities.keys().filter(|e| e.ends_with("/shape")).count(),
            modes.len(),
            "{file}: one animated view per mode"
        );
        assert!(s.timelines.contains("phase_deg"), "{file}: {:?}", s.timelines);
    }
    let j: Value = serde_json::from_str(&std::fs::read_to_string(dir.path().join("heat.json")).unwrap()).unwrap();
    assert!(
        j["inputs"]["notes"].to_string().contains("temperature"),
        "{}",
        j["inputs"]
    );
    let op4 = fixtures().join("nastran/nas2cam.op4");
    let r = acoss(&["modes", op4.to_str().unwrap(), "--out", out]);
    assert_eq!(r.code, 2);
    assert!(r.stderr.contains("grid coordinates"), "{}", r.stderr);
}

/// ERA on a UFF 58 time record (the ASCII and the binary file hold the same record).
#[test]
fn era_on_uff58() {
    let dir = tempfile::tempdir().unwrap();
    let mut orders = Vec::new();
    for file in ["uff/Sample_UFF58_ascii.uff", "uff/Sample_UFF58b_bin.uff"] {
        let p = fixtures().join(file);
        let r = acoss(&[
            "era",
            p.to_str().unwrap(),
            "--max-order",
            "12",
            "--out",
            dir.path().to_str().unwrap(),
        ]);
        assert_eq!(r.code, 0, "{file}: {}", r.stderr);
        let j: Value = serde_json::from_str(&std::fs::read_to_string(dir.path().join("era.json")).unwrap()).unwrap();
        assert_eq!(
            j["inputs"]["records"][0]["samples"].as_u64(),
            Some(79292),
            "{}",
            j["inputs"]
        );
        orders.push(j["headline"]["order"].clone());
    }
    assert_eq!(orders[0], orders[1], "single-precision binary and ASCII give one order");
}

/// An LQG controller saved as MAT and read back as the Nyquist test's controller gives
/// the verdict of the TOML one.
#[test]
fn mat_controller_round_trip() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path().to_str().unwrap();
    let k_mat = dir.path().join("k.mat");
    let k_toml = dir.path().join("k.toml");
    for k in [&k_mat, &k_toml] {
        let r = acoss(&[
            "lqg",
            "acoss2-advanced",
            "--save-controller",
            k.to_str().unwrap(),
            "--out",
            d,
        ]);
        assert_eq!(r.code, 0, "{}", r.stderr);
    }
    assert!(std::fs::read(&k_mat).unwrap().starts_with(b"MATLAB 5.0 MAT-file"));
    let mut verdicts = Vec::new();
    for (k, name) in [(&k_mat, "nq_mat"), (&k_toml, "nq_toml")] {
        let r = acoss(&[
            "nyquist",
            "acoss2-advanced",
            "--controller",
            k.to_str().unwrap(),
            "--out",
            d,
            "--name",
            name,
        ]);
        assert_eq!(r.code, 0, "{}", r.stderr);
        let j: Value =
            serde_json::from_str(&std::fs::read_to_string(dir.path().join(format!("{name}.json"))).unwrap()).unwrap();
        verdicts.push(j["headline"].clone());
    }
    assert_eq!(verdicts[0], verdicts[1]);
}

/// Malformed files exit 2 with a message naming the file and the place; none panics.
#[test]
fn malformed_files_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let put = |name: &str, bytes: &[u8]| {
        let p = dir.path().join(name);
        std::fs::write(&p, bytes).unwrap();
        p
    };
    let uff = std::fs::read(fixtures().join("uff/uff55_translation.uff")).unwrap();
    let text = String::from_utf8(uff.clone()).unwrap();
    let op4 = std::fs::read(fixtures().join("nastran/rdbin.op4")).unwrap();
    let mut huge = op4.clone();
    // The first record's header: [24][ncol][nrow][form][type][name…]: make it 10⁷ × 10⁷.
    huge[8..12].copy_from_slice(&10_000_000i32.to_le_bytes());
    huge[12..16].copy_from_slice(&10_000_000i32.to_le_bytes());
    let cases: Vec<(PathBuf, &str)> = vec![
        (put("trunc.uff", &uff[..uff.len() / 2]), "dataset"),
        (
            put("badnum.uff", text.replacen("1.46518", "1.4x518", 1).as_bytes()),
            "1.4x518",
        ),
        (put("trunc.op4", &op4[..op4.len() - 20]), "trunc.op4"),
        (put("huge.op4", &huge), "huge.op4"),
        (put("empty.mat", b"MATLAB 5.0 MAT-file"), "empty.mat"),
        (
            put("what.bin", b"\x00\x01\x02 not a file acoss reads"),
            "not a universal file",
        ),
    ];
    for (p, needle) in cases {
        let r = acoss(&["inspect", p.to_str().unwrap()]);
        assert_eq!(r.code, 2, "{}: {}", p.display(), r.stderr);
        assert!(r.stderr.contains(needle), "{}: {}", p.display(), r.stderr);
        assert_eq!(r.stderr.lines().count(), 1, "one message: {}", r.stderr);
    }
}

/// `acoss modes --save-uff`: the structure and its modes as UFF 15/82/55, read back by
/// `acoss modes` with the same frequencies and shapes to E13.5's six digits (5e-6).
#[test]
fn modes_save_uff_round_trip() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path().to_str().unwrap();
    let truss = Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/truss.toml");
    let uff = dir.path().join("truss.uff");
    let r = acoss(&[
        "modes",
        truss.to_str().unwrap(),
        "--save-uff",
        uff.to_str().unwrap(),
        "--out",
        d,
        "--name",
        "a",
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let r = acoss(&["modes", uff.to_str().unwrap(), "--out", d, "--name", "b"]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let json = |n: &str| -> Value {
        serde_json::from_str(&std::fs::read_to_string(dir.path().join(format!("{n}.json"))).unwrap()).unwrap()
    };
    let (a, b) = (json("a"), json("b"));
    let fa = a["headline"]["modes"].as_array().unwrap();
    let fb = b["headline"]["modes"].as_array().unwrap();
    assert_eq!(fa.len(), fb.len());
    for (x, y) in fa.iter().zip(fb) {
        let (x, y) = (x["freq_hz"].as_f64().unwrap(), y["freq_hz"].as_f64().unwrap());
        assert!((x - y).abs() <= 5e-6 * x, "{x} vs {y}");
    }
    let s =
        acoss_analyses::cases::shapes::StructureModes::from_toml(&std::fs::read_to_string(&truss).unwrap()).unwrap();
    let f = acoss_analyses::formats::uff::read(&std::fs::read(&uff).unwrap(), "t.uff").unwrap();
    let (back, _) = acoss_analyses::formats::import::uff_structure(&f, "t.uff", "t").unwrap();
    assert_eq!(back.lines, s.lines);
    let big = s
        .modes
        .iter()
        .flat_map(|m| m.shape.iter().flatten())
        .fold(0.0f64, |a, v| a.max(v.abs()));
    for (m, n) in s.modes.iter().zip(&back.modes) {
        for (p, q) in m.shape.iter().flatten().zip(n.shape.iter().flatten()) {
            assert!((p - q).abs() <= 5e-6 * big, "{p} vs {q}");
        }
    }
}

/// Single precision (no NASTRAN fixture has it): real and complex single-precision binary
/// matrices written by tools/fixtures/single_precision_op4.py, against pyyeti's reading
/// stored beside them, to 1e-6 (both widen the same float32 to f64).
#[test]
fn single_precision_op4_agrees_with_pyyeti() {
    let peers = peer("generated");
    let mut bad = Vec::new();
    for (file, p) in &peers {
        let ours = inspect_json(&fixtures().join("generated").join(file));
        for (o, q) in ours.iter().zip(p["items"].as_array().unwrap()) {
            assert_eq!(o["precision"], "single", "{file}");
            compare(o, q, &format!("{file}:{}", q["name"]), 1e-6, 0.0, &mut bad);
        }
        assert_eq!(ours.len(), 2);
    }
    assert!(bad.is_empty(), "{}", bad.join("\n"));
}

/// Files are told apart by extension first (a `.toml` is never taken for an OP4 file,
/// whatever its first line), then by their first bytes; a multi-byte character where
/// the OP4 header's name would start does not break the sniffing.
#[test]
fn file_kinds_by_extension_then_content() {
    use acoss::cmd::files::{FileKind, kind_of};
    let op4_like = b"       6       5       2       2R1      1P,3E24.17\n";
    assert_eq!(kind_of(Path::new("x.toml"), op4_like), None);
    assert_eq!(kind_of(Path::new("x"), op4_like), Some(FileKind::Op4));
    assert_eq!(
        kind_of(Path::new("x"), "# one two three four ωωωωωωωωωωωωω\n".as_bytes()),
        None
    );
    assert_eq!(kind_of(Path::new("x"), b"    -1\n    15\n"), Some(FileKind::Uff));
    assert_eq!(kind_of(Path::new("x"), b"MATLAB 5.0"), Some(FileKind::Mat));
}

/// `acoss era --save-uff`: the identified modes as UFF 55 (a scalar per channel), read
/// back with the frequencies and damping ratios of the ERA record (E13.5: 5e-6).
#[test]
fn era_save_uff_round_trip() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path().to_str().unwrap();
    let era = Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/era");
    let uff = dir.path().join("era-modes.uff");
    let r = acoss(&[
        "era",
        era.to_str().unwrap(),
        "--save-uff",
        uff.to_str().unwrap(),
        "--out",
        d,
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let j: Value = serde_json::from_str(&std::fs::read_to_string(dir.path().join("era.json")).unwrap()).unwrap();
    let modes = j["modes"].as_array().unwrap();
    let f = acoss_analyses::formats::uff::read(&std::fs::read(&uff).unwrap(), "e.uff").unwrap();
    assert_eq!(f.datasets.len(), modes.len());
    for (d55, m) in f.datasets.iter().zip(modes) {
        let acoss_analyses::formats::uff::Dataset::Modal(x) = d55 else {
            panic!("55 expected")
        };
        let rel = |a: f64, b: f64| (a - b).abs() / b.abs();
        assert!(rel(x.reals[0], m["freq_hz"].as_f64().unwrap()) < 5e-6);
        assert!(rel(x.reals[2], m["zeta"].as_f64().unwrap()) < 5e-6);
        assert_eq!(x.per_node(), 1);
        assert_eq!(x.nodes.len(), m["shape"].as_array().unwrap().len());
    }
}

/// A file whose modes fall outside the ranges a model may hold (here 2e8 Hz, ω above
/// 1e9 rad/s) is refused with exit 2 naming the field, not an internal failure; shape
/// values below 1e-100 are read as 0.
#[test]
fn import_outside_the_model_ranges_exits_2() {
    let dir = tempfile::tempdir().unwrap();
    let write = |name: &str, freq: f64, v: f64| {
        let text = acoss_analyses::formats::uff::write_55_normal_mode(
            ["m", "NONE", "NONE", "NONE", "NONE"],
            1,
            freq,
            1.0,
            0.0,
            &[1],
            &[v, 1.0, 0.0],
            3,
        );
        let p = dir.path().join(name);
        std::fs::write(&p, text).unwrap();
        p.to_str().unwrap().to_string()
    };
    let out = dir.path().join("m.toml");
    let o = out.to_str().unwrap();
    let fast = write("fast.uff", 2e8, 0.5);
    let r = acoss(&[
        "model",
        "import",
        &fast,
        "--inputs",
        "1:x",
        "--outputs",
        "1:y",
        "--out",
        o,
    ]);
    assert_eq!(r.code, 2, "{}", r.stderr);
    assert!(r.stderr.contains("omega_rad_per_s"), "{}", r.stderr);
    let tiny = write("tiny.uff", 10.0, 1e-150);
    let r = acoss(&[
        "model",
        "import",
        &tiny,
        "--inputs",
        "1:x",
        "--outputs",
        "1:y",
        "--out",
        o,
    ]);
    assert_eq!(r.code, 2, "{}", r.stderr);
    assert!(
        r.stderr.contains("zero shape"),
        "b = 0 after flushing 1e-150: {}",
        r.stderr
    );
}
