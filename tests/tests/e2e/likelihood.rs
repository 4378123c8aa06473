//! ACOSS-16 Section 4 through the command line: the expected-likelihood surfaces of
//! Figs 4-4..4-6, the 3×3 case and the broad frequency sweep (remark after Fig. 4-4).
//!
//! The numbers themselves are pinned in `analyses/tests/likelihood.rs`; here the recorded
//! JSON must carry them, in the shape the issue specifies.

use acoss_tests::{acoss, num, run_json};
use serde_json::Value;

fn first_minimum(j: &Value) -> &Value {
    let m = j["minima"].as_array().expect("minima array");
    assert!(!m.is_empty(), "no minima in {}", j["id"]);
    for e in m {
        for key in ["omega_rad_per_s", "zeta", "bias_omega_pct", "bias_zeta_pct"] {
            assert!(e[key].is_number(), "{}: minima entry without {key}: {e}", j["id"]);
        }
    }
    &m[0]
}

/// Figs 4-4 and 4-5 (roll axis, 200 Hz, Table 3-2 intensities, W = 0.01 U, filter on): the
/// first minimum is mode 9's with the biases the analysis test pins (ω −0.1031 %,
/// ζ −7.515 %; tolerances are the last printed digit there). The coarse and the fine grid
/// refine to the same point: to 1e-6 relative, the Newton–Raphson tolerance on a surface
/// whose I* is resolved to ~1e-14.
#[test]
fn filter_minimum_is_biased_and_grid_independent() {
    let dir = tempfile::tempdir().unwrap();
    let fine = run_json("fig-4-5", dir.path());
    let coarse = run_json("fig-4-4", dir.path());
    let (f, c) = (first_minimum(&fine), first_minimum(&coarse));
    assert_eq!(f["truth_mode"].as_u64(), Some(9));
    assert!((num(&f["bias_omega_pct"]) + 0.1031).abs() < 1e-4, "{f}");
    assert!((num(&f["bias_zeta_pct"]) + 7.515).abs() < 1e-3, "{f}");
    for key in ["omega_rad_per_s", "zeta"] {
        let (a, b) = (num(&f[key]), num(&c[key]));
        assert!((a / b - 1.0).abs() < 1e-6, "{key}: fine {a} vs coarse {b}");
    }
    // The predicted 1σ errors after T_ID = 300 s are finite and damping is relatively
    // far less accurate than frequency (the curvature argument of Section 4).
    let rel_w = num(&f["predicted_sigma_omega_rad_per_s"]) / num(&f["omega_rad_per_s"]);
    let rel_z = num(&f["predicted_sigma_zeta"]) / num(&f["zeta"]);
    assert!(rel_w > 0.0 && rel_z > 10.0 * rel_w, "σ_ω/ω {rel_w}, σ_ζ/ζ {rel_z}");
    assert_eq!(num(&fine["inputs"]["setup"]["sample_rate_hz"]), 200.0);
}

