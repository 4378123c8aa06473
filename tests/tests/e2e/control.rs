//! ACOSS-16 Section 6 through the command line: Fig. 6-1 margins, the LQG figures, the
//! Nyquist recordings (`nyquist-advanced`, `nyquist-baseline`) with their JSON keys, the
//! recovery table, rigid-body indentations with a user model, and bad options.

use acoss_tests::{acoss, num, run_json};
use serde_json::Value;

fn run_with(id: &str, extra: &[&str], dir: &std::path::Path) -> Value {
    let mut args = vec!["run", id, "--out", dir.to_str().unwrap()];
    args.extend_from_slice(extra);
    let r = acoss(&args);
    assert_eq!(r.code, 0, "acoss {args:?}: {}", r.stderr);
    serde_json::from_str(&std::fs::read_to_string(dir.join(format!("{id}.json"))).unwrap()).unwrap()
}

const NYQUIST_KEYS: [&str; 8] = [
    "encirclements",
    "open_loop_unstable_poles",
    "nyquist_verdict",
    "eigenvalue_verdict",
    "max_closed_loop_real_part",
    "min_abs_det",
    "samples",
    "headline",
];

/// The designed advanced loop is stable by both tests; raising q to 1e10 (spillover of
/// the truncated modes) or the gain by 3 makes it unstable, again by both, with the same
/// number of right-half-plane closed-loop poles.
#[test]
fn nyquist_advanced_verdicts_agree_with_eigenvalues() {
    let dir = tempfile::tempdir().unwrap();
    let j = run_json("nyquist-advanced", dir.path());
    for k in NYQUIST_KEYS {
        assert!(j.get(k).is_some(), "missing {k}");
    }
    assert_eq!(j["nyquist_verdict"], "stable");
    assert_eq!(j["eigenvalue_verdict"], "stable");
    assert_eq!(j["encirclements"].as_i64(), Some(0));
    assert!(num(&j["max_closed_loop_real_part"]) < 0.0);
    assert!(num(&j["min_abs_det"]["value"]) > 0.0 && num(&j["min_abs_det"]["omega_rad_per_s"]) > 0.0);
    assert!(j["samples"].as_u64().unwrap() > 100);
    for extra in [vec!["--q", "1e10"], vec!["--gain-scale", "3"]] {
        let other = tempfile::tempdir().unwrap();
        let u = run_with("nyquist-advanced", &extra, other.path());
        assert_eq!(u["nyquist_verdict"], "unstable", "{extra:?}");
        assert_eq!(u["eigenvalue_verdict"], "unstable", "{extra:?}");
        assert!(num(&u["max_closed_loop_real_part"]) > 0.0);
        let h = &u["headline"];
        assert_eq!(
            h["closed_loop_unstable_poles_nyquist"].as_i64(),
            h["closed_loop_unstable_poles_eigenvalues"].as_i64(),
            "{extra:?}"
        );
    }
}

/// The baseline rate loop is positive real: |det[I + KG]| ≥ 1 everywhere (the Hermitian
/// part of I + KG is ≥ I), stable; positive feedback (gain scale −1) is unstable.
#[test]
fn nyquist_baseline_positive_real() {
    let dir = tempfile::tempdir().unwrap();
    let j = run_json("nyquist-baseline", dir.path());
    assert_eq!(j["nyquist_verdict"], "stable");
    assert_eq!(j["eigenvalue_verdict"], "stable");
    // 1 − 1e-9: rounding of det at the contour's start, where KG = 0.
    assert!(num(&j["min_abs_det"]["value"]) >= 1.0 - 1e-9, "{}", j["min_abs_det"]);
    let other = tempfile::tempdir().unwrap();
    let u = run_with("nyquist-baseline", &["--gain-scale", "-1"], other.path());
    assert_eq!(u["nyquist_verdict"], "unstable");
    assert_eq!(u["eigenvalue_verdict"], "unstable");
}

/// A user model with a rigid-body mode (ω = 0): the D contour is indented at the origin.
/// With the lead–lag on attitude both tests call the loop stable; with rate feedback the
/// rigid-body position stays an (unobservable) closed-loop pole at 0 that cancels in
/// det[I + KG]: Nyquist sees no unstable pole, the eigenvalues report it as marginal.
#[test]
fn rigid_body_mode_is_indented() {
    let dir = tempfile::tempdir().unwrap();
    let model = dir.path().join("rigid.toml");
    std::fs::write(
        &model,
        "name = \"rigid\"\nilas = true\n[[inputs]]\nname = \"T\"\nunit = \"N·m\"\n[[outputs]]\nname = \"theta\"\nunit = \"rad\"\nkind = \"position\"\n\
         [[modes]]\nid = 1\nomega_rad_per_s = 0.0\nzeta = 0.0\nb = [0.02]\nc = [0.02]\n\
         [[modes]]\nid = 2\nomega_rad_per_s = 3.0\nzeta = 0.005\nb = [0.01]\nc = [0.01]\n\
         [[modes]]\nid = 3\nomega_rad_per_s = 12.0\nzeta = 0.005\nb = [0.004]\nc = [0.004]\n",
    )
    .unwrap();
    let j = run_with(
        "nyquist-baseline",
        &["--model", model.to_str().unwrap(), "--baseline-loop", "lead-lag"],
        dir.path(),
    );
    let ind = j["headline"]["indentations_omega_eps"].as_array().unwrap();
    assert_eq!(ind.len(), 1, "{ind:?}");
    assert_eq!(num(&ind[0][0]), 0.0);
    assert_eq!(j["nyquist_verdict"], "stable");
    assert_eq!(j["eigenvalue_verdict"], "stable");
    // The double pole at the origin: the indentation turns the image by −1 (two clockwise
    // half-turns), the rest of the contour by +1.
    assert!(
        (num(&j["headline"]["turns_indentations"]) + 1.0).abs() < 0.01,
        "{}",
        j["headline"]
    );
    let r = run_with("nyquist-baseline", &["--model", model.to_str().unwrap()], dir.path());
    assert_eq!(r["nyquist_verdict"], "stable");
    assert_eq!(r["eigenvalue_verdict"], "marginal");
    assert_eq!(r["headline"]["closed_loop_marginal_eigenvalues"].as_u64(), Some(1));
}

