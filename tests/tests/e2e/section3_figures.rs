//! ACOSS-16 Sections 2, 3, 5: Table 3-2 and the statements the report makes about
//! Figs 2-8, 3-8, 3-9, 5-1 and 5-2, checked against acoss's recordings.

use acoss_tests::{acoss, ids, num, run_json};

#[test]
fn table_3_2_every_printed_value_agrees() {
    // Table 3-2 and eqs. 2-3, 3-24..3-33: each computed value rounded to the printed
    // significant digits equals the printed value; the two rows where the report rounds
    // more loosely than its digits (R1: 9.42e-15 printed as 1e-14; ω_s: 1256.6 printed as
    // 1250) carry a documented relative tolerance (7 %, 0.6 %) in the asset.
    let dir = tempfile::tempdir().unwrap();
    let j = run_json("table-3-2", dir.path());
    let rows = j["comparison"].as_array().unwrap();
    assert_eq!(rows.len(), 22);
    for r in rows {
        assert_eq!(r["comparison"]["agrees"], true, "{}", r);
        if r["comparison"]["criterion"].as_str().unwrap().contains("rel.") {
            assert!(r["tol_reason"].is_string(), "a loose tolerance needs its reason: {r}");
        }
    }
    let by_id = |id: &str| rows.iter().find(|r| r["id"] == id).unwrap()["comparison"]["computed"].clone();
    // Spot values at more digits than printed, from the closed forms.
    assert!((num(&by_id("q1")) - 0.75 * std::f64::consts::PI * 1e-3 * 0.16).abs() < 1e-15);
    assert!((num(&by_id("omega_13")) - 0.25f64.powf(0.25)).abs() < 1e-15);
    assert!((num(&by_id("t_crit")) - (2e5f64).sqrt() / 31.4).abs() < 1e-12);
    // The markdown and CSV forms exist and carry the same rows.
    let md = std::fs::read_to_string(dir.path().join("table-3-2.md")).unwrap();
    let csv = std::fs::read_to_string(dir.path().join("table-3-2.csv")).unwrap();
    assert_eq!(csv.lines().count(), 23);
    assert!(md.contains("| w2 |") && md.contains("OCR"));
}

#[test]
fn table_command_prints_markdown_and_csv() {
    let md = acoss(&["table", "table-3-2"]);
    assert_eq!(md.code, 0, "{}", md.stderr);
    assert!(md.stdout.starts_with("### Table 3-2"));
    let csv = acoss(&["table", "table-3-2", "--format", "csv"]);
    assert_eq!(csv.code, 0);
    assert!(csv.stdout.starts_with("id,symbol,equation,unit,printed,acoss"));
}

#[test]
fn fig_5_1_filter_conditions_match_the_report() {
    // Section 5, "Applicability to ACOSS II Model": for the baseline concept "only the
    // last four modes satisfy the first condition (5-3)', while none satisfy the second
    // condition (5-5)'. The first six modes lie intermediate."
    let dir = tempfile::tempdir().unwrap();
    let j = run_json("fig-5-1", dir.path());
    let c = &j["comparison"][0];
    assert_eq!(
        ids(&c["acoss_intermediate"]),
        vec![9, 14, 15, 22, 23, 24],
        "the first six modes"
    );
    assert_eq!(ids(&c["acoss_satisfy_5_5"]), Vec::<u64>::new(), "none satisfy (5-5)'");
    // The last four modes by frequency (26, 29, 33, 36) satisfy (5-3)'. acoss also finds
    // mode 10 below the line: its peak (-116.8 dB) sits 0.08 rad/s above mode 9's, on its
    // skirt, and is not one of the ten peaks the report counts in Figs 3-5/5-1 (11
    // lightly damped modes are printed, "all 10 of the lightly damped flexible modes
    // apparent in this figure").
    assert_eq!(ids(&c["acoss_satisfy_5_3"]), vec![10, 26, 29, 33, 36]);
}

#[test]
fn fig_5_2_filter_conditions_match_the_report() {
    // "For the advanced concept, all but four modes satisfy the first condition." acoss
    // finds three (9, 10, 15) of the 21 published modes above √(R1/W1). Tolerance ±1
    // mode: the report's σ̄ includes the isolator modes (0.9–8.5 rad/s) that the
    // published tables omit, whose skirts lift the low-frequency peaks by a few dB.
    let dir = tempfile::tempdir().unwrap();
    let j = run_json("fig-5-2", dir.path());
    let c = &j["comparison"][0];
    let not_satisfying = ids(&c["acoss_intermediate"]).len() + ids(&c["acoss_satisfy_5_5"]).len();
    assert!((not_satisfying as i64 - 4).abs() <= 1, "{c}");
    assert_eq!(ids(&c["acoss_satisfy_5_3"]).len() + not_satisfying, 21);
}

