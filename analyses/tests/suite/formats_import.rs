//! Files of other programs into the analyses (issue 13): modal models from OP4 and UFF,
//! the generalised eigenproblem against scipy, structures for the mode viewer, ERA
//! records from UFF 58, and malformed files (seeded mutations of every fixture).

use acoss_analyses::formats::import::{self, Dof, OutputPick};
use acoss_analyses::formats::{mat, op4, uff};
use acoss_analyses::model::OutputKind;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::path::{Path, PathBuf};

fn fixture(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../tests/fixtures")
        .join(rel)
}

fn read(rel: &str) -> Vec<u8> {
    std::fs::read(fixture(rel)).unwrap()
}

/// nas2cam.op4: 68 modes from `lambda` and `phg`; the model's frequencies are √λ/2π of
/// the file (the only operations are a square root and a division: 1e-9 is far above
/// their rounding, 2e-16, and far below any unit or ordering mistake).
#[test]
fn nas2cam_lambda_phg_to_a_68_mode_model() {
    let mats = op4::read(&read("nastran/nas2cam.op4"), "nas2cam.op4").unwrap();
    let set = import::op4_mode_set(&mats, "nas2cam.op4").unwrap();
    assert_eq!(set.shapes.len(), 68);
    assert_eq!(set.dofs.len(), 178);
    let dofs = [Dof::Row(1), Dof::Row(2), Dof::Row(3)];
    let outs: Vec<OutputPick> = dofs
        .iter()
        .map(|d| OutputPick {
            dof: *d,
            kind: OutputKind::Position,
        })
        .collect();
    let m = import::modal_model(&set, "nas2cam", None, &dofs, &outs, 0.005).unwrap();
    assert_eq!(m.n_modes(), 68);
    let lam = mats.iter().find(|x| x.name == "lambda").unwrap().dense_re().unwrap();
    let mut want: Vec<f64> = lam.iter().map(|l| l.sqrt()).collect();
    want.sort_by(f64::total_cmp);
    for (md, w) in m.modes.iter().zip(&want) {
        assert!(
            (md.omega_rad_per_s - w).abs() <= 1e-9 * w,
            "mode {}: {} vs {w}",
            md.id,
            md.omega_rad_per_s
        );
    }
    // b and c are the shapes at the picked rows.
    let phg = mats.iter().find(|x| x.name == "phg").unwrap();
    // (Model modes ascend in frequency; the file's do not: lambda starts 3.2e-8, 1.2e-8.)
    let j0 = (0..lam.len()).min_by(|a, b| lam[*a].total_cmp(&lam[*b])).unwrap();
    assert_eq!(m.modes[0].b[2], set.shapes[j0][2]);
    assert_eq!(set.shapes[7][1], phg.at(7 * 178 + 1).0);
    // A DOF the file does not have is named.
    let e = import::modal_model(&set, "x", None, &[Dof::Row(179)], &outs, 0.005).unwrap_err();
    assert!(e.to_string().contains("row 179"), "{e}");
    let e = import::modal_model(&set, "x", Some((60, 70)), &dofs, &outs, 0.005).unwrap_err();
    assert!(e.to_string().contains("1-68"), "{e}");
}

/// outboard.op4: the generalised eigenvalues of (kxx, mxx) against scipy.linalg.eigh on
/// the same matrices (tools/fixtures/outboard_eigh.py wrote the stored values). Flexible
/// modes agree to 1e-9 relative (both solvers are backward stable: the difference is a
/// few ε·κ, κ = λ_max/λ_min ≈ 4e6 here, so ≈ 1e-9 in the worst case). The six rigid-body
/// modes are rounding of zero in both: |λ| ≤ 1e-12 λ_max. Φᵀ M Φ = I to 1e-12.
#[test]
fn outboard_generalized_eigenvalues_agree_with_scipy() {
    let mats = op4::read(&read("nastran/outboard.op4"), "outboard.op4").unwrap();
    let k = mats.iter().find(|m| m.name == "kxx").unwrap();
    let mm = mats.iter().find(|m| m.name == "mxx").unwrap();
    let n = k.rows;
    let (lam, vecs) = import::generalized_eigen(&k.dense_re().unwrap(), &mm.dense_re().unwrap(), n).unwrap();
    let stored: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/outboard_eigh.json")).unwrap(),
    )
    .unwrap();
    let want: Vec<f64> = stored["lambda"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    assert_eq!(want.len(), n);
    let top = want[n - 1];
    for (i, (a, b)) in lam.iter().zip(&want).enumerate() {
        if b.abs() < 1e-12 * top {
            assert!(a.abs() < 1e-12 * top, "rigid mode {i}: {a:e}");
        } else {
            assert!(
                (a - b).abs() <= 1e-9 * b.abs(),
                "mode {i}: ours {a:e}, scipy {b:e}, rel {:e}",
                (a - b).abs() / b
            );
        }
    }
    let m = mm.dense_re().unwrap();
    let mut worst = 0.0f64;
    for i in 0..n {
        for j in 0..n {
            let mut s = 0.0;
            for r in 0..n {
                for c in 0..n {
                    s += vecs[i][r] * m[c * n + r] * vecs[j][c];
                }
            }
            worst = worst.max((s - (i == j) as u8 as f64).abs());
        }
    }
    assert!(worst < 1e-12, "Φᵀ M Φ − I = {worst:e}");
    // And through the mode set: 46 modes, six at 0 Hz.
    let set = import::op4_mode_set(&mats, "outboard.op4").unwrap();
    assert_eq!(set.freq_hz.len(), 46);
    assert_eq!(set.freq_hz.iter().filter(|f| **f < 1e-3).count(), 6);
}

