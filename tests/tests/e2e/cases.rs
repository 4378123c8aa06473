//! CASES through the command line: the identification table with the specified columns,
//! the recordings (animated mode shapes, time series) read back, a user's structure file,
//! the closed-loop record, and bad input.

use acoss_tests::{acoss, num, run_json};
use acoss_viz::readback::summarize;

/// `acoss table cases-id --format csv`: the specified header, one row per flexible mode in
/// frequency order, acoss within 0.1 % (frequency) and 10 % (damping) of the truth columns
/// (issue targets), the paper's printed columns verbatim from the paper's table.
#[test]
fn cases_id_table_has_the_specified_columns() {
    let r = acoss(&["table", "cases-id", "--format", "csv"]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let mut lines = r.stdout.lines();
    assert_eq!(
        lines.next().unwrap(),
        "mode,freq_true_hz,freq_paper_hz,freq_acoss_hz,damp_true_pct,damp_paper_pct,damp_acoss_pct"
    );
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse::<f64>().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 8);
    // Printed: SYSTEM IDENTIFICATION RESULTS (paper's identified values).
    let paper_f = [0.033, 0.034, 0.165, 0.431, 0.441, 1.412, 1.543, 2.743];
    let paper_z = [1.674, 1.013, 0.667, 0.463, 0.297, 0.501, 0.482, 0.540];
    let mut prev = 0.0;
    for (k, row) in rows.iter().enumerate() {
        assert_eq!(row[0] as usize, k + 1);
        assert!(row[1] > prev, "frequency order");
        prev = row[1];
        assert_eq!(row[2], paper_f[k]);
        assert_eq!(row[5], paper_z[k]);
        assert!(
            (row[3] / row[1] - 1.0).abs() < 1e-3,
            "mode {}: {} vs {}",
            k + 1,
            row[3],
            row[1]
        );
        assert!(
            (row[6] / row[4] - 1.0).abs() < 0.1,
            "mode {}: {} vs {}",
            k + 1,
            row[6],
            row[4]
        );
        assert_eq!(row[4], 0.5);
    }
}

/// `cases-modes`: one entity per mode animated on the `phase_deg` timeline, stations and the
/// base box, a blueprint with a 3-D view per mode; PNG and CSV beside it.
#[test]
fn mode_shape_recording_is_animated() {
    let dir = tempfile::tempdir().unwrap();
    let j = run_json("cases-modes", dir.path());
    let modes = j["headline"]["modes"].as_array().unwrap();
    assert_eq!(modes.len(), 8);
    for m in modes {
        assert!(num(&m["rel_dev"]).abs() < 0.05, "{m}");
        assert!(num(&m["display_scale"]) > 0.0);
    }
    for ext in ["png", "csv"] {
        assert!(dir.path().join(format!("cases-modes.{ext}")).exists());
    }
    let s = summarize(&std::fs::read(dir.path().join("cases-modes.rrd")).unwrap()).unwrap();
    assert_eq!(s.recordings, 1);
    assert!(s.blueprints >= 1 && s.blueprint_activated);
    for k in 1..=8 {
        let shape = s.entities.get(&format!("/mode_{k}/shape")).expect("shape entity");
        assert!(shape.iter().any(|c| c.contains("LineStrips3D")), "{shape:?}");
        assert!(s.entities.contains_key(&format!("/mode_{k}/targets")));
        assert!(s.entities.contains_key(&format!("/mode_{k}/stations")));
        assert!(s.entities.contains_key(&format!("/mode_{k}/base")));
    }
    let views = s.blueprint_entities.keys().filter(|k| k.starts_with("/view/")).count();
    assert!(views >= 9, "{views} blueprint view entities");
}

/// A user's structure file drives the same viewer; a malformed one exits 2 naming the file
/// and the field.
#[test]
fn user_structure_file_and_bad_input() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("truss.toml");
    let text = r#"