/// Fig. 6-1: rate loops positive real (phase within ±90°, infinite gain margin, phase
/// margin ≥ 90°), on every axis.
#[test]
fn fig_6_1_margins() {
    let dir = tempfile::tempdir().unwrap();
    for id in ["fig-6-1a", "fig-6-1b", "fig-6-1c"] {
        let j = run_json(id, dir.path());
        let r = &j["headline"]["rate_loop"];
        let (lo, hi) = (num(&r["phase_range_deg"][0]), num(&r["phase_range_deg"][1]));
        assert!(lo >= -90.0 - 1e-6 && hi <= 90.0 + 1e-6, "{id}: {lo}..{hi}");
        assert_eq!(r["gain_margin_db"], "infinite", "{id}");
        assert!(num(&r["phase_margin_deg"]) >= 90.0 - 1e-6, "{id}");
        let p = &j["headline"]["position_plant_phase_range_deg"];
        assert!(num(&p[0]) >= -180.0 - 1e-6 && num(&p[1]) <= 1e-6, "{id}: {p}");
        for ext in ["rrd", "png", "csv"] {
            assert!(dir.path().join(format!("{id}.{ext}")).exists());
        }
    }
}

/// Step 3 holds for the default ROM (σ̄(L) < 1 below 30 rad/s), the recovery table's σ̄ gap
/// falls monotonically and marks the design row, and Fig. 6-19's margin is reported.
#[test]
fn lqg_items() {
    let dir = tempfile::tempdir().unwrap();
    let l = run_json("fig-6-7", dir.path());
    assert_eq!(l["headline"]["step_3_satisfied"], true);
    assert!(num(&l["headline"]["max_sigma_l_below_bandwidth"]) < 1.0);
    let m = run_json("fig-6-19", dir.path());
    let margin = num(&m["headline"]["unstructured_margin_below_bandwidth"]);
    assert!(margin > 0.0 && margin < 1.0, "{margin}");
    let r = acoss(&["run", "lqg-recovery", "--out", dir.path().to_str().unwrap()]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let csv = std::fs::read_to_string(dir.path().join("lqg-recovery.csv")).unwrap();
    let rows: Vec<Vec<String>> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(String::from).collect())
        .collect();
    assert!(rows.len() >= 19, "sweep reaches q = 1e9 at least");
    let gaps: Vec<f64> = rows.iter().map(|r| r[1].parse().unwrap()).collect();
    // The gap falls until it saturates at the nonminimum-phase limit (≈ 12.5 dB), where it
    // may stagnate within 0.05 dB while the sweep goes on.
    assert!(gaps.windows(2).all(|w| w[1] < w[0] + 0.05), "{gaps:?}");
    assert!(gaps.last().unwrap() < &(0.1 * gaps[0]), "{gaps:?}");
    assert_eq!(rows.iter().filter(|r| r[10] == "←").count(), 1);
    // Nyquist and eigenvalue columns agree on every row.
    assert!(rows.iter().all(|r| r[7] == r[8]), "{rows:?}");
    for ext in ["md", "json"] {
        assert!(dir.path().join(format!("lqg-recovery.{ext}")).exists());
    }
}

/// Bad options and unusable models are a clear error (exit 2) naming the option or file.
#[test]
fn bad_control_options_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().to_str().unwrap();
    let model = dir.path().join("nonsquare.toml");
    std::fs::write(
        &model,
        "name = \"ns\"\n[[inputs]]\nname = \"u\"\nunit = \"N\"\n[[outputs]]\nname = \"y1\"\nunit = \"m\"\nkind = \"position\"\n[[outputs]]\nname = \"y2\"\nunit = \"m\"\nkind = \"position\"\n\
         [[modes]]\nid = 1\nomega_rad_per_s = 2.0\nzeta = 0.01\nb = [1.0]\nc = [1.0, 0.5]\n",
    )
    .unwrap();
    let m = model.to_str().unwrap();
    for (id, args, needle) in [
        ("fig-6-10", vec!["--q", "-1"], "--q"),
        ("fig-6-10", vec!["--rom-tol", "2"], "--rom-tol"),
        ("fig-6-8", vec!["--bandwidth", "nan"], "--bandwidth"),
        ("nyquist-advanced", vec!["--gain-scale", "0"], "--gain-scale"),
        ("fig-6-1a", vec!["--rate-gain", "-5"], "--rate-gain"),
        ("fig-6-7", vec!["--model", m], "nonsquare.toml"),
    ] {
        let mut a = vec!["run", id, "--out", out];
        a.extend(args.iter());
        let r = acoss(&a);
        assert_eq!(r.code, 2, "{id} {args:?}: {}", r.stderr);
        assert!(r.stderr.contains(needle), "{id} {args:?}: {}", r.stderr);
        assert_eq!(r.stderr.trim().lines().count(), 1, "{}", r.stderr);
    }
}