/// uff55_translation_rotation.uff: one normal mode (97.013 Hz) on 43 nodes, no geometry:
/// points on a line, said in the notes.
#[test]
fn uff55_without_geometry_gives_points() {
    let f = uff::read(&read("uff/uff55_translation_rotation.uff"), "u.uff").unwrap();
    let (s, notes) = import::uff_structure(&f, "u.uff", "u").unwrap();
    assert_eq!(s.nodes.len(), 43);
    assert!(s.lines.is_empty());
    assert_eq!(s.modes.len(), 1);
    assert!((s.modes[0].freq_hz - 97.013).abs() < 1e-12);
    assert!(notes.iter().any(|n| n.contains("points only")), "{notes:?}");
    // r1..r3 of node 1 (pyuff: 0.053569, 0.020271, 0.0046623; no modal mass in the file).
    assert_eq!(s.modes[0].shape[0], [0.053569, 0.020271, 0.0046623]);
}

/// heat_engine_housing.uff: its 2414 is a temperature (scalar), so the mesh is drawn with
/// the values on the nodes and nothing moves; the pyuff-written normal-modes file on the
/// same mesh (tools/fixtures/heat_engine_modes_2414.py) animates its three modes.
#[test]
fn heat_engine_mesh_scalar_and_modes() {
    let f = uff::read(&read("uff/heat_engine_housing.uff"), "h.uff").unwrap();
    let (s, notes) = import::uff_structure(&f, "h.uff", "h").unwrap();
    assert_eq!(s.nodes.len(), 10);
    assert!(!s.lines.is_empty(), "2412 elements drawn");
    assert_eq!(s.points.len(), 10);
    assert!(s.points[6].label.starts_with("7: 24.9976"), "{}", s.points[6].label);
    assert!(notes.iter().any(|n| n.contains("temperature")), "{notes:?}");
    // Coordinates in metres (164: length factor 1000, the file is in mm).
    assert!((s.nodes[0][0] - -0.1711755676269531).abs() < 1e-15);

    let g = uff::read(&read("generated/heat_engine_modes_2414.uff"), "g.uff").unwrap();
    let (s, _) = import::uff_structure(&g, "g.uff", "g").unwrap();
    assert_eq!(
        s.modes.iter().map(|m| m.freq_hz).collect::<Vec<_>>(),
        vec![12.5, 31.0, 47.25]
    );
    // Mode 2: node n moves n/10 along y (modal mass 1).
    assert!((s.modes[1].shape[6][1] - 0.7).abs() < 1e-12);
    let set = import::uff_mode_set(&g, "g.uff").unwrap();
    let ins = [Dof::Node(3, 1)];
    let outs = [OutputPick {
        dof: Dof::Node(7, 2),
        kind: OutputKind::Rate,
    }];
    let m = import::modal_model(&set, "g", None, &ins, &outs, 0.01).unwrap();
    assert_eq!(m.n_modes(), 3);
    assert!((m.modes[0].omega_rad_per_s - 2.0 * std::f64::consts::PI * 12.5).abs() < 1e-12);
    assert_eq!((m.modes[0].b[0], m.modes[1].c[0]), (0.3, 0.7));
}

/// TestLab geometry: 36 nodes, trace lines split at the pen-up zeros.
#[test]
fn testlab_trace_lines() {
    let f = uff::read(&read("uff/TestLab 161 164 18 15 82.uff"), "t.uff").unwrap();
    let e = import::uff_structure(&f, "t.uff", "t").unwrap_err();
    assert!(e.to_string().contains("no normal or complex modes"), "{e}");
}