schema = "acoss-structure-modes/1"
name = "three-node truss"
nodes = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0]]
lines = [[0, 1, 2]]
[[points]]
label = "tip"
node = 2
kind = "sensor"
[[modes]]
label = "first bending"
freq_hz = 3.5
shape = [[0.0, 0.0, 0.0], [0.0, 0.0, 0.4], [0.0, 0.0, 1.0]]
[[modes]]
label = "second bending"
freq_hz = 20.0
shape = [[0.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 0.0, 0.6]]
"#;
    std::fs::write(&file, text).unwrap();
    let out = dir.path().join("out");
    let r = acoss(&[
        "run",
        "cases-modes",
        "--model",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("cases-modes.json")).unwrap()).unwrap();
    assert_eq!(j["headline"]["modes"].as_array().unwrap().len(), 2);
    let s = summarize(&std::fs::read(out.join("cases-modes.rrd")).unwrap()).unwrap();
    assert!(s.entities.contains_key("/mode_2/shape") && !s.entities.contains_key("/mode_3/shape"));

    let bad = dir.path().join("bad.toml");
    std::fs::write(
        &bad,
        text.replace("[0.0, 0.0, -1.0], [0.0, 0.0, 0.6]]", "[0.0, 0.0, -1.0]]"),
    )
    .unwrap();
    let out2 = dir.path().join("out2");
    let r = acoss(&[
        "run",
        "cases-modes",
        "--model",
        bad.to_str().unwrap(),
        "--out",
        out2.to_str().unwrap(),
    ]);
    assert_eq!(r.code, 2, "{}", r.stderr);
    assert!(
        r.stderr.contains("bad.toml") && r.stderr.contains("modes[1].shape"),
        "{}",
        r.stderr
    );
    assert!(!out2.join("cases-modes.rrd").exists());
    // A structure file where a modal model is needed.
    let r = acoss(&[
        "run",
        "fig-3-8",
        "--model",
        file.to_str().unwrap(),
        "--out",
        out2.to_str().unwrap(),
    ]);
    assert_eq!(r.code, 2, "{}", r.stderr);
    assert!(r.stderr.contains("truss.toml"), "{}", r.stderr);
    // A negative regulator weight.
    let r = acoss(&[
        "run",
        "cases-closed-loop",
        "--lqr-weight",
        "-1",
        "--out",
        out2.to_str().unwrap(),
    ]);
    assert_eq!(r.code, 2, "{}", r.stderr);
    assert!(r.stderr.contains("--lqr-weight"), "{}", r.stderr);
    // An odd ERA order.
    let r = acoss(&["table", "cases-id", "--era-order", "3"]);
    assert_eq!(r.code, 2, "{}", r.stderr);
    assert!(r.stderr.contains("--era-order = 3"), "{}", r.stderr);
}

/// `cases-closed-loop`: time series on a `time` timeline, the time-to-damp record at least
/// 5× faster closed loop (issue acceptance; the paper: about 10×, 5 % damping).
#[test]
fn closed_loop_record_and_timeline() {
    let dir = tempfile::tempdir().unwrap();
    let j = run_json("cases-closed-loop", dir.path());
    let h = &j["headline"];
    assert!(num(&h["speedup"]) >= 5.0, "{h}");
    assert!(num(&h["zeta_equivalent_closed"]) > 0.03, "{h}");
    assert!(num(&h["saturated_fraction"]) < 0.05);
    assert_eq!(num(&j["comparison"]["paper_speedup"]), 10.0);
    let s = summarize(&std::fs::read(dir.path().join("cases-closed-loop.rrd")).unwrap()).unwrap();
    let tip: Vec<_> = s.entities.keys().filter(|k| k.contains("/series/tip_")).collect();
    assert_eq!(tip.len(), 2, "{:?}", s.entities.keys().collect::<Vec<_>>());
    for k in tip {
        assert!(
            s.entities[k].iter().any(|c| c.contains("Scalars")),
            "{:?}",
            s.entities[k]
        );
    }
}

/// The sine-dwell, ERA and impulse records carry the comparison with the paper.
#[test]
fn dwell_era_and_impulse_records() {
    let dir = tempfile::tempdir().unwrap();
    let j = run_json("cases-sine-dwell-8", dir.path());
    assert_eq!(num(&j["comparison"]["paper_damping_pct"]), 0.540);
    // The paper's 'EFFECTS OF QUANTIZATION' chart (mode 8, mid torque wheel, mid-boom
    // target): about 4 mm peak-to-peak in about 0.2 mm steps. Not imposed anywhere: it
    // follows from the paper's range rule (6 × the peak of the tests, whose largest optical
    // response the deflection budget holds at 1/6 m) and 12-bit converters. Read off a
    // chart, so a factor of 2 either way.
    let q = &j["comparison"]["quantisation_chart"];
    let step = num(&q["quantisation_step_m"]);
    let pp = num(&q["peak_to_peak_m"]);
    assert!((1e-4..4e-4).contains(&step), "{q}");
    assert!((2e-3 / 2.0..8e-3).contains(&pp), "{q}");
    assert!(num(&j["headline"]["zeta_rel_err"]).abs() < 0.1);
    let e = run_json("cases-era", dir.path());
    let modes = e["headline"].as_array().unwrap();
    assert_eq!(modes.len(), 8);
    for m in modes {
        assert!(num(&m["mac"]) > 0.98, "{m}");
    }
    let i = run_json("cases-impulse", dir.path());
    // The paper: above 1 cm "for over 1,000 s"; the stand-in's lighter response drops
    // below 1 cm earlier, but not before 700 s (a 1 N·s impulse on a 0.5 % damped
    // 0.033 Hz mode: peak ≈ 2.4 cm, e-folding time 960 s).
    let t1 = num(&i["headline"]["last_above_1cm_s"]);
    assert!(t1 > 700.0 && t1 < 1100.0, "{t1}");
}
