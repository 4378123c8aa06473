//! ACOSS-16 Sections 5–6 through the command line: Tables 6-1..6-9, Figs 5-3, 5-4,
//! 5-8..5-13, 6-3, the CLI options of the identifiability analyses and their errors.

use acoss_tests::{acoss, num, run_json};

const ERROR_TABLES: [&str; 9] = [
    "table-6-1a",
    "table-6-1b",
    "table-6-1c",
    "table-6-2",
    "table-6-3",
    "table-6-4",
    "table-6-5",
    "table-6-6",
    "table-6-7",
];

/// Every printed table: all compared entries agree (the per-table tolerances are those of
/// `acoss_analyses::ident::tables`: 0.1 %/0.5 % or the printed rounding, ±0.3 points for
/// Table 6-7), and the CSV has the columns in order.
#[test]
fn tables_agree_and_csv_has_the_specified_columns() {
    let dir = tempfile::tempdir().unwrap();
    let mut compared = 0;
    for id in ERROR_TABLES {
        let j = run_json(id, dir.path());
        let h = &j["headline"];
        assert!(num(&h["compared"]) > 0.0, "{id}: nothing compared");
        assert_eq!(h["compared"], h["agree"], "{id}: {h}");
        compared += h["compared"].as_u64().unwrap();
        let csv = std::fs::read_to_string(dir.path().join(format!("{id}.csv"))).unwrap();
        assert_eq!(
            csv.lines().next().unwrap(),
            "table,mode,parameter,source,kind,printed,acoss,rel_dev",
            "{id}"
        );
        for line in csv.lines().skip(1) {
            let f: Vec<&str> = line.split(',').collect();
            assert_eq!(f.len(), 8, "{id}: {line}");
            assert!(
                ["R", "W", "T"].contains(&f[3]) && ["abs", "rel"].contains(&f[4]),
                "{id}: {line}"
            );
        }
    }
    // 6-1a/b/c 237, 6-2 408, 6-3 992, 6-4 281, 6-5 14, 6-6 7, 6-7 42.
    assert_eq!(compared, 1981);
}

/// With options that differ from the report's inputs, no printed values are shown.
#[test]
fn options_change_results_and_blank_the_printed_column() {
    let base = acoss(&["table", "table-6-3", "--format", "csv"]);
    assert_eq!(base.code, 0, "{}", base.stderr);
    let opt = acoss(&[
        "table",
        "table-6-3",
        "--format",
        "csv",
        "--t-id",
        "100",
        "--r0",
        "4e-14",
    ]);
    assert_eq!(opt.code, 0, "{}", opt.stderr);
    let row = |text: &str| {
        text.lines()
            .find(|l| l.starts_with("6-3,9,w2,R,abs,"))
            .unwrap()
            .to_string()
    };
    let (b, o) = (row(&base.stdout), row(&opt.stdout));
    let val = |l: &str| l.split(',').nth(6).unwrap().parse::<f64>().unwrap();
    // σ ∝ √(R0/U0)/√T_ID: ×2/10 = 0.2.
    assert!((val(&o) / val(&b) - 0.2).abs() < 1e-9, "{b} / {o}");
    assert_eq!(o.split(',').nth(5).unwrap(), "", "printed column must be empty: {o}");
    assert_eq!(o.split(',').nth(7).unwrap(), "");
    // Test Signal 2 with rate sensors changes the errors too.
    let ts2 = acoss(&[
        "table",
        "table-6-3",
        "--format",
        "csv",
        "--test-signal",
        "ts2",
        "--output",
        "rate",
    ]);
    assert_eq!(ts2.code, 0, "{}", ts2.stderr);
    assert!(val(&row(&ts2.stdout)) < val(&b));
}

#[test]
fn bad_options_exit_2_naming_the_option() {
    for (args, needle) in [
        (vec!["table", "table-6-3", "--t-id", "-1"], "--t-id"),
        (vec!["table", "table-6-4", "--u0", "NaN"], "--u0"),
        (vec!["table", "table-6-2", "--r0", "0"], "--r0"),
        (vec!["table", "table-6-3", "--w0", "-3"], "--w0"),
    ] {
        let r = acoss(&args);
        assert_eq!(r.code, 2, "{args:?}: {}", r.stderr);
        assert!(r.stderr.contains(needle), "{args:?}: {}", r.stderr);
        assert_eq!(r.stderr.lines().count(), 1, "one message: {}", r.stderr);
    }
    let r = acoss(&["table", "table-6-3", "--test-signal", "ts3"]);
    assert_eq!(r.code, 2);
}

