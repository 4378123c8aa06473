//! Recordings read back with the Rerun SDK's decoder, PNGs decoded, CSVs parsed: what a
//! reviewer or a script opening the files would find.

use acoss_tests::{acoss, num, run_json};
use acoss_viz::readback::{TableColumn, points2d, summarize, table, texts};
use std::path::Path;

/// Parses a CSV written by acoss (fields quoted only when they contain `,"\n`).
fn parse_csv(text: &str) -> (Vec<String>, Vec<Vec<String>>) {
    let split = |line: &str| -> Vec<String> {
        let mut out = Vec::new();
        let mut cur = String::new();
        let mut quoted = false;
        let mut chars = line.chars().peekable();
        while let Some(c) = chars.next() {
            match (c, quoted) {
                ('"', true) if chars.peek() == Some(&'"') => {
                    cur.push('"');
                    chars.next();
                }
                ('"', _) => quoted = !quoted,
                (',', false) => out.push(std::mem::take(&mut cur)),
                (c, _) => cur.push(c),
            }
        }
        out.push(cur);
        out
    };
    let mut lines = text.lines();
    let header = split(lines.next().expect("header"));
    let rows = lines.map(split).collect();
    (header, rows)
}

/// The recording's `/table` equals the CSV: same column names in order, numbers to 1e-6
/// relative (the recording stores f64, the CSV the shortest round trip, so they are in fact
/// equal), text identical, gaps where the CSV is empty.
fn assert_table_matches_csv(dir: &Path, id: &str) {
    let rrd = std::fs::read(dir.join(format!("{id}.rrd"))).unwrap();
    let csv = std::fs::read_to_string(dir.join(format!("{id}.csv"))).unwrap();
    let (header, rows) = parse_csv(&csv);
    let t = table(&rrd, "/table").unwrap_or_else(|e| panic!("{id}: {e}"));
    let mut names: Vec<&str> = t.iter().map(|c| c.0.as_str()).collect();
    let mut sorted_header: Vec<&str> = header.iter().map(String::as_str).collect();
    names.sort();
    sorted_header.sort();
    assert_eq!(names, sorted_header, "{id}: column names");
    for (name, col) in &t {
        let k = header.iter().position(|h| h == name).expect("column in the CSV");
        match col {
            TableColumn::Num(v) => {
                assert_eq!(v.len(), rows.len(), "{id}.{name}: rows");
                for (i, (x, row)) in v.iter().zip(&rows).enumerate() {
                    let cell = &row[k];
                    match x {
                        None => assert!(cell.is_empty(), "{id}.{name}[{i}]: gap vs `{cell}`"),
                        Some(x) => {
                            let c: f64 = cell.parse().unwrap_or_else(|_| panic!("{id}.{name}[{i}]: `{cell}`"));
                            assert!(
                                (x - c).abs() <= 1e-6 * c.abs().max(1e-300) || x == &c,
                                "{id}.{name}[{i}]: rrd {x} vs csv {c}"
                            );
                        }
                    }
                }
            }
            TableColumn::Text(v) => {
                let csv_col: Vec<&str> = rows.iter().map(|r| r[k].as_str()).collect();
                assert_eq!(v.iter().map(String::as_str).collect::<Vec<_>>(), csv_col, "{id}.{name}");
            }
        }
    }
}

