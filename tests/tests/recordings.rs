//! Recordings read back with the Rerun SDK's decoder, PNGs decoded, CSVs parsed: what a
//! reviewer or a script opening the files would find.

use acoss_tests::{acoss, run_json};
use acoss_viz::readback::summarize;

#[test]
fn sigma_recording_has_blueprint_and_named_curves() {
    let dir = tempfile::tempdir().unwrap();
    let j = run_json("fig-3-8", dir.path());
    let bytes = std::fs::read(dir.path().join("fig-3-8.rrd")).unwrap();
    let s = summarize(&bytes).unwrap();
    assert_eq!(s.recordings, 1);
    assert_eq!(s.blueprints, 1);
    assert!(s.blueprint_activated, "the blueprint must open with the recording");
    for e in [
        "/description",
        "/panels/sigma/curves/sigma_1_db",
        "/panels/sigma/curves/sigma_3_db",
        "/panels/sigma/curves/sqrt_r_over_u_ts1_db",
        "/panels/sigma/curves/sqrt_r_over_u_ts2_db",
        "/panels/sigma/grid/tick_labels",
        "/panels/sigma/legend/labels",
        "/panels/sigma/markers/labels",
    ] {
        assert!(
            s.entities.contains_key(e),
            "missing {e}: {:?}",
            s.entities.keys().collect::<Vec<_>>()
        );
    }
    assert!(s.entities["/description"].iter().any(|c| c.contains("text")));
    // The blueprint frames the 2-D view (VisualBounds2D) and holds a text view.
    let bp: Vec<String> = s
        .blueprint_entities
        .iter()
        .flat_map(|(k, v)| v.iter().map(move |c| format!("{k} {c}")))
        .collect();
    assert!(bp.iter().any(|x| x.contains("VisualBounds2D")), "{bp:?}");
    assert!(bp.iter().any(|x| x.contains("viewport")));
    // CSV: x column with unit, one column per curve, one row per grid point.
    let csv = std::fs::read_to_string(dir.path().join("fig-3-8.csv")).unwrap();
    let header = csv.lines().next().unwrap();
    assert_eq!(
        header,
        "omega_rad_per_s,sigma_1_db,sigma_2_db,sigma_3_db,sqrt_r_over_u_ts1_db,sqrt_r_over_u_ts2_db"
    );
    let n = j["inputs"]["grid"]["n_total_with_mode_frequencies"].as_u64().unwrap() as usize;
    assert_eq!(csv.lines().count(), n + 1);
    // PNG decodes and is the documented size.
    let img = image::open(dir.path().join("fig-3-8.png")).unwrap();
    assert_eq!(img.width(), acoss_viz::PNG_WIDTH);
}

#[test]
fn bode_recording_has_two_panels() {
    let dir = tempfile::tempdir().unwrap();
    run_json("fig-2-8b", dir.path());
    let s = summarize(&std::fs::read(dir.path().join("fig-2-8b.rrd")).unwrap()).unwrap();
    assert!(s.entities.contains_key("/panels/magnitude/curves/g22_magnitude_db"));
    assert!(s.entities.contains_key("/panels/phase/curves/g22_phase_deg"));
}

#[test]
fn same_command_gives_same_data() {
    // Deterministic: CSV and JSON are byte-identical across runs (the .rrd embeds the
    // SDK's per-message row ids and timestamps, so only its content is comparable).
    let a = tempfile::tempdir().unwrap();
    let b = tempfile::tempdir().unwrap();
    run_json("fig-5-2", a.path());
    run_json("fig-5-2", b.path());
    for ext in ["csv", "json"] {
        let x = std::fs::read(a.path().join(format!("fig-5-2.{ext}"))).unwrap();
        let y = std::fs::read(b.path().join(format!("fig-5-2.{ext}"))).unwrap();
        assert!(x == y, "{ext} differs between runs");
    }
    let sa = summarize(&std::fs::read(a.path().join("fig-5-2.rrd")).unwrap()).unwrap();
    let sb = summarize(&std::fs::read(b.path().join("fig-5-2.rrd")).unwrap()).unwrap();
    assert_eq!(sa, sb);
}

#[test]
fn reproduce_writes_every_runnable_id() {
    let dir = tempfile::tempdir().unwrap();
    let r = acoss(&["reproduce", "--out", dir.path().to_str().unwrap()]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let list = acoss(&["list"]);
    for line in list.stdout.lines().filter(|l| !l.contains("not possible")) {
        let id = line.split_whitespace().next().unwrap();
        let kind = line.split_whitespace().nth(1).unwrap();
        let exts: &[&str] = if kind == "figure" {
            &["rrd", "png", "csv", "json"]
        } else {
            &["md", "csv", "json"]
        };
        for ext in exts {
            assert!(dir.path().join(format!("{id}.{ext}")).exists(), "{id}.{ext} missing");
        }
    }
    // No temporary files are left behind.
    for e in std::fs::read_dir(dir.path()).unwrap() {
        let name = e.unwrap().file_name().into_string().unwrap();
        assert!(!name.contains(".tmp-"), "leftover {name}");
    }
}