#[test]
fn fig_3_8_and_3_9_snr_statements() {
    let dir = tempfile::tempdir().unwrap();
    // Fig. 3-8: "For the baseline concept this quantity ranges from roughly 1 to 2.5
    // orders of magnitude for all mode peaks" (Test Signal 1) and "now range from roughly
    // 2.5 to 4.5 orders of magnitude" (Test Signal 2). The report reads these off a log
    // plot ("roughly"); we accept ±0.5 order (half a decade). The upper ends agree within
    // 0.3 order (2.22 and 4.50); the lower ends are 0.42–0.44 order below the printed
    // ones (mode 10, see fig_5_1).
    let j = run_json("fig-3-8", dir.path());
    for (k, (lo, hi)) in [(1.0, 2.5), (2.5, 4.5)].into_iter().enumerate() {
        let r = &j["comparison"][k]["acoss_range_orders"];
        assert!((num(&r[0]) - lo).abs() <= 0.5, "{r}");
        assert!((num(&r[1]) - hi).abs() <= 0.3, "{r}");
    }
    // Fig. 3-9: "For the advanced concept, this quantity is less than 1 for roughly half
    // the modes" (12 of 21 here), and with Test Signal 2 "all indicated modes should, in
    // principle, be identifiable" (none below 1).
    let j = run_json("fig-3-9", dir.path());
    let below = j["comparison"][0]["acoss_modes_below_1"].as_u64().unwrap();
    assert!((8..=13).contains(&below), "roughly half of 21 (8..13): {below}");
    assert_eq!(j["comparison"][1]["acoss_modes_below_1"], 0);
}

#[test]
fn fig_2_8_ilas_phase_is_confined() {
    // Section 2: "phase plots for the ILAS case are confined to the range
    // -180 deg <= phi <= 0 deg" (position output, c = b).
    let dir = tempfile::tempdir().unwrap();
    for id in ["fig-2-8a", "fig-2-8b", "fig-2-8c"] {
        let j = run_json(id, dir.path());
        let lo = num(&j["headline"]["phase_min_deg"]);
        let hi = num(&j["headline"]["phase_max_deg"]);
        assert!(lo >= -180.0 - 1e-9 && hi <= 1e-9, "{id}: [{lo}, {hi}]");
    }
    // The axis grouping of Tables 6-1a/b/c decides which modes show in each channel.
    let j = run_json("fig-2-8a", dir.path());
    assert_eq!(
        ids(&j["modes_marked"]),
        vec![9, 10, 11, 16, 22, 26, 29],
        "roll modes of Table 6-1a"
    );
}

#[test]
fn rate_and_acceleration_overlays_cross_where_section_3_says() {
    // (3-33): rate measurements give larger SNRs above ω12 = 5 r/s; acceleration above
    // ω13 = 0.707 r/s compared with position. Compare the TS1 overlay columns of the CSVs.
    let dir = tempfile::tempdir().unwrap();
    for id in ["fig-3-8", "fig-3-12", "fig-3-14"] {
        run_json(id, dir.path());
    }
    let col = |id: &str, name: &str| -> Vec<(f64, f64)> {
        let text = std::fs::read_to_string(dir.path().join(format!("{id}.csv"))).unwrap();
        let mut lines = text.lines();
        let header: Vec<&str> = lines.next().unwrap().split(',').collect();
        let k = header.iter().position(|h| *h == name).unwrap();
        lines
            .map(|l| {
                let f: Vec<&str> = l.split(',').collect();
                (f[0].parse().unwrap(), f[k].parse().unwrap())
            })
            .collect()
    };
    let pos = col("fig-3-8", "sqrt_r_over_u_ts1_db");
    let rate = col("fig-3-12", "sqrt_r_over_u_ts1_db");
    let acc = col("fig-3-14", "sqrt_r_over_u_ts1_db");
    for ((p, r), a) in pos.iter().zip(&rate).zip(&acc) {
        let w = p.0;
        if w > 5.0 * 1.001 {
            assert!(r.1 < p.1, "rate noise below position noise above 5 r/s (w = {w})");
        }
        if w < 5.0 / 1.001 {
            assert!(r.1 > p.1);
        }
        if w > 0.25f64.powf(0.25) * 1.001 {
            assert!(a.1 < p.1);
        }
        if w > 0.1 * 1.001 {
            assert!(a.1 < r.1, "acceleration below rate above ω23 = 0.1 r/s");
        }
    }
}
