//! ACOSS-16 Tables 6-1a/b/c, 6-2, 6-3, 6-4, 6-5, 6-6, 6-7: acoss against the printed values,
//! the transcription against itself, and the scaling laws of (6-4).

use acoss_analyses::ident::tables::{
    self, ErrKind, ErrorTable, TOL_APPROX, approximate_table, exact_table, table_6_5, table_6_6, table_6_7,
};
use acoss_analyses::ident::{NoiseSetup, Source};
use acoss_analyses::model::{ModalModel, OutputKind};
use acoss_analyses::printed::errors::{PrintedErrorTable, parse_error_tables, parse_worst_case};
use acoss_analyses::section3::TestSignal;

fn model(id: &str) -> ModalModel {
    ModalModel::from_toml_str(acoss_assets::model(id).unwrap().text).unwrap()
}

fn printed_tables() -> Vec<PrintedErrorTable> {
    acoss_assets::ERROR_TABLES_PRINTED
        .iter()
        .flat_map(|a| parse_error_tables(a.text).unwrap_or_else(|e| panic!("{}: {e}", a.path)))
        .collect()
}

/// Relative slack for digits the report does not print: its nominal values (and so the
/// normalisers) carry more digits than the five printed, and its own printed rel/abs pairs
/// differ by up to 5·10⁻⁴ relative (e.g. Table 6-2 mode 23 b3: rel T 0.2279 against
/// abs T 2.3441E-03 / |b| 1.0291E-02 = 0.22778).
const REPORT_DIGITS: f64 = 6e-4;

fn report() -> NoiseSetup {
    NoiseSetup::report(TestSignal::Ts1, OutputKind::Position)
}

fn compute(p: &PrintedErrorTable, setup: &NoiseSetup, compare: bool) -> ErrorTable {
    let m = model(&p.model);
    if p.analysis == "exact" {
        exact_table(p, &m, setup, compare)
    } else {
        approximate_table(p, &m, setup, compare)
    }
    .unwrap()
}

fn assert_all_agree(t: &ErrorTable, min_compared: usize) {
    let bad: Vec<String> = t
        .entries
        .iter()
        .filter(|e| e.agrees == Some(false))
        .map(|e| {
            format!(
                "mode {} {} {} {}: printed {} acoss {:.6e} (dev {:+.3e})",
                e.mode,
                e.parameter,
                e.source.as_str(),
                e.kind.as_str(),
                e.printed.as_deref().unwrap_or(""),
                e.acoss,
                e.rel_dev.unwrap_or(f64::NAN)
            )
        })
        .collect();
    assert!(
        bad.is_empty(),
        "Table {}: {} of {} entries disagree:\n{}",
        t.id,
        bad.len(),
        t.summary.compared,
        bad.join("\n")
    );
    assert!(
        t.summary.compared >= min_compared,
        "Table {}: only {} entries compared",
        t.id,
        t.summary.compared
    );
}

/// Tables 6-1a/b/c, 6-2, 6-3 (Table 5-4a/b formulas): every legible printed error within
/// 0.1 % or the printed rounding. Table 6-4 (exact analysis): within 0.5 %.
#[test]
fn printed_error_tables_are_reproduced() {
    let mut total = 0;
    for p in printed_tables() {
        let t = compute(&p, &report(), true);
        // Every mode of the table must exist in the model (no silently skipped modes).
        for pm in &p.modes {
            assert!(
                t.entries.iter().any(|e| e.mode == pm.mode),
                "Table {} mode {} not computed",
                p.id,
                pm.mode
            );
        }
        // Every legible, non-exempt printed cell is compared (none silently dropped).
        let legible: usize = p
            .modes
            .iter()
            .map(|m| {
                m.cells
                    .iter()
                    .map(|r| {
                        r.iter()
                            .enumerate()
                            .filter(|(i, c)| c.value.is_some() && !m.exempt.contains(&p.params[*i]))
                            .count()
                    })
                    .sum::<usize>()
            })
            .sum();
        assert_all_agree(&t, legible);
        assert_eq!(
            t.summary.compared, legible,
            "Table {}: legible cells not all compared",
            p.id
        );
        total += t.summary.compared;
        eprintln!(
            "Table {}: {} compared, {} agree, {} illegible, {} exempt, max |dev| {:.2e}",
            p.id, t.summary.compared, t.summary.agree, t.summary.illegible, t.summary.exempt, t.summary.max_abs_rel_dev
        );
    }
    assert!(total > 1700, "only {total} printed entries compared");
}