/// A user model runs through the identifiability tables (no printed comparison), and an
/// undamped mode is rejected with exit 2 naming the mode.
#[test]
fn user_model_runs_and_undamped_mode_is_rejected() {
    let dir = tempfile::tempdir().unwrap();
    let good = dir.path().join("m.toml");
    std::fs::write(
        &good,
        "name = \"two\"\ntitle = \"two modes\"\n[provenance]\ndocument = \"test\"\nseed = \"none\"\n\
         [[inputs]]\nname = \"u1\"\nunit = \"N m\"\n[[inputs]]\nname = \"u2\"\nunit = \"N m\"\n\
         [[outputs]]\nname = \"y1\"\nunit = \"m\"\nkind = \"position\"\n[[outputs]]\nname = \"y2\"\nunit = \"m\"\nkind = \"position\"\n\
         [[modes]]\nid = 1\nomega_rad_per_s = 3.0\nzeta = 0.01\nb = [1e-3, 2e-4]\nc = [1e-3, -5e-4]\n\
         [[modes]]\nid = 2\nomega_rad_per_s = 7.0\nzeta = 0.01\nb = [-3e-4, 1e-3]\nc = [2e-4, 1e-3]\n",
    )
    .unwrap();
    let g = good.to_str().unwrap();
    let r = acoss(&["table", "table-6-4", "--model", g, "--format", "csv"]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert!(r.stdout.lines().skip(1).all(|l| l.split(',').nth(5) == Some("")));
    let bad = dir.path().join("bad.toml");
    std::fs::write(
        &bad,
        std::fs::read_to_string(&good)
            .unwrap()
            .replace("zeta = 0.01\nb = [-3e-4", "zeta = 0.0\nb = [-3e-4"),
    )
    .unwrap();
    let r = acoss(&["table", "table-6-3", "--model", bad.to_str().unwrap()]);
    assert_eq!(r.code, 2, "{}", r.stderr);
    assert!(
        r.stderr.contains("mode 2") && r.stderr.contains("ζ = 0"),
        "{}",
        r.stderr
    );
}

/// Figs 5-3, 5-4: the computed regions against the report's statements.
#[test]
fn convergence_figures() {
    let dir = tempfile::tempdir().unwrap();
    let j = run_json("fig-5-3", dir.path());
    let nr = &j["headline"]["nr_region"];
    // Exact NR edges 1 ± 4ζ/√3 (ζ = 0.005) to 1 %, containing the printed 1 ± 2ζ.
    let half = 4.0 * 0.005 / 3f64.sqrt();
    assert!(
        ((1.0 - num(&nr[0])) / half - 1.0).abs() < 0.02 && ((num(&nr[1]) - 1.0) / half - 1.0).abs() < 0.02,
        "{nr}"
    );
    assert_eq!(j["headline"]["gradient_from_below"], true);
    let j = run_json("fig-5-4", dir.path());
    let r = num(&j["headline"]["inscribed_radius"]);
    assert!((r - 0.3948).abs() < 2e-3, "{r}");
    assert!(num(&j["headline"]["max_abs_dev_numeric_vs_analytic_boundary"]) < 1e-6);
    assert_eq!(j["headline"]["gradient_converges_everywhere"], true);
}

/// Figs 5-8..5-13: the baseline floor ℓr ≈ 22 % at 1 rad/s and 2.2 % at 100 rad/s
/// (Section 5), TS2 above TS1 for the advanced concept's high modes.
#[test]
fn bound_figures() {
    let dir = tempfile::tempdir().unwrap();
    let j = run_json("fig-5-8", dir.path());
    let lr = &j["comparison"][0]["acoss"];
    assert!(
        (num(&lr[0]) - 0.22).abs() < 0.005 && (num(&lr[1]) - 0.022).abs() < 0.0005,
        "{lr}"
    );
    for id in ["fig-5-9", "fig-5-10", "fig-5-11", "fig-5-12", "fig-5-13"] {
        let j = run_json(id, dir.path());
        assert!(j["headline"]["mode_peaks"].as_array().unwrap().len() >= 14, "{id}");
    }
    // Advanced, position: TS1's ℓa is above the high modes' peaks (TF_re > 1, "fail to
    // meet identification constraints"), TS2's is below most of them.
    let j = run_json("fig-5-11", dir.path());
    let peaks = j["headline"]["mode_peaks"].as_array().unwrap();
    let high: Vec<_> = peaks.iter().filter(|p| num(&p["omega_rad_per_s"]) > 30.0).collect();
    let ts1 = high.iter().filter(|p| p["above_l_a_ts1"] == true).count();
    let ts2 = high.iter().filter(|p| p["above_l_a_ts2"] == true).count();
    assert!(ts2 > ts1, "TS2 {ts2} vs TS1 {ts1} of {}", high.len());
}

/// Fig. 6-3 in kind and the truncation tables.
#[test]
fn order_sweep_and_truncation_tables() {
    let dir = tempfile::tempdir().unwrap();
    let j = run_json("fig-6-3", dir.path());
    assert_eq!(j["comparison"][0]["acoss_monotone"], true);
    // "essentially the same results": within 1 % of J with one mode.
    assert!(num(&j["comparison"][0]["acoss_max_diff_add_one_over_j1"]) < 0.01);
    let j = run_json("table-6-8", dir.path());
    assert!(j["biases"].as_array().unwrap().len() == 10 * 7);
    let j = run_json("table-6-9", dir.path());
    assert_eq!(j["headline"].as_array().unwrap().len(), 8);
}