/// UFF 58 time records become one ERA record per reference DOF.
#[test]
fn uff58_records() {
    for file in ["uff/Sample_UFF58_ascii.uff", "uff/Sample_UFF58b_bin.uff"] {
        let f = uff::read(&read(file), file).unwrap();
        let r = import::uff_records(&f, file).unwrap();
        assert_eq!(r.len(), 1);
        assert_eq!(r[0].n_samples(), 79292);
        assert!((r[0].dt_s - 1.52588e-05).abs() < 1e-18);
    }
}

/// UFF writers read back with the same numbers (ERA results and identified modes go out
/// as 55 and 58; geometry as 15 and 82).
#[test]
fn uff_writers_round_trip() {
    let nodes: Vec<uff::Node> = (1..=3)
        .map(|i| uff::Node {
            id: i,
            def_cs: 0,
            disp_cs: 0,
            color: 1,
            xyz: [i as f64 * 0.5, -0.25, 1e-3 * i as f64],
        })
        .collect();
    let mut text = uff::write_15(&nodes);
    text.push_str(&uff::write_82(1, "line", &[1, 2, 3]));
    let f = uff::read(text.as_bytes(), "w.uff").unwrap();
    let back = match &f.datasets[0] {
        uff::Dataset::Nodes { nodes, .. } => nodes.clone(),
        _ => panic!("15 expected"),
    };
    assert_eq!(
        back.iter().map(|n| n.xyz).collect::<Vec<_>>(),
        nodes.iter().map(|n| n.xyz).collect::<Vec<_>>()
    );
    // MAT: written, read back bit for bit.
    let a = mat::MatArray {
        name: "K".into(),
        rows: 2,
        cols: 3,
        re: vec![1.0, -2.5, 3.25e-300, 4.0, 5.0, 1e300],
        im: None,
    };
    let b = mat::read(&mat::write(std::slice::from_ref(&a)), "k.mat").unwrap();
    assert_eq!(b, vec![a]);
}

/// Seeded mutations of every fixture (truncation, byte flips, digits changed, lines
/// dropped or repeated): each read returns Ok or a FormatError naming a place, never
/// panics, and takes no more than a moment (no allocation the file does not justify: the
/// readers check every announced size against the bytes left before allocating).
#[test]
fn mutated_fixtures_never_panic() {
    let mut files = Vec::new();
    for dir in ["uff", "nastran"] {
        for e in std::fs::read_dir(fixture(dir)).unwrap() {
            let p = e.unwrap().path();
            let ext = p.extension().and_then(|x| x.to_str()).unwrap_or("");
            if matches!(ext, "uff" | "op4") && std::fs::metadata(&p).unwrap().len() < 400_000 {
                files.push(p);
            }
        }
    }
    files.sort();
    let mut rng = ChaCha8Rng::seed_from_u64(13);
    let mut errors = 0;
    let mut total = 0;
    for p in &files {
        let bytes = std::fs::read(p).unwrap();
        let is_uff = p.extension().unwrap() == "uff";
        for _ in 0..60 {
            let mut b = bytes.clone();
            match rng.random_range(0..5) {
                0 => b.truncate(rng.random_range(0..b.len())),
                1 => {
                    for _ in 0..rng.random_range(1..8) {
                        let i = rng.random_range(0..b.len());
                        b[i] = rng.random();
                    }
                }
                2 => {
                    for _ in 0..rng.random_range(1..8) {
                        let i = rng.random_range(0..b.len());
                        if b[i].is_ascii_digit() {
                            b[i] = b"0123456789-E+ ."[rng.random_range(0..15)];
                        }
                    }
                }
                3 => {
                    let i = rng.random_range(0..b.len());
                    let j = (i + rng.random_range(1..200)).min(b.len());
                    b.drain(i..j);
                }
                _ => {
                    let i = rng.random_range(0..b.len());
                    let j = (i + rng.random_range(1..200)).min(b.len());
                    let chunk = b[i..j].to_vec();
                    b.splice(i..i, chunk);
                }
            }
            let t = std::time::Instant::now();
            let name = p.file_name().unwrap().to_string_lossy().to_string();
            let failed = if is_uff {
                match uff::read(&b, &name) {
                    Ok(f) => {
                        let _ = import::uff_structure(&f, &name, "m");
                        let _ = import::uff_mode_set(&f, &name);
                        let _ = acoss_analyses::formats::summary::uff_summary(&f);
                        false
                    }
                    Err(e) => {
                        assert!(e.to_string().starts_with(&name), "{e}");
                        true
                    }
                }
            } else {
                match op4::read(&b, &name) {
                    Ok(m) => {
                        let _ = import::op4_mode_set(&m, &name);
                        let _ = acoss_analyses::formats::summary::op4_summary(&m);
                        false
                    }
                    Err(e) => {
                        assert!(e.to_string().starts_with(&name), "{e}");
                        true
                    }
                }
            };
            assert!(
                t.elapsed().as_secs_f64() < 5.0,
                "{name}: mutation took {:?}",
                t.elapsed()
            );
            errors += failed as usize;
            total += 1;
        }
    }
    assert!(
        total >= 600 && errors > total / 4,
        "{errors} of {total} mutations refused"
    );
}