/// The transcription is internally consistent, independently of acoss's analysis: every
/// printed relative error equals the printed absolute error over its normaliser (ω², 2ζω
/// or the vector norm from the published nominal values), and T² = R² + W², within the
/// propagated printed rounding plus [`REPORT_DIGITS`].
#[test]
fn transcription_is_internally_consistent() {
    let mut checked = 0;
    let mut bad = Vec::new();
    for p in printed_tables() {
        let m = tables::table_model(&p, &model(&p.model)).unwrap();
        for pm in &p.modes {
            let mode = m.mode(pm.mode).unwrap();
            for (pi, name) in p.params.iter().enumerate() {
                if pm.exempt.contains(name) {
                    continue;
                }
                let norm = match name.as_str() {
                    "w2" => mode.omega_rad_per_s.powi(2),
                    "2zw" => 2.0 * mode.zeta * mode.omega_rad_per_s,
                    n if n.starts_with('b') => mode.b_norm(),
                    _ if p.rel_c_normaliser == "|c3|" => mode.c[2].abs(),
                    _ => mode.c_norm(),
                };
                for s in ["R", "W", "T"] {
                    let (Some(a), Some(r)) = (pm.cell(&format!("abs_{s}"), pi), pm.cell(&format!("rel_{s}"), pi))
                    else {
                        continue;
                    };
                    let (Some(av), Some(rv)) = (a.value, r.value) else {
                        continue;
                    };
                    let tol = r.half_unit + a.half_unit / norm + REPORT_DIGITS * rv.abs();
                    if (rv - av / norm).abs() > tol {
                        bad.push(format!(
                            "Table {} mode {} {name} {s}: rel {} vs abs/norm {:.6} (tol {tol:.2e})",
                            p.id,
                            pm.mode,
                            r.text,
                            av / norm
                        ));
                    }
                    checked += 1;
                }
                for kind in ["abs", "rel"] {
                    let get = |s: &str| {
                        pm.cell(&format!("{kind}_{s}"), pi)
                            .and_then(|c| c.value.map(|v| (v, c.half_unit)))
                    };
                    let (Some((r, hr)), Some((w, hw)), Some((t, ht))) = (get("R"), get("W"), get("T")) else {
                        continue;
                    };
                    if t == 0.0 {
                        continue;
                    }
                    let rss = (r * r + w * w).sqrt();
                    let tol = ht + (hr * r + hw * w) / t + REPORT_DIGITS * t;
                    if (t - rss).abs() > tol {
                        bad.push(format!(
                            "Table {} mode {} {name} {kind}: T {t} vs rss {rss} (tol {tol:.2e})",
                            p.id, pm.mode
                        ));
                    }
                    checked += 1;
                }
            }
        }
    }
    assert!(
        bad.is_empty(),
        "{} of {checked} checks fail:\n{}",
        bad.len(),
        bad.join("\n")
    );
    assert!(checked > 1000, "only {checked} consistency checks");
}

/// Errors scale as 1/√T_ID and as √(R₀/U₀) (measurement noise), √(W₀/U₀) (process noise),
/// (6-4) — checked by changing the options, for the approximate and the exact analysis.
#[test]
fn errors_scale_with_identification_time_and_noise_ratio() {
    for p in printed_tables().into_iter().filter(|p| p.id == "6-3" || p.id == "6-4") {
        let base = compute(&p, &report(), false);
        let mut s = report();
        s.t_id_s = 300.0;
        s.r0 *= 4.0;
        s.u0 *= 9.0;
        s.w0 *= 9.0 * 25.0; // W₀/U₀ × 25
        let scaled = compute(&p, &s, false);
        assert_eq!(base.entries.len(), scaled.entries.len());
        for (a, b) in base.entries.iter().zip(&scaled.entries) {
            if a.acoss == 0.0 {
                continue;
            }
            let want = match a.source {
                Source::R => (4.0f64 / 9.0).sqrt() / 300f64.sqrt(),
                Source::W => 5.0 / 300f64.sqrt(),
                Source::T => continue,
            };
            // Exact arithmetic scaling: only rounding differs.
            assert!(
                (b.acoss / a.acoss - want).abs() <= 1e-9 * want,
                "Table {} mode {} {}: ratio {}",
                p.id,
                a.mode,
                a.parameter,
                b.acoss / a.acoss
            );
        }
    }
}

fn worst() -> acoss_analyses::printed::errors::WorstCaseTables {
    parse_worst_case(acoss_assets::TABLES_6_5_6_7_PRINTED.text).unwrap()
}

/// Table 6-5: the worst mode of each column (34 for TS1/position, 10 for TS2/rate) and
/// its relative errors at 300 s, within the three printed digits.
#[test]
fn table_6_5_worst_case_measurement_noise() {
    let adv = model("acoss2-advanced");
    let mut s1 = report();
    s1.t_id_s = 300.0;
    let mut s2 = NoiseSetup::report(TestSignal::Ts2, OutputKind::Rate);
    s2.t_id_s = 300.0;
    let w = worst();
    let t = table_6_5(&adv, &[s1, s2], Some(&w)).unwrap();
    assert_all_agree(&t, 12);
    let modes: Vec<u32> = t.entries.iter().map(|e| e.mode).collect();
    assert!(
        modes.iter().take(8).all(|&m| m == 34) && modes.iter().skip(8).all(|&m| m == 10),
        "{modes:?}"
    );
}