#[test]
fn sigma_recording_has_blueprint_data_and_named_curves() {
    let dir = tempfile::tempdir().unwrap();
    let j = run_json("fig-3-8", dir.path());
    let bytes = std::fs::read(dir.path().join("fig-3-8.rrd")).unwrap();
    let s = summarize(&bytes).unwrap();
    assert_eq!(s.recordings, 1);
    assert_eq!(s.blueprints, 1);
    assert!(s.blueprint_activated, "the blueprint must open with the recording");
    for e in [
        "/about",
        "/table",
        "/sigma/data",
        "/sigma/data/curves/sigma_1_db",
        "/sigma/data/curves/sigma_3_db",
        "/sigma/data/curves/sqrt_r_over_u_ts1_db",
        "/sigma/data/values/sigma_1_db",
        "/sigma/data/marks/points",
        "/sigma/axes/ticks",
        "/sigma/axes/legend/labels",
        "/sigma/axes/marks/labels",
    ] {
        assert!(
            s.entities.contains_key(e),
            "missing {e}: {:?}",
            s.entities.keys().collect::<Vec<_>>()
        );
    }
    let bp: Vec<String> = s
        .blueprint_entities
        .iter()
        .flat_map(|(k, v)| v.iter().map(move |c| format!("{k} {c}")))
        .collect();
    for prop in ["VisualBounds2D", "Background", "DataframeQuery", "viewport"] {
        assert!(bp.iter().any(|x| x.contains(prop)), "blueprint lacks {prop}: {bp:?}");
    }
    // The curve is logged in (log₁₀ ω, dB): the first sample is ω = 0.1 rad/s.
    let csv = std::fs::read_to_string(dir.path().join("fig-3-8.csv")).unwrap();
    let header = csv.lines().next().unwrap();
    assert_eq!(
        header,
        "omega_rad_per_s,sigma_1_db,sigma_2_db,sigma_3_db,sqrt_r_over_u_ts1_db,sqrt_r_over_u_ts2_db"
    );
    let n = j["inputs"]["grid"]["n_total_with_mode_frequencies"].as_u64().unwrap() as usize;
    assert_eq!(csv.lines().count(), n + 1);
    let first: Vec<f64> = csv
        .lines()
        .nth(1)
        .unwrap()
        .split(',')
        .map(|v| v.parse().unwrap())
        .collect();
    let pts = points2d(&bytes, "/sigma/data/values/sigma_1_db").unwrap();
    assert!((pts[0].0[0] as f64 - first[0].log10()).abs() < 1e-6, "{:?}", pts[0]);
    assert!(
        (pts[0].0[1] as f64 - first[1]).abs() < 1e-4 * first[1].abs(),
        "{:?}",
        pts[0]
    );
    assert!(
        pts[0].1.as_deref().unwrap_or("").contains("rad/s"),
        "hover names the unit: {:?}",
        pts[0].1
    );
    // Mode 9's mark says what it is on hover.
    let marks = points2d(&bytes, "/sigma/data/marks/points").unwrap();
    assert!(marks.iter().any(|m| {
        m.1.as_deref()
            .is_some_and(|h| h.starts_with("mode 9:") && h.contains("ζ"))
    }));
    let img = image::open(dir.path().join("fig-3-8.png")).unwrap();
    assert!(img.width() >= 1000 && img.height() >= 600);
}

#[test]
fn pole_zero_map_is_in_the_s_plane_with_equal_scales() {
    let dir = tempfile::tempdir().unwrap();
    run_json("fig-6-12", dir.path());
    let bytes = std::fs::read(dir.path().join("fig-6-12.rrd")).unwrap();
    // Mode 9 of acoss2-advanced: ω = 1.9936 rad/s, ζ = 0.005 → −ζω ± jω√(1−ζ²).
    let models = acoss::context::embedded("acoss2-advanced").unwrap();
    let m9 = models.model.mode(9).unwrap();
    let (w, z) = (m9.omega_rad_per_s, m9.zeta);
    let (re, im) = (-z * w, w * (1.0 - z * z).sqrt());
    let poles = points2d(&bytes, "/splane/data/sets/open_loop_poles").unwrap();
    for sign in [1.0, -1.0] {
        let hit = poles
            .iter()
            .find(|(p, _)| ((p[0] as f64 - re) / re).abs() < 1e-6 && ((p[1] as f64 - sign * im) / im).abs() < 1e-6);
        let (_, hover) = hit.unwrap_or_else(|| panic!("pole {re} {:+}j not found", sign * im));
        let h = hover.as_deref().unwrap();
        assert!(h.contains("mode 9") && h.contains("ζ = 0.005"), "{h}");
    }
    // Equal aspect: the data transform scales x and y by the same amount (y flipped).
    let scene = acoss_tests::scene_of("fig-6-12");
    let acoss_viz::scene::View::Plot(p) = &scene.views[0] else {
        panic!("a 2-D view")
    };
    assert!((p.map.bx + p.map.by).abs() <= 1e-9 * p.map.bx.abs(), "{:?}", p.map);
}

#[test]
fn time_histories_are_on_the_time_timeline() {
    let dir = tempfile::tempdir().unwrap();
    run_json("cases-impulse", dir.path());
    let s = summarize(&std::fs::read(dir.path().join("cases-impulse.rrd")).unwrap()).unwrap();
    let series: Vec<&String> = s.entities.keys().filter(|k| k.contains("/series/")).collect();
    assert!(series.iter().any(|k| k.ends_with("/tip_m")), "{series:?}");
    for k in &series {
        assert!(
            s.entities[*k]
                .iter()
                .any(|c| c.contains("Scalar") || c.contains("scalars") || c.contains("Series")),
            "{k}"
        );
    }
    assert!(s.timelines.contains("time"), "{:?}", s.timelines);
    let scene = acoss_tests::scene_of("cases-impulse");
    assert_eq!(scene.time.timeline.as_deref(), Some("time"));
}