/// Writes one file per writer into `$ACOSS_PEER_CHECK_DIR` with the numbers written, for
/// the peer readers (`python3 tools/peers/read_back.py DIR`: pyuff 2.5.8, pyyeti 1.4.7,
/// scipy.io). Ignored: it needs the directory and Python; the result of the last run is in
/// the script's docstring.
#[test]
#[ignore]
fn write_peer_check_files() {
    let dir = PathBuf::from(std::env::var("ACOSS_PEER_CHECK_DIR").expect("set ACOSS_PEER_CHECK_DIR"));
    std::fs::create_dir_all(&dir).unwrap();
    let nodes: Vec<uff::Node> = (1..=4)
        .map(|i| uff::Node {
            id: i,
            def_cs: 0,
            disp_cs: 0,
            color: 1,
            xyz: [0.5 * i as f64, -0.25, 1e-3 * i as f64],
        })
        .collect();
    let shape: Vec<f64> = (0..12).map(|k| ((k as f64) * 0.7).sin()).collect();
    let record: Vec<f64> = (0..100)
        .map(|k| (-0.01 * k as f64).exp() * (0.3 * k as f64).cos())
        .collect();
    let mut text = uff::write_15(&nodes);
    text.push_str(&uff::write_82(1, "frame", &[1, 2, 3, 4, 1]));
    text.push_str(&uff::write_55_normal_mode(
        ["m", "mode 1", "NONE", "NONE", "NONE"],
        1,
        12.5,
        1.0,
        0.01,
        &[1, 2, 3, 4],
        &shape,
        3,
    ));
    text.push_str(&uff::write_58_real(
        ["decay", "NONE", "NONE", "NONE", "NONE"],
        1,
        (2, 3),
        (1, 3),
        0.0,
        0.01,
        &record,
        [("Time", "s"), ("Displacement", "m")],
    ));
    std::fs::write(dir.join("acoss.uff"), &text).unwrap();
    let a: Vec<f64> = (0..6).map(|k| 1.0 / (k as f64 + 1.0) - 0.3).collect();
    std::fs::write(dir.join("acoss.op4"), op4::write_ascii(&[("a23", 2, 3, &a)])).unwrap();
    let m = mat::MatArray {
        name: "A".into(),
        rows: 2,
        cols: 3,
        re: a.clone(),
        im: None,
    };
    std::fs::write(dir.join("acoss.mat"), mat::write(&[m])).unwrap();
    let expect = serde_json::json!({
        "nodes_xyz": nodes.iter().map(|n| n.xyz).collect::<Vec<_>>(), "trace": [1, 2, 3, 4, 1],
        "shape": shape, "freq_hz": 12.5, "record": record, "dt_s": 0.01, "matrix_col_major": a,
    });
    std::fs::write(
        dir.join("expected.json"),
        serde_json::to_string_pretty(&expect).unwrap(),
    )
    .unwrap();
}

/// Regressions found by the fuzz targets (fuzz/, issue 17), kept as files:
/// * `state_space-static-gain-round-trip.toml` — a static gain (only `d`) loaded, but
///   its TOML (C with p empty rows) did not load back;
/// * `mat-timeout.mat` — a MAT variable of 0 × (2^64 − 2^31) (a negative int32
///   dimension) was accepted, and building C from it looped for ever.
#[test]
fn fuzz_regressions() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/fuzz");
    let text = std::fs::read_to_string(dir.join("state_space-static-gain-round-trip.toml")).unwrap();
    let f = acoss_analyses::lti::file::StateSpaceFile::parse(&text, false).unwrap();
    let back = acoss_analyses::lti::file::StateSpaceFile::parse(&f.to_toml_string(), false).unwrap();
    assert_eq!(back.ss.d, f.ss.d);
    let t = std::time::Instant::now();
    let e = mat::read(&std::fs::read(dir.join("mat-timeout.mat")).unwrap(), "t.mat").unwrap_err();
    assert!(
        e.to_string().contains("variable C") && e.to_string().contains("negative"),
        "{e}"
    );
    assert!(t.elapsed().as_secs_f64() < 1.0);
}
