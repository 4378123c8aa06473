//! Every verb's `--help` ends with an example that works from a fresh checkout: run each
//! example line, in a scratch directory holding a copy of `examples/`, with the real
//! binary, and check it exits 0.

use std::path::Path;
use std::process::Command;

const VERBS: [&str; 11] = [
    "sigma",
    "bode",
    "pzmap",
    "nyquist",
    "lqg",
    "identifiability",
    "likelihood",
    "era",
    "modes",
    "simulate",
    "identify",
];

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        let p = e.path();
        if p.is_dir() {
            copy_dir(&p, &to.join(e.file_name()));
        } else {
            std::fs::copy(&p, to.join(e.file_name())).unwrap();
        }
    }
}

/// Words of a command line, with "double-quoted" words kept whole.
fn words(line: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut cur = String::new();
    let mut quoted = false;
    for ch in line.chars() {
        match ch {
            '"' => quoted = !quoted,
            c if c.is_whitespace() && !quoted => {
                if !cur.is_empty() {
                    out.push(std::mem::take(&mut cur));
                }
            }
            c => cur.push(c),
        }
    }
    if !cur.is_empty() {
        out.push(cur);
    }
    out
}

/// A scratch directory with copies of `examples/` and `tests/fixtures/`.
fn scratch(root: &Path) -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    copy_dir(&root.join("examples"), &dir.path().join("examples"));
    copy_dir(&root.join("tests/fixtures"), &dir.path().join("tests/fixtures"));
    dir
}

/// Runs every `acoss …` line after "Example" in `acoss <cmd…> --help`, in a scratch
/// directory, and checks one of them starts with `acoss <cmd…> `.
fn help_examples_run(cmd: &[&str]) {
    let bin = env!("CARGO_BIN_EXE_acoss");
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap();
    let dir = scratch(root);
    let shown = cmd.join(" ");
    let help = Command::new(bin).args(cmd).arg("--help").output().unwrap();
    assert!(help.status.success(), "{shown} --help");
    let text = String::from_utf8(help.stdout).unwrap();
    let tail = text
        .split("Example")
        .nth(1)
        .unwrap_or_else(|| panic!("`acoss {shown} --help` has no example:\n{text}"));
    let lines: Vec<&str> = tail
        .lines()
        .map(str::trim)
        .filter(|l| l.starts_with("acoss "))
        .collect();
    assert!(
        lines.iter().any(|l| l.starts_with(&format!("acoss {shown} "))),
        "{shown}: {lines:?}"
    );
    for line in lines {
        let args: Vec<String> = words(line).into_iter().skip(1).collect();
        let r = Command::new(bin).args(&args).current_dir(dir.path()).output().unwrap();
        assert!(
            r.status.success(),
            "`{line}` (from `acoss {shown} --help`) failed: {}",
            String::from_utf8_lossy(&r.stderr)
        );
    }
}

#[test]
fn every_verb_help_example_runs() {
    for verb in VERBS.iter().chain(&["inspect"]) {
        help_examples_run(&[verb]);
    }
}

/// Runs the first `sh` block of a README section, in order, in one scratch directory,
/// and returns the subcommands it used.
fn run_readme_block(heading: &str) -> std::collections::BTreeSet<String> {
    let bin = env!("CARGO_BIN_EXE_acoss");
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap();
    let readme = std::fs::read_to_string(root.join("README.md")).unwrap();
    let section = readme
        .split(heading)
        .nth(1)
        .unwrap_or_else(|| panic!("README has a `{heading}` section"));
    let block = section.split("```sh").nth(1).unwrap().split("```").next().unwrap();
    let dir = scratch(root);
    let mut verbs = std::collections::BTreeSet::new();
    for line in block
        .lines()
        .map(|l| l.split(" #").next().unwrap().trim())
        .filter(|l| !l.is_empty())
    {
        let args: Vec<String> = words(line).into_iter().skip(1).collect();
        verbs.insert(args[0].to_string());
        let r = Command::new(bin).args(&args).current_dir(dir.path()).output().unwrap();
        assert!(
            r.status.success(),
            "README `{line}` failed: {}",
            String::from_utf8_lossy(&r.stderr)
        );
    }
    verbs
}

/// The README's "Your own structure" examples run, in order, in one scratch directory.
#[test]
fn readme_own_structure_examples_run() {
    let verbs = run_readme_block("## Your own structure");
    // simulate and identify have their own section (readme_records_examples_run).
    for v in VERBS.iter().filter(|v| !matches!(**v, "simulate" | "identify")) {
        assert!(verbs.contains(*v), "the README has no example of `acoss {v}`");
    }
}

/// The README's "Files from other tools" examples run (fixtures copied into the scratch
/// directory), one per format at least.
#[test]
fn readme_files_from_other_tools_examples_run() {
    let verbs = run_readme_block("## Files from other tools");
    for v in ["inspect", "model", "modes", "era", "lqg"] {
        assert!(verbs.contains(v), "the README has no example of `acoss {v}`");
    }
}

/// The README's identification-from-records examples run: simulate, identify (output
/// error on a noisy TS2/rate record, one mode at a time on a noise-free one).
#[test]
fn readme_records_examples_run() {
    let verbs = run_readme_block("## Identification from records");
    assert!(verbs.contains("simulate") && verbs.contains("identify"));
}

/// The README's OCM examples run: simulate a seeded experiment, identify from it.
#[test]
fn readme_ocm_examples_run() {
    let verbs = run_readme_block("## The human operator (OCM)");
    assert!(verbs.contains("ocm"));
}

/// `acoss ocm identify --help` and `acoss ocm simulate --help` end with examples that run.
#[test]
fn ocm_help_examples_run() {
    for sub in ["simulate", "identify"] {
        help_examples_run(&["ocm", sub]);
    }
}
