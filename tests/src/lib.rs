//! Helpers for the end-to-end tests: run the `acoss` command line in-process and capture
//! its output, exit code and files.
#![forbid(unsafe_code)]

use std::path::Path;

/// Result of one command-line run.
#[derive(Debug)]
pub struct RunOutput {
    /// Exit code (0, 1 or 2).
    pub code: i32,
    /// Standard output.
    pub stdout: String,
    /// Standard error.
    pub stderr: String,
}

/// Runs `acoss <args>` in-process.
pub fn acoss(args: &[&str]) -> RunOutput {
    let mut out = Vec::new();
    let mut err = Vec::new();
    let mut full = vec!["acoss"];
    full.extend_from_slice(args);
    let code = acoss::run_args(full, &mut out, &mut err);
    RunOutput {
        code,
        stdout: String::from_utf8_lossy(&out).into_owned(),
        stderr: String::from_utf8_lossy(&err).into_owned(),
    }
}

/// Runs `acoss run <id> --out <dir>` and returns the JSON record.
pub fn run_json(id: &str, dir: &Path) -> serde_json::Value {
    let r = acoss(&["run", id, "--out", dir.to_str().expect("utf-8 path")]);
    assert_eq!(r.code, 0, "acoss run {id}: {}", r.stderr);
    let text = std::fs::read_to_string(dir.join(format!("{id}.json"))).expect("json written");
    serde_json::from_str(&text).expect("valid JSON")
}

/// A JSON number.
pub fn num(v: &serde_json::Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

/// A JSON array of integers.
pub fn ids(v: &serde_json::Value) -> Vec<u64> {
    v.as_array()
        .unwrap_or_else(|| panic!("not an array: {v}"))
        .iter()
        .map(|x| x.as_u64().expect("integer"))
        .collect()
}

/// The scene acoss draws for catalogue entry `id` with the default options (layout, views,
/// transforms), for tests of the figure description itself.
pub fn scene_of(id: &str) -> acoss_viz::scene::Scene {
    let e = acoss::catalog::find(id).unwrap_or_else(|| panic!("no entry {id}"));
    let mut ctx = acoss::context::Ctx::new(acoss::context::AnalysisOptions::default()).expect("context");
    ctx.show_progress = false;
    match e.run(&ctx).unwrap_or_else(|err| panic!("{id}: {err:#}")) {
        acoss::catalog::Product::Figure(f) => {
            let meta = acoss_viz::Meta {
                id: &f.id,
                title: &f.title,
                about_md: &f.about_md,
            };
            acoss_viz::figure_scene(&meta, &f.figure, &f.json).expect("scene")
        }
        acoss::catalog::Product::Table(_) => panic!("{id} is a table"),
    }
}