/// Fig. 4-6 (W_d = 0): only the order-mismatch bias of the one-mode model against the
/// 7-mode roll truth is left: ω +0.00176 %, ζ +0.820 % (equal to the continuous exact
/// analysis, analyses test). `--w0-filter 0` on Fig. 4-5 is the same computation.
#[test]
fn no_filter_minimum_is_nearly_unbiased() {
    let dir = tempfile::tempdir().unwrap();
    let j = run_json("fig-4-6", dir.path());
    let m = first_minimum(&j);
    assert!((num(&m["bias_omega_pct"]) - 0.00176).abs() < 1e-5, "{m}");
    assert!((num(&m["bias_zeta_pct"]) - 0.820).abs() < 1e-3, "{m}");
    assert_eq!(num(&j["inputs"]["setup"]["w0_filter"]), 0.0);
    // (5-35) is reported beside it (ζ known, ω and b free: a different free set, so only
    // its presence and sign are checked: the neighbour mode 10 lies above mode 9).
    let est = &j["headline"]["order_mismatch_estimate_5_35"];
    assert!(num(&est["rel_bias_omega2"]) > 0.0, "{est}");
    let other = tempfile::tempdir().unwrap();
    let r = acoss(&[
        "run",
        "fig-4-5",
        "--w0-filter",
        "0",
        "--out",
        other.path().to_str().unwrap(),
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let k: Value = serde_json::from_str(&std::fs::read_to_string(other.path().join("fig-4-5.json")).unwrap()).unwrap();
    let n = first_minimum(&k);
    for key in ["omega_rad_per_s", "zeta"] {
        assert!((num(&n[key]) / num(&m[key]) - 1.0).abs() < 1e-6, "{key}");
    }
}

/// The remark after Fig. 4-4 on the 21-mode advanced model: dips of I* along ω near
/// several truth modes, none within 2 % of a mode whose influence coefficients are nearly
/// orthogonal to mode 9's (|κ| < 1e-4), and the first minimum is still mode 9's.
#[test]
fn broad_sweep_has_dips_only_where_coupled() {
    let dir = tempfile::tempdir().unwrap();
    let j = run_json("likelihood-broad-sweep", dir.path());
    assert_eq!(first_minimum(&j)["truth_mode"].as_u64(), Some(9));
    let view = &j["headline"]["frequency_dips_at_truth_zeta"];
    let modes = view["modes"].as_array().unwrap();
    let orthogonal: Vec<&Value> = modes
        .iter()
        .filter(|m| num(&m["coupling_kappa"]).abs() < 1e-4)
        .collect();
    assert!(orthogonal.len() >= 3, "expected several nearly orthogonal modes");
    for m in &orthogonal {
        assert_eq!(
            m["dip_within_2pct"].as_bool(),
            Some(false),
            "dip at an orthogonal mode: {m}"
        );
    }
    let coupled_with_dip = modes
        .iter()
        .filter(|m| num(&m["coupling_kappa"]).abs() > 0.05 && m["dip_within_2pct"].as_bool() == Some(true))
        .count();
    assert!(
        coupled_with_dip >= 5,
        "dips near only {coupled_with_dip} strongly coupled modes"
    );
    assert!(view["dips"].as_array().unwrap().len() >= 6);
    // Slices and stems are written beside the grid CSV.
    for f in [
        "likelihood-broad-sweep-slice-0.csv",
        "likelihood-broad-sweep-slice-1.csv",
        "likelihood-broad-sweep-dips.csv",
    ] {
        assert!(dir.path().join(f).exists(), "{f} missing");
    }
}

/// The 3×3 advanced case: filter bias of the same kind, the grid CSV complete.
#[test]
fn advanced_surface_and_csv() {
    let dir = tempfile::tempdir().unwrap();
    let j = run_json("likelihood-advanced", dir.path());
    let m = first_minimum(&j);
    assert_eq!(m["truth_mode"].as_u64(), Some(9));
    // Filter bias: damping biased low by several percent, frequency within 0.1 %.
    assert!(
        num(&m["bias_zeta_pct"]) < -1.0 && num(&m["bias_omega_pct"]).abs() < 0.1,
        "{m}"
    );
    let csv = std::fs::read_to_string(dir.path().join("likelihood-advanced.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next(),
        Some("omega_rad_per_s,zeta,i_star_per_sample,log10_compressed")
    );
    assert_eq!(lines.count(), 101 * 101);
}

/// Bad options are a clear error (exit 2) naming the option.
#[test]
fn bad_likelihood_options_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().to_str().unwrap();
    for (args, needle) in [
        (vec!["--sample-rate", "-5"], "--sample-rate"),
        (vec!["--mode", "99"], "--mode"),
        (vec!["--test-signal", "ts2"], "--test-signal"),
        (vec!["--w0-filter", "-1"], "w0"),
        (vec!["--discretization", "small-t", "--sample-rate", "0.2"], "mode"),
    ] {
        let mut a = vec!["run", "fig-4-4", "--out", out];
        a.extend(args.iter());
        let r = acoss(&a);
        assert_eq!(r.code, 2, "{args:?}: {}", r.stderr);
        assert!(r.stderr.contains(needle), "{args:?}: {}", r.stderr);
        assert_eq!(
            r.stderr.trim().lines().count(),
            1,
            "{args:?}: one message: {}",
            r.stderr
        );
    }
    assert!(
        !dir.path().join("fig-4-4.rrd").exists(),
        "a failed run wrote a recording"
    );
}
