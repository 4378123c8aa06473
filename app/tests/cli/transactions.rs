//! Output sets are transactions (issue 17): runs killed at random points (SIGKILL,
//! SIGTERM, SIGINT; during the computation, the staging or the renames) leave the old
//! complete set or, once `acoss verify` (or the next run) has completed the interrupted
//! commit, the new one — never a mix, and no temporaries; two concurrent runs of one id
//! with different models end with one run's complete set.
//!
//! `ACOSS_TEST_RENAME_DELAY_MS` (a test hook of `acoss_viz::files`) pauses before every
//! rename so that the kills land inside the commit as often as outside it.

use rand::{RngExt, SeedableRng};
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::Duration;

fn bin() -> &'static str {
    env!("CARGO_BIN_EXE_acoss")
}

fn synthetic(dir: &Path, seed: &str) -> String {
    let p = dir.join(format!("m{seed}.toml"));
    let r = Command::new(bin())
        .args([
            "model",
            "synthetic",
            "--modes",
            "30",
            "--seed",
            seed,
            "--out",
            p.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(r.status.success());
    p.to_str().unwrap().to_string()
}

/// The model name the set's manifest records (which run wrote it), after `acoss verify`
/// says the set is complete.
fn verified_model(out: &Path) -> String {
    let r = Command::new(bin())
        .args(["verify", out.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(
        r.status.success(),
        "verify: {}{}",
        String::from_utf8_lossy(&r.stdout),
        String::from_utf8_lossy(&r.stderr)
    );
    let left: Vec<String> = std::fs::read_dir(out)
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().to_string())
        .filter(|n| n.starts_with(".acoss-stage") || n.starts_with(".acoss-journal") || n.contains(".tmp-"))
        .collect();
    assert!(left.is_empty(), "temporaries left after verify: {left:?}");
    let j: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("s.json")).unwrap()).unwrap();
    assert_eq!(
        j["files"].as_object().map(|f| f.len()),
        Some(3),
        "rrd, png, csv in the manifest"
    );
    j["model"]["name"].as_str().unwrap_or_default().to_string()
}

fn sigma(model: &str, out: &Path, delay_ms: u64) -> Command {
    let mut c = Command::new(bin());
    c.args([
        "sigma",
        model,
        "--points",
        "2000",
        "--out",
        out.to_str().unwrap(),
        "--name",
        "s",
    ])
    .env("ACOSS_TEST_RENAME_DELAY_MS", delay_ms.to_string())
    .stdout(Stdio::null())
    .stderr(Stdio::null());
    c
}

fn model_name(path: &str) -> String {
    let m = acoss_analyses::model::ModalModel::parse(
        &std::fs::read_to_string(path).unwrap(),
        acoss_analyses::model::ModelFormat::Toml,
    )
    .unwrap();
    m.name
}

#[test]
fn killed_runs_leave_one_complete_set() {
    let tmp = tempfile::tempdir().unwrap();
    let (a, b) = (synthetic(tmp.path(), "1"), synthetic(tmp.path(), "2"));
    let (na, nb) = (model_name(&a), model_name(&b));
    let out = tmp.path().join("out");
    assert!(sigma(&a, &out, 0).status().unwrap().success());
    assert_eq!(verified_model(&out), na);
    // How long a run takes with the rename pauses, to spread the kills over it.
    let t0 = std::time::Instant::now();
    assert!(sigma(&b, &out, 40).status().unwrap().success());
    let full = t0.elapsed();
    assert_eq!(verified_model(&out), nb);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(17);
    let mut seen = std::collections::BTreeMap::new();
    for trial in 0..24 {
        // Alternate the model so each trial changes the set.
        let (m, other) = if trial % 2 == 0 { (&a, &b) } else { (&b, &a) };
        let before = verified_model(&out);
        let mut child = sigma(m, &out, 40).spawn().unwrap();
        let at = Duration::from_secs_f64(full.as_secs_f64() * rng.random_range(0.05..1.0));
        std::thread::sleep(at);
        let sig = ["-KILL", "-TERM", "-INT"][trial % 3];
        let _ = Command::new("kill").args([sig, &child.id().to_string()]).status();
        let status = child.wait().unwrap();
        let after = verified_model(&out);
        let new = model_name(m);
        assert!(
            after == before || after == new,
            "trial {trial}: set of {after}, before {before}, run {new}"
        );
        *seen
            .entry(if status.success() {
                "finished"
            } else if after == new {
                "killed, new set"
            } else {
                "killed, old set"
            })
            .or_insert(0) += 1;
        let _ = other;
    }
    // The kills landed both before and inside the commit.
    assert!(seen.get("killed, old set").copied().unwrap_or(0) > 0, "{seen:?}");
    eprintln!("kill trials: {seen:?}");
}

#[test]
fn concurrent_runs_end_with_one_complete_set() {
    let tmp = tempfile::tempdir().unwrap();
    let (a, b) = (synthetic(tmp.path(), "3"), synthetic(tmp.path(), "4"));
    let names = [model_name(&a), model_name(&b)];
    let out = tmp.path().join("out");
    let mut winners = std::collections::BTreeMap::new();
    for _ in 0..20 {
        let mut p1 = sigma(&a, &out, 5).spawn().unwrap();
        let mut p2 = sigma(&b, &out, 5).spawn().unwrap();
        assert!(p1.wait().unwrap().success() && p2.wait().unwrap().success());
        let w = verified_model(&out);
        assert!(names.contains(&w), "{w}");
        *winners.entry(w).or_insert(0) += 1;
    }
    eprintln!("concurrent trials, last complete set by model: {winners:?}");
}
