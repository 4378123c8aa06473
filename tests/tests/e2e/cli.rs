//! Command-line behaviour: exit codes and messages for bad input, atomic outputs.

use acoss_tests::acoss;
use std::path::Path;

const GOOD: &str = r#"
name = "two-mode"
[[inputs]]
name = "u"
unit = "N"
[[outputs]]
name = "y"
unit = "m"
kind = "position"
[[modes]]
id = 1
omega_rad_per_s = 1.0
zeta = 0.01
b = [1.0]
c = [2.0]
[[modes]]
id = 2
omega_rad_per_s = 3.0
zeta = 0.02
b = [0.5]
c = [1.0]
"#;

fn write(dir: &Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.to_str().unwrap().to_string()
}

/// Runs `acoss model show FILE` and `acoss run fig-2-11 --model FILE` on a bad file:
/// both exit 2 with one message naming the file and the field.
fn assert_rejected(text: &str, field: &str) {
    let dir = tempfile::tempdir().unwrap();
    let f = write(dir.path(), "bad.toml", text);
    for args in [
        vec!["model", "show", &f],
        vec!["run", "fig-2-11", "--model", &f, "--out", dir.path().to_str().unwrap()],
    ] {
        let r = acoss(&args);
        assert_eq!(r.code, 2, "{args:?}: {}", r.stderr);
        assert!(r.stderr.contains(&f), "file not named: {}", r.stderr);
        assert!(r.stderr.contains(field), "field `{field}` not named: {}", r.stderr);
        assert_eq!(r.stderr.trim().lines().count(), 1, "one message: {}", r.stderr);
        assert!(!dir.path().join("fig-2-11.rrd").exists(), "no output on bad input");
    }
}

#[test]
fn good_model_runs() {
    let dir = tempfile::tempdir().unwrap();
    let f = write(dir.path(), "good.toml", GOOD);
    let r = acoss(&["model", "show", &f]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert!(r.stdout.contains("2 modes"));
    let r = acoss(&["run", "fig-2-11", "--model", &f, "--out", dir.path().to_str().unwrap()]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("fig-2-11.json")).unwrap()).unwrap();
    assert_eq!(j["model"]["source"], f.as_str());
}

#[test]
fn bad_syntax() {
    assert_rejected(&GOOD.replace("zeta = 0.02", "zeta = = 0.02"), "line");
}

#[test]
fn wrong_b_length() {
    assert_rejected(&GOOD.replace("b = [0.5]", "b = [0.5, 0.1]"), "modes[1] (id 2).b");
}

#[test]
fn wrong_c_length() {
    assert_rejected(&GOOD.replace("c = [2.0]", "c = []"), "modes[0] (id 1).c");
}

#[test]
fn nan_value() {
    assert_rejected(&GOOD.replace("zeta = 0.02", "zeta = nan"), "modes[1] (id 2).zeta");
}

#[test]
fn negative_frequency() {
    assert_rejected(
        &GOOD.replace("omega_rad_per_s = 3.0", "omega_rad_per_s = -3.0"),
        "modes[1] (id 2).omega_rad_per_s",
    );
}

#[test]
fn negative_damping() {
    assert_rejected(&GOOD.replace("zeta = 0.01", "zeta = -0.01"), "modes[0] (id 1).zeta");
}

#[test]
fn wrong_type() {
    assert_rejected(&GOOD.replace("zeta = 0.01", "zeta = \"light\""), "modes[0].zeta");
}

#[test]
fn json_model_with_nan() {
    let dir = tempfile::tempdir().unwrap();
    let f = write(
        dir.path(),
        "bad.json",
        r#"{"name":"x","inputs":[{"name":"u"}],"outputs":[{"name":"y","kind":"position"}],"modes":[{"id":1,"omega_rad_per_s":1.0,"zeta":NaN,"b":[1.0],"c":[1.0]}]}"#,
    );
    let r = acoss(&["model", "show", &f]);
    assert_eq!(r.code, 2);
    assert!(r.stderr.contains(&f) && r.stderr.contains("NaN"), "{}", r.stderr);
}

#[test]
fn missing_file() {
    let r = acoss(&["model", "show", "/nonexistent/model.toml"]);
    assert_eq!(r.code, 2);
    assert!(r.stderr.contains("/nonexistent/model.toml"));
}

#[test]
fn unknown_and_impossible_ids() {
    let r = acoss(&["run", "fig-9-99"]);
    assert_eq!(r.code, 2);
    assert!(r.stderr.contains("fig-9-99"));
    let r = acoss(&["run", "fig-2-2"]);
    assert_eq!(r.code, 2);
    assert!(r.stderr.contains("not possible"));
    let r = acoss(&["table", "fig-3-8"]);
    assert_eq!(r.code, 2);
}

#[test]
fn model_too_small_for_figure() {
    // fig-2-8c plots G_33; a one-output model cannot give it.
    let dir = tempfile::tempdir().unwrap();
    let f = write(dir.path(), "siso.toml", GOOD);
    let r = acoss(&["run", "fig-2-8c", "--model", &f, "--out", dir.path().to_str().unwrap()]);
    assert_eq!(r.code, 2, "{}", r.stderr);
    assert!(r.stderr.contains(&f));
}

#[test]
fn failed_run_keeps_previous_good_files() {
    // Write a good recording, then fail a run into the same directory: the good files are
    // untouched and no temporary files remain.
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().to_str().unwrap();
    assert_eq!(acoss(&["run", "fig-2-11", "--out", out]).code, 0);
    let before = std::fs::read(dir.path().join("fig-2-11.rrd")).unwrap();
    let bad = write(dir.path(), "bad.toml", &GOOD.replace("zeta = 0.01", "zeta = -1"));
    assert_eq!(acoss(&["run", "fig-2-11", "--model", &bad, "--out", out]).code, 2);
    assert_eq!(std::fs::read(dir.path().join("fig-2-11.rrd")).unwrap(), before);
    for e in std::fs::read_dir(dir.path()).unwrap() {
        assert!(!e.unwrap().file_name().to_string_lossy().contains(".tmp-"));
    }
}

#[test]
fn list_and_help() {
    let r = acoss(&["list"]);
    assert_eq!(r.code, 0);
    assert!(r.stdout.contains("fig-3-8") && r.stdout.contains("table-3-2"));
    let r = acoss(&["--help"]);
    assert_eq!(r.code, 0);
    assert!(r.stdout.contains("reproduce"));
    let r = acoss(&["frobnicate"]);
    assert_eq!(r.code, 2);
}

#[test]
fn readme_reproduction_table_matches_catalogue() {
    // The README's reproduction table is `acoss list --format md`, verbatim.
    let r = acoss(&["list", "--format", "md"]);
    assert_eq!(r.code, 0);
    let readme = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../README.md")).unwrap();
    assert!(
        readme.contains(r.stdout.trim_end()),
        "README reproduction table is out of date; paste `acoss list --format md`"
    );
}