#[test]
fn same_command_gives_same_data() {
    // Deterministic: CSV and PNG are byte-identical across runs, the JSON too but for the
    // checksum of the .rrd in its manifest (the .rrd embeds the SDK's per-message row ids
    // and timestamps, so only its content is comparable).
    let a = tempfile::tempdir().unwrap();
    let b = tempfile::tempdir().unwrap();
    run_json("fig-5-2", a.path());
    run_json("fig-5-2", b.path());
    for ext in ["csv", "png"] {
        let x = std::fs::read(a.path().join(format!("fig-5-2.{ext}"))).unwrap();
        let y = std::fs::read(b.path().join(format!("fig-5-2.{ext}"))).unwrap();
        assert!(x == y, "{ext} differs between runs");
    }
    // The JSON is identical but for its manifest's checksum of the .rrd and its timing.
    let json = |d: &std::path::Path| -> serde_json::Value {
        let mut v: serde_json::Value = serde_json::from_slice(&std::fs::read(d.join("fig-5-2.json")).unwrap()).unwrap();
        v["files"]["fig-5-2.rrd"] = serde_json::Value::Null;
        // ... and the time the analysis took.
        v["timing"] = serde_json::Value::Null;
        v
    };
    assert_eq!(json(a.path()), json(b.path()), "json differs between runs");
    let sa = summarize(&std::fs::read(a.path().join("fig-5-2.rrd")).unwrap()).unwrap();
    let sb = summarize(&std::fs::read(b.path().join("fig-5-2.rrd")).unwrap()).unwrap();
    assert_eq!(sa, sb);
}

/// The runnable ids, in groups that each run in one test (no test over a minute on two
/// cores): every Monte Carlo alone (it shares its run with its acceptance test in
/// `mle_acceptance` or `ocm_acceptance`, `acoss_analyses::memo`), the operator items by
/// plant (they share an experiment), the rest by family.
const GROUPS: &[&[&str]] = &[
    &["ocm-identify-monte-carlo"],
    &["ident-monte-carlo-roll"],
    &["ident-monte-carlo-rigid"],
    &["ident-monte-carlo", "ident-add-one-mode"],
    &[
        "ocm-table-1",
        "ocm-fig-5",
        "ocm-identify-k-s",
        "ocm-table-3",
        "ocm-table-3-map",
    ],
    &[
        "ocm-table-2",
        "ocm-fig-6",
        "ocm-identify-k-s2",
        "ocm-table-4",
        "ocm-table-4-map",
        "ocm-identifiability",
        "ocm-table-5",
    ],
    &["cases-"],
    &["fig-2-", "fig-3-", "table-3-2"],
    &["fig-4-", "likelihood-"],
    &["fig-5-", "errors-", "fig-6-3", "table-6-"],
    &["fig-6-", "nyquist-", "lqg-"],
];

/// The ids of group `g`: the entries named, and the runnable ids starting with a name
/// that ends in `-`, not claimed by an earlier group.
fn group_ids(g: usize) -> Vec<String> {
    let runnable: Vec<String> = acoss::catalog::entries()
        .into_iter()
        .filter(|e| e.runnable())
        .map(|e| e.id.to_string())
        .collect();
    let claims = |k: usize, id: &str| {
        GROUPS[k]
            .iter()
            .any(|n| if n.ends_with('-') { id.starts_with(n) } else { id == *n })
    };
    runnable
        .into_iter()
        .filter(|id| claims(g, id) && (0..g).all(|k| !claims(k, id)))
        .collect()
}

#[test]
fn every_runnable_id_is_in_one_group_and_the_index_lists_every_item() {
    let mut all: Vec<String> = (0..GROUPS.len()).flat_map(group_ids).collect();
    let n = all.len();
    all.sort();
    all.dedup();
    assert_eq!(all.len(), n, "an id in two groups");
    let list = acoss(&["list"]);
    let runnable: Vec<&str> = list
        .stdout
        .lines()
        .filter(|l| !l.contains("not possible"))
        .map(|l| l.split_whitespace().next().unwrap())
        .collect();
    for id in &runnable {
        assert!(
            all.iter().any(|a| a == id),
            "{id} is in no group of the reproduction tests"
        );
    }
    assert_eq!(all.len(), runnable.len());
    // The index lists every catalogue item, runnable or not, with or without files.
    let dir = tempfile::tempdir().unwrap();
    acoss::cmd::reproduce::write_index(dir.path(), None).unwrap();
    let index = std::fs::read_to_string(dir.path().join("index.html")).unwrap();
    for line in list.stdout.lines() {
        let id = line.split_whitespace().next().unwrap();
        assert!(index.contains(&format!("id=\"{id}\"")), "{id} not in index.html");
    }
}