/// Table 6-6: worst-case process-noise errors at 300 s (mode 9).
#[test]
fn table_6_6_worst_case_process_noise() {
    let adv = model("acoss2-advanced");
    let mut s = report();
    s.t_id_s = 300.0;
    let t = table_6_6(&adv, &s, Some(&worst())).unwrap();
    assert_all_agree(&t, 7);
    assert!(t.entries.iter().all(|e| e.mode == 9));
}

/// Table 6-7: percent increase of exact over approximate errors for the close pairs,
/// within ±0.3 points (all legible entries, which include the twelve ω², 2ζω ones).
#[test]
fn table_6_7_close_mode_increase() {
    let adv = model("acoss2-advanced");
    let t = table_6_7(&adv, &report(), Some(&worst())).unwrap();
    assert_all_agree(&t, 36);
    let twelve = t
        .entries
        .iter()
        .filter(|e| (e.parameter == "w2" || e.parameter == "2zw") && e.agrees == Some(true))
        .count();
    assert_eq!(twelve, 12);
    assert!(t.entries.iter().all(|e| e.kind == ErrKind::Rel));
}

/// The relative tolerance constant is what the docs say.
#[test]
fn tolerances_documented() {
    assert_eq!(TOL_APPROX, 1e-3);
}

/// The exact Hessian reduces to the one-mode-at-a-time one for well-separated modes: the
/// exact measurement-noise errors (Table 6-4's analysis) of every advanced mode whose
/// nearest neighbour is more than 5·2ζ away in Δω/ω equal the approximate ones
/// (Table 5-4b) to 1 % (the neglected pair terms are O((2ζω/Δω)²) ≤ 4 %, in practice < 1 %).
#[test]
fn exact_reduces_to_approximate_for_separated_modes() {
    let adv = model("acoss2-advanced");
    let exact = tables::exact_mode_errors(&adv, &report()).unwrap();
    let approx = acoss_analyses::ident::approx::approximate_errors(&adv, &report()).unwrap();
    let sorted = adv.sorted_by_frequency();
    let mut checked = 0;
    for (i, m) in sorted.modes.iter().enumerate() {
        let near = sorted
            .modes
            .iter()
            .enumerate()
            .filter(|(j, _)| *j != i)
            .map(|(_, o)| (o.omega_rad_per_s - m.omega_rad_per_s).abs() / m.omega_rad_per_s)
            .fold(f64::INFINITY, f64::min);
        if near < 5.0 * 2.0 * m.zeta {
            continue;
        }
        let a = approx.iter().find(|a| a.mode == m.id).unwrap();
        for &(kind, _, e) in &exact[&m.id] {
            let p = a.param(kind).unwrap();
            if p.eliminated {
                assert_eq!(e, 0.0);
                continue;
            }
            assert!(
                (e / p.abs.r - 1.0).abs() < 0.01,
                "mode {} {:?}: exact {e:e} approx {:e}",
                m.id,
                kind,
                p.abs.r
            );
            checked += 1;
        }
    }
    assert!(checked >= 40, "{checked}");
}

/// (6-2) and the mode 9/10 discussion of Section 6: identification times for a relative
/// transfer-function error below 1 (and 0.1) from the Table 6-1a/6-2 errors: mode 10 one
/// axis ≈ 87 s, mode 9 ≈ 12 s and 1200 s, mode 10 all axes ≈ 112 s (the report rounds:
/// within 5 %).
#[test]
fn identification_times_of_section_6() {
    use acoss_analyses::ident::Structure;
    use acoss_analyses::ident::tf_error::{tf_relative_error, time_for};
    let base = model("acoss2-baseline");
    let roll = base.with_modes(&base.group("roll").unwrap().modes.clone()).siso(0, 0);
    let acc = acoss_analyses::ident::approx::approximate_errors(&roll, &report()).unwrap();
    let t = |acc: &[acoss_analyses::ident::approx::ModeAccuracy], id: u32, s: Structure| {
        tf_relative_error(acc.iter().find(|a| a.mode == id).unwrap(), s, |b| b.t)
    };
    let t10 = time_for(t(&acc, 10, Structure::Ilas), 1.0, 1.0);
    let t9 = time_for(t(&acc, 9, Structure::Ilas), 1.0, 1.0);
    let t9_01 = time_for(t(&acc, 9, Structure::Ilas), 1.0, 0.1);
    assert!((t10 / 87.0 - 1.0).abs() < 0.05, "{t10}");
    assert!((t9 / 12.0 - 1.0).abs() < 0.05, "{t9}");
    assert!((t9_01 / 1200.0 - 1.0).abs() < 0.05, "{t9_01}");
    let all = acoss_analyses::ident::approx::approximate_errors(&base, &report()).unwrap();
    let t10_all = time_for(t(&all, 10, Structure::Ilas), 1.0, 1.0);
    assert!((t10_all / 112.0 - 1.0).abs() < 0.05, "{t10_all}");
}