/// Group `g` of the reproduction: every file of each id exists; a figure's recording
/// carries its CSV as data and shows only text the viewer's fonts draw; its JSON records
/// the time its analysis took; no temporary file is left.
fn reproduce_group(g: usize) {
    let ids = group_ids(g);
    assert!(!ids.is_empty(), "group {g} is empty");
    let dir = tempfile::tempdir().unwrap();
    let mut args = vec!["run"];
    args.extend(ids.iter().map(String::as_str));
    args.extend(["--out", dir.path().to_str().unwrap()]);
    let r = acoss(&args);
    assert_eq!(r.code, 0, "{}", r.stderr);
    for id in &ids {
        let e = acoss::catalog::find(id).unwrap();
        let figure = e.kind == acoss::catalog::Kind::Figure;
        let exts: &[&str] = if figure {
            &["rrd", "png", "csv", "json"]
        } else {
            &["md", "csv", "json"]
        };
        for ext in exts {
            assert!(dir.path().join(format!("{id}.{ext}")).exists(), "{id}.{ext} missing");
        }
        let j: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.path().join(format!("{id}.json"))).unwrap()).unwrap();
        assert!(num(&j["timing"]["wall_s"]) >= 0.0, "{id}: timing");
        if figure {
            assert_table_matches_csv(dir.path(), id);
            let bytes = std::fs::read(dir.path().join(format!("{id}.rrd"))).unwrap();
            for t in texts(&bytes).unwrap() {
                let bad = acoss_viz::glyphs::undrawable(&t);
                assert!(bad.is_empty(), "{id}: {bad:?} in `{t}`");
            }
            let png = image::open(dir.path().join(format!("{id}.png"))).unwrap();
            assert!(png.width() > 500, "{id}");
        }
    }
    for e in std::fs::read_dir(dir.path()).unwrap() {
        let name = e.unwrap().file_name().into_string().unwrap();
        assert!(
            !name.contains(".tmp-") && !name.starts_with(".acoss-s"),
            "leftover {name}"
        );
    }
    if ids.iter().any(|i| i == "fig-3-9") {
        let j: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.path().join("fig-3-9.json")).unwrap()).unwrap();
        assert!(num(&j["headline"]["sigma1_max_db"]) < 0.0);
    }
}

#[test]
fn reproduce_ocm_monte_carlo() {
    reproduce_group(0);
}
#[test]
fn reproduce_ident_monte_carlo_roll() {
    reproduce_group(1);
}
#[test]
fn reproduce_ident_monte_carlo_rigid() {
    reproduce_group(2);
}
#[test]
fn reproduce_ident_monte_carlo_advanced_and_add_one_mode() {
    reproduce_group(3);
}
#[test]
fn reproduce_ocm_k_s() {
    reproduce_group(4);
}
#[test]
fn reproduce_ocm_k_s2() {
    reproduce_group(5);
}
#[test]
fn reproduce_cases() {
    reproduce_group(6);
}
#[test]
fn reproduce_sections_2_and_3() {
    reproduce_group(7);
}
#[test]
fn reproduce_likelihood() {
    reproduce_group(8);
}
#[test]
fn reproduce_identifiability() {
    reproduce_group(9);
}
#[test]
fn reproduce_control() {
    reproduce_group(10);
}

/// `acoss reproduce` itself: the index, the slowest-ten table, the timing of each record.
#[test]
fn reproduce_writes_the_index_and_the_slowest_table() {
    let dir = tempfile::tempdir().unwrap();
    let r = acoss(&["reproduce", "--only", "fig-3-", "--out", dir.path().to_str().unwrap()]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert!(
        r.stdout.contains("slowest") && r.stdout.contains("wall clock"),
        "{}",
        r.stdout
    );
    let index = std::fs::read_to_string(dir.path().join("index.html")).unwrap();
    assert!(
        index.contains("id=\"fig-3-8\"") && index.contains("analysis "),
        "the index shows each time"
    );
}
