//! Singular-value and Bode figures of ACOSS-16 Sections 2, 3 and 5: Figs 2-8a/b/c, 2-9,
//! 2-11, 3-8, 3-9, 3-12..3-15, 5-1, 5-2.

use super::{Entry, Kind, Product, Status, json_header};
use crate::context::{Ctx, LoadedModel};
use crate::error::bad_input;
use acoss_analyses::freq::{ModalResponse, SigmaResponse, bode, log_grid_with_modes, to_db};
use acoss_analyses::model::ModalModel;
use acoss_analyses::section3::{Intensities, Measurement, Overlay, process_noise_overlays, test_signal_overlays};
use acoss_viz::freq::{BodeFigure, Reference, SigmaFigure, reference_style};
use serde_json::{Value, json};

/// Frequency range of every figure here (the report's ω_L..ω_H band).
pub const OMEGA_RANGE: (f64, f64) = (0.1, 1000.0);
/// Log-spaced samples (600 per decade; the mode frequencies are added exactly).
pub const N_GRID: usize = 2401;
/// Damping the Section 2 plots give the isolator modes "to show the location of mode
/// frequencies" (Section 2, "Disturbance to LOS Transmissions").
pub const SECTION2_ISOLATOR_ZETA: f64 = 0.005;
/// ζ₀ of the overlay √(R₁/W₁)/2ζ₀ in Figs 5-1, 5-2.
pub const ZETA0: f64 = 0.005;

const BASELINE: &str = "acoss2-baseline";
const ADVANCED: &str = "acoss2-advanced";

/// What is drawn over σ(G).
#[derive(Debug, Clone, Copy)]
enum Overlays {
    None,
    TestSignals(Measurement),
    ProcessNoise,
}

#[derive(Debug, Clone, Copy)]
struct SigmaSpec {
    id: &'static str,
    reproduces: &'static str,
    caption: &'static str,
    model: &'static str,
    isolator_zeta: Option<f64>,
    overlays: Overlays,
}

const SIGMA_SPECS: &[SigmaSpec] = &[
    SigmaSpec {
        id: "fig-2-9",
        reproduces: "ACOSS-16 Fig. 2-9",
        caption: "Singular Values of G(jω): Concepts 3 and 4 (baseline)",
        model: BASELINE,
        isolator_zeta: Some(SECTION2_ISOLATOR_ZETA),
        overlays: Overlays::None,
    },
    SigmaSpec {
        id: "fig-2-11",
        reproduces: "ACOSS-16 Fig. 2-11",
        caption: "Singular Values of G(jω): Concept 5 (advanced)",
        model: ADVANCED,
        isolator_zeta: None,
        overlays: Overlays::None,
    },
    SigmaSpec {
        id: "fig-3-8",
        reproduces: "ACOSS-16 Fig. 3-8",
        caption: "Test Signal Limitations for Baseline Concept: Position Measurements",
        model: BASELINE,
        isolator_zeta: None,
        overlays: Overlays::TestSignals(Measurement::Position),
    },
    SigmaSpec {
        id: "fig-3-9",
        reproduces: "ACOSS-16 Fig. 3-9",
        caption: "Test Signal Limitations for Advanced Concept: Position Measurements",
        model: ADVANCED,
        isolator_zeta: None,
        overlays: Overlays::TestSignals(Measurement::Position),
    },
    SigmaSpec {
        id: "fig-3-12",
        reproduces: "ACOSS-16 Fig. 3-12",
        caption: "Test Signal Limitations for Baseline Concept: Rate Measurements",
        model: BASELINE,
        isolator_zeta: None,
        overlays: Overlays::TestSignals(Measurement::Rate),
    },
    SigmaSpec {
        id: "fig-3-13",
        reproduces: "ACOSS-16 Fig. 3-13",
        caption: "Test Signal Limitations for Advanced Concept: Rate Measurements",
        model: ADVANCED,
        isolator_zeta: None,
        overlays: Overlays::TestSignals(Measurement::Rate),
    },
    SigmaSpec {
        id: "fig-3-14",
        reproduces: "ACOSS-16 Fig. 3-14",
        caption: "Test Signal Limitations for Baseline Concept: Acceleration Measurements",
        model: BASELINE,
        isolator_zeta: None,
        overlays: Overlays::TestSignals(Measurement::Acceleration),
    },
    SigmaSpec {
        id: "fig-3-15",
        reproduces: "ACOSS-16 Fig. 3-15",
        caption: "Test Signal Limitations for Advanced Concept: Acceleration Measurements",
        model: ADVANCED,
        isolator_zeta: None,
        overlays: Overlays::TestSignals(Measurement::Acceleration),
    },
    SigmaSpec {
        id: "fig-5-1",
        reproduces: "ACOSS-16 Fig. 5-1",
        caption: "Process Noise Limitations for Baseline Concept: Position Measurements, Test Signal 1",
        model: BASELINE,
        isolator_zeta: None,
        overlays: Overlays::ProcessNoise,
    },
    SigmaSpec {
        id: "fig-5-2",
        reproduces: "ACOSS-16 Fig. 5-2",
        caption: "Process Noise Limitations for Advanced Concept: Position Measurements, Test Signal 1",
        model: ADVANCED,
        isolator_zeta: None,
        overlays: Overlays::ProcessNoise,
    },
];

/// A Bode figure: id, source item, model, channels (output, input), caption.
struct BodeSpec {
    id: &'static str,
    reproduces: &'static str,
    model: &'static str,
    channels: &'static [(usize, usize)],
    caption: &'static str,
}

const BODE_SPECS: &[BodeSpec] = &[
    BodeSpec {
        id: "fig-2-8a",
        reproduces: "ACOSS-16 Fig. 2-8a",
        model: BASELINE,
        channels: &[(0, 0)],
        caption: "Loop Transmission for Concepts 3 and 4: T_x44 to θ_x44 (roll)",
    },
    BodeSpec {
        id: "fig-2-8b",
        reproduces: "ACOSS-16 Fig. 2-8b",
        model: BASELINE,
        channels: &[(1, 1)],
        caption: "Loop Transmission for Concepts 3 and 4: T_y44 to θ_y44 (pitch)",
    },
    BodeSpec {
        id: "fig-2-8c",
        reproduces: "ACOSS-16 Fig. 2-8c",
        model: BASELINE,
        channels: &[(2, 2)],
        caption: "Loop Transmission for Concepts 3 and 4: T_z44 to θ_z44 (yaw)",
    },
    BodeSpec {
        id: "fig-2-10",
        reproduces: "ACOSS-16 Fig. 2-10",
        model: ADVANCED,
        channels: &[(2, 0), (2, 1), (2, 2)],
        caption: "Loop Transmissions for Concept 5: T_x44, T_y44, T_z44 to z position at node 11",
    },
];

/// What differs from the report for every figure built on the published modes.
const PUBLISHED_MODES_NOTE: &str = "The truth here is the set of modes the report prints (Tables 6-1..6-4): the 6 rigid-body modes, the isolator modes the tables omit and the ~60 other flexible modes of the 84-mode NASTRAN model are not public. Mode peaks of the printed modes are reproduced; the curves between peaks, the low-frequency rigid-body 1/s² asymptote and the modes above 100 rad/s are missing.";

/// The catalogue entries of this module.
pub fn entries() -> Vec<Entry> {
    let mut v = Vec::new();
    for b in BODE_SPECS {
        v.push(Entry {
            id: b.id,
            reproduces: b.reproduces,
            kind: Kind::Figure,
            status: Status::Approximated,
            note: if b.model == BASELINE {
                "baseline modes of Tables 6-1/6-2 only; isolator damping 0.005 as in Section 2's plots"
            } else {
                "the 21 modes of Tables 6-3/6-4 only (rigid-body, isolator and unpublished modes missing)"
            },
            run: Some(match b.id {
                "fig-2-8a" => |c| bode_figure(c, "fig-2-8a"),
                "fig-2-8b" => |c| bode_figure(c, "fig-2-8b"),
                "fig-2-8c" => |c| bode_figure(c, "fig-2-8c"),
                _ => |c| bode_figure(c, "fig-2-10"),
            }),
        });
    }
    for s in SIGMA_SPECS {
        v.push(Entry {
            id: s.id,
            reproduces: s.reproduces,
            kind: Kind::Figure,
            status: Status::Approximated,
            note: if s.model == BASELINE {
                "baseline modes of Tables 6-1/6-2 only (rigid-body and unpublished modes missing)"
            } else {
                "the 21 modes of Tables 6-3/6-4 only (rigid-body, isolator and unpublished modes missing)"
            },
            run: Some(sigma_run(s.id)),
        });
    }
    v
}

fn sigma_run(id: &str) -> super::RunFn {
    // One function per id (fn pointers cannot capture); dispatch on the id.
    match id {
        "fig-2-9" => |c| sigma_figure(c, "fig-2-9"),
        "fig-2-11" => |c| sigma_figure(c, "fig-2-11"),
        "fig-3-8" => |c| sigma_figure(c, "fig-3-8"),
        "fig-3-9" => |c| sigma_figure(c, "fig-3-9"),
        "fig-3-12" => |c| sigma_figure(c, "fig-3-12"),
        "fig-3-13" => |c| sigma_figure(c, "fig-3-13"),
        "fig-3-14" => |c| sigma_figure(c, "fig-3-14"),
        "fig-3-15" => |c| sigma_figure(c, "fig-3-15"),
        "fig-5-1" => |c| sigma_figure(c, "fig-5-1"),
        _ => |c| sigma_figure(c, "fig-5-2"),
    }
}

/// The gain unit `output/input` of channel (0, 0).
fn gain_unit(m: &ModalModel) -> String {
    let o = &m.outputs[0].unit;
    let i = &m.inputs[0].unit;
    match (o.is_empty(), i.is_empty()) {
        (false, false) => format!("{o}/({i})"),
        _ => "(unit)".into(),
    }
}

/// A y range in 20-dB steps around the data: from the top of σ₁ (+10 dB) down at most
/// 200 dB, not below the lowest curve.
fn db_range(curves: &[Vec<f64>]) -> (f64, f64) {
    let mut hi = f64::NEG_INFINITY;
    let mut lo = f64::INFINITY;
    for c in curves {
        for &v in c {
            if v.is_finite() {
                hi = hi.max(v);
                lo = lo.min(v);
            }
        }
    }
    let top = ((hi + 10.0) / 20.0).ceil() * 20.0;
    let bottom = ((lo - 5.0) / 20.0).floor() * 20.0;
    (bottom.max(top - 200.0), top)
}

fn model_json(lm: &LoadedModel, isolator_zeta: Option<f64>) -> Value {
    let m = &lm.model;
    json!({
        "name": m.name,
        "source": lm.source,
        "n_modes": m.n_modes(),
        "n_inputs": m.n_inputs(),
        "n_outputs": m.n_outputs(),
        "ilas": m.ilas,
        "inputs": m.inputs.iter().map(|c| format!("{} [{}]", c.name, c.unit)).collect::<Vec<_>>(),
        "outputs": m.outputs.iter().map(|c| format!("{} [{}] ({})", c.name, c.unit, c.kind.as_str())).collect::<Vec<_>>(),
        "isolator_zeta_override": isolator_zeta,
    })
}

fn intensities_json(int: &Intensities) -> Value {
    json!({
        "U1_Nm2_per_Hz": int.u1, "U2_Nms2_per_Hz": int.u2, "W1_Nm2_per_Hz": int.w1, "W2_Nms2_per_Hz": int.w2,
        "R1": int.r1, "R2": int.r2, "R3": int.r3,
        "source": "ACOSS-16 Table 3-2 (W2 OCR-resolved, see assets/printed/table-3-2.toml)",
    })
}

/// Per-mode peak statistics: σ₁ at ω_i, the one-mode bound |c||b|/(2ζω²) and, for each
/// overlay, the square-root SNR at the peak in orders of magnitude.
fn peak_stats(model: &ModalModel, sigma: &SigmaResponse, overlays: &[Overlay]) -> Vec<Value> {
    let s1 = sigma.curve(0);
    model
        .modes
        .iter()
        .filter_map(|m| {
            let i = sigma.omega.iter().position(|w| *w == m.omega_rad_per_s)?;
            let mut o = serde_json::Map::new();
            o.insert("mode".into(), json!(m.id));
            o.insert("omega_rad_per_s".into(), json!(m.omega_rad_per_s));
            o.insert("zeta".into(), json!(m.zeta));
            o.insert("isolator".into(), json!(m.isolator));
            o.insert("sigma1_db".into(), json!(to_db(s1[i])));
            o.insert("one_mode_peak_db".into(), json!(to_db(m.peak_gain())));
            let snr: Vec<Value> = overlays
                .iter()
                .map(|ov| json!({"overlay": ov.name, "log10_sigma1_over_overlay": (s1[i] / ov.values[i]).log10()}))
                .collect();
            if !snr.is_empty() {
                o.insert("sqrt_snr_orders".into(), Value::Array(snr));
            }
            Some(Value::Object(o))
        })
        .collect()
}

/// The report's statements about a figure, with acoss's numbers beside them.
fn statements(spec: &SigmaSpec, model: &ModalModel, sigma: &SigmaResponse, overlays: &[Overlay]) -> Value {
    let s1 = sigma.curve(0);
    let orders = |k: usize| -> Vec<f64> {
        model
            .modes
            .iter()
            .filter(|m| !m.isolator)
            .filter_map(|m| sigma.omega.iter().position(|w| *w == m.omega_rad_per_s))
            .map(|i| (s1[i] / overlays[k].values[i]).log10())
            .collect()
    };
    let range = |v: &[f64]| {
        (
            v.iter().cloned().fold(f64::INFINITY, f64::min),
            v.iter().cloned().fold(f64::NEG_INFINITY, f64::max),
        )
    };
    match (spec.id, spec.overlays) {
        ("fig-3-8", _) => {
            let (a, b) = range(&orders(0));
            let (c, d) = range(&orders(1));
            json!([
                {"report": "Test Signal 1: square-root SNR ranges from roughly 1 to 2.5 orders of magnitude for all mode peaks", "printed_range_orders": [1.0, 2.5], "acoss_range_orders": [a, b]},
                {"report": "Test Signal 2: square-root SNRs for the baseline case now range from roughly 2.5 to 4.5 orders of magnitude", "printed_range_orders": [2.5, 4.5], "acoss_range_orders": [c, d]},
            ])
        }
        ("fig-3-9", _) => {
            let o1 = orders(0);
            let below = o1.iter().filter(|x| **x < 0.0).count();
            let o2 = orders(1);
            json!([
                {"report": "Test Signal 1: square-root SNR is less than 1 for roughly half the modes", "printed_fraction_below_1": 0.5, "acoss_modes_below_1": below, "acoss_modes": o1.len()},
                {"report": "Test Signal 2: all indicated modes should, in principle, be identifiable (square-root SNR > 1)", "acoss_modes_below_1": o2.iter().filter(|x| **x < 0.0).count(), "acoss_min_orders": range(&o2).0},
            ])
        }
        (_, Overlays::ProcessNoise) => {
            let lim_53 = overlays[1].values[0];
            let lim_55 = overlays[2].values[0];
            let mut sat53 = Vec::new();
            let mut sat55 = Vec::new();
            let mut between = Vec::new();
            for m in model.modes.iter().filter(|m| !m.isolator) {
                let Some(i) = sigma.omega.iter().position(|w| *w == m.omega_rad_per_s) else {
                    continue;
                };
                if s1[i] < lim_53 {
                    sat53.push(m.id);
                } else if s1[i] > lim_55 {
                    sat55.push(m.id);
                } else {
                    between.push(m.id);
                }
            }
            let report = if spec.model == BASELINE {
                "only the last four modes satisfy the first condition (5-3)', none satisfy the second condition (5-5)'; the first six modes lie intermediate"
            } else {
                "all but four modes satisfy the first condition (5-3)'"
            };
            json!([{ "report": report, "acoss_satisfy_5_3": sat53, "acoss_intermediate": between, "acoss_satisfy_5_5": sat55 }])
        }
        _ => json!([]),
    }
}

fn describe(spec: &SigmaSpec, lm: &LoadedModel, int: &Intensities, overlays: &[Overlay]) -> String {
    let mut s = format!(
        "## {} — {}\n\nReproduces **{}** (seed `000_ad7e87b8273fd773.txt`).\n\n",
        spec.id, spec.caption, spec.reproduces
    );
    s.push_str(&format!(
        "**Model:** `{}` ({}; {} modes, {}×{}).  \n",
        lm.model.name,
        lm.source,
        lm.model.n_modes(),
        lm.model.n_outputs(),
        lm.model.n_inputs()
    ));
    if let Some(z) = spec.isolator_zeta {
        s.push_str(&format!(
            "**Isolator damping:** ζ = {z} as in the report's Section 2 plots (the model's value is 0.7).  \n"
        ));
    }
    s.push_str("**Curves:** singular values σ₁ ≥ σ₂ ≥ σ₃ of G(jω), position output, in dB; mode numbers at their peaks (`x` = isolator mode).  \n");
    if !overlays.is_empty() {
        s.push_str(&format!(
            "**Intensities (Table 3-2):** U₁ = {:e} (N·m)²/Hz, U₂ = {:e} (N·m·s)²/Hz, W₁ = {:e}, R₁ = {:e}, R₂ = {:e}, R₃ = {:e}.  \n**Reference lines:**\n",
            int.u1, int.u2, int.w1, int.r1, int.r2, int.r3
        ));
        for o in overlays {
            s.push_str(&format!("- {} = `{}`\n", o.name, o.formula));
        }
        s.push_str("\nNoise and test signal are both reflected to the position/torque level (rate noise R₂/ω², acceleration noise R₃/ω⁴; Test Signal 2 is U₂ω² at the torque level). Where σ(G) exceeds a line, its height above the line is the square-root SNR at the output.\n");
    }
    s.push_str(&format!("\n**Differs from the report:** {PUBLISHED_MODES_NOTE}\n"));
    s
}

fn sigma_figure(ctx: &Ctx, id: &str) -> anyhow::Result<Product> {
    let spec = SIGMA_SPECS
        .iter()
        .find(|s| s.id == id)
        .expect("spec exists for every registered id");
    let mut lm = ctx.model_or(spec.model)?;
    if let Some(z) = spec.isolator_zeta {
        lm.model = lm.model.with_isolator_zeta(z);
    }
    let model = &lm.model;
    let omega = log_grid_with_modes(model, OMEGA_RANGE.0, OMEGA_RANGE.1, N_GRID);
    let sigma = ModalResponse::new(model).singular_values(&omega);
    let int = Intensities::table_3_2();
    let overlays: Vec<Overlay> = match spec.overlays {
        Overlays::None => vec![],
        Overlays::TestSignals(m) => test_signal_overlays(&int, m, &omega),
        Overlays::ProcessNoise => process_noise_overlays(&int, ZETA0, &omega),
    };
    let references: Vec<Reference> = overlays
        .iter()
        .enumerate()
        .map(|(k, o)| Reference {
            overlay: o.clone(),
            csv_name: match (spec.overlays, o.test_signal) {
                (Overlays::TestSignals(_), Some(ts)) => format!("sqrt_r_over_u_{}_db", ts.as_str()),
                _ => [
                    "sqrt_r1_over_u1_db",
                    "sqrt_r1_over_w1_db",
                    "sqrt_r1_over_w1_over_2zeta0_db",
                ][k]
                    .to_string(),
            },
            style: reference_style(k, o.test_signal),
        })
        .collect();
    let mut curves: Vec<Vec<f64>> = (0..sigma.k).map(|j| sigma.curve_db(j)).collect();
    for r in &references {
        curves.push(r.overlay.values.iter().map(|v| to_db(*v)).collect());
    }
    let y_range = db_range(&curves);
    let title = format!("{}: {}", spec.id, spec.caption);
    let fig = SigmaFigure {
        id: spec.id,
        title: title.clone(),
        description_md: describe(spec, &lm, &int, &overlays),
        sigma: &sigma,
        model,
        references,
        y_range_db: y_range,
        y_label: "σ(G)".into(),
        gain_unit: gain_unit(model),
    }
    .build();

    let mut j = json_header(spec.id, spec.reproduces, &title);
    j.insert("model".into(), model_json(&lm, spec.isolator_zeta));
    j.insert(
        "inputs".into(),
        json!({
            "grid": {"omega_min_rad_per_s": OMEGA_RANGE.0, "omega_max_rad_per_s": OMEGA_RANGE.1, "n_log_spaced": N_GRID, "n_total_with_mode_frequencies": omega.len()},
            "intensities": if overlays.is_empty() { Value::Null } else { intensities_json(&int) },
            "zeta0": if matches!(spec.overlays, Overlays::ProcessNoise) { json!(ZETA0) } else { Value::Null },
            "overlays": overlays.iter().map(|o| json!({"name": o.name, "formula": o.formula})).collect::<Vec<_>>(),
        }),
    );
    j.insert(
        "headline".into(),
        json!({
            "sigma1_max_db": sigma.curve_db(0).into_iter().fold(f64::NEG_INFINITY, f64::max),
            "mode_peaks": peak_stats(model, &sigma, &overlays),
        }),
    );
    j.insert(
        "comparison".into(),
        if ctx.uses_report_inputs() {
            statements(spec, model, &sigma, &overlays)
        } else {
            json!("model differs from the report's: no printed values to compare")
        },
    );
    j.insert("differs_from_report".into(), json!(PUBLISHED_MODES_NOTE));
    Ok(Product::Figure(Box::new(fig), Value::Object(j)))
}

fn bode_figure(ctx: &Ctx, id: &str) -> anyhow::Result<Product> {
    let spec = BODE_SPECS
        .iter()
        .find(|b| b.id == id)
        .expect("spec exists for every registered id");
    let (reproduces, caption) = (spec.reproduces, spec.caption);
    let mut lm = ctx.model_or(spec.model)?;
    for &(p, q) in spec.channels {
        if p >= lm.model.n_outputs() || q >= lm.model.n_inputs() {
            return bad_input(format!(
                "{}: {id} plots G_{}{} (output {}, input {}), but the model has {} output(s) and {} input(s)",
                lm.source,
                p + 1,
                q + 1,
                p + 1,
                q + 1,
                lm.model.n_outputs(),
                lm.model.n_inputs()
            ));
        }
    }
    let isolator_zeta = if spec.model == BASELINE {
        Some(SECTION2_ISOLATOR_ZETA)
    } else {
        None
    };
    if let Some(z) = isolator_zeta {
        lm.model = lm.model.with_isolator_zeta(z);
    }
    let model = &lm.model;
    let omega = log_grid_with_modes(model, OMEGA_RANGE.0, OMEGA_RANGE.1, N_GRID);
    let bodes: Vec<_> = spec.channels.iter().map(|&(p, q)| bode(model, p, q, &omega)).collect();
    let names: Vec<String> = spec
        .channels
        .iter()
        .map(|&(p, q)| format!("{} → {}", model.inputs[q].name, model.outputs[p].name))
        .collect();
    let mags: Vec<Vec<f64>> = bodes.iter().map(|b| b.magnitude_db.clone()).collect();
    let mag_range = db_range(&mags);
    let title = format!("{id}: {caption}");
    let channel_list = spec
        .channels
        .iter()
        .map(|&(p, q)| {
            format!(
                "G_{}{} (`{}` → `{}`)",
                p + 1,
                q + 1,
                model.inputs[q].name,
                model.outputs[p].name
            )
        })
        .collect::<Vec<_>>()
        .join(", ");
    let mut desc = format!(
        "## {id} — {caption}\n\nReproduces **{reproduces}** (seed `000_ad7e87b8273fd773.txt`): Bode magnitude and phase of {channel_list}.\n\n**Model:** `{}` ({}), all {} modes.  \n",
        model.name,
        lm.source,
        model.n_modes(),
    );
    if let Some(z) = isolator_zeta {
        desc.push_str(&format!(
            "**Isolator damping:** ζ = {z} as in the Section 2 plots (the model's value is 0.7).  \n"
        ));
    }
    if model.ilas && spec.channels.iter().all(|(p, q)| p == q) {
        desc.push_str("ILAS (c = b): the phase stays within [−180°, 0°] and poles and zeros alternate.\n");
    } else {
        desc.push_str("Non-ILAS: the phase is no longer confined to [−180°, 0°] (Section 2, Concept 5).\n");
    }
    desc.push_str(&format!("\n**Differs from the report:** {PUBLISHED_MODES_NOTE}\n"));
    // Mark only the modes that show: one-mode peak |c_p b_q|/(2ζω²) at least 10 % of
    // |G_pq(jω_i)| in some plotted channel (other-axis modes are invisible in an
    // uncoupled channel).
    let shown: Vec<u32> = model
        .modes
        .iter()
        .filter(|m| {
            let Some(i) = omega.iter().position(|w| *w == m.omega_rad_per_s) else {
                return false;
            };
            spec.channels.iter().zip(&bodes).any(|(&(p, q), b)| {
                let g = 10f64.powf(b.magnitude_db[i] / 20.0);
                let peak = (m.c[p] * m.b[q]).abs() / (2.0 * m.zeta * m.omega_rad_per_s.powi(2));
                peak >= 0.1 * g
            })
        })
        .map(|m| m.id)
        .collect();
    let marked = model.with_modes(&shown);
    let (p0, q0) = spec.channels[0];
    let fig = BodeFigure {
        id,
        title: title.clone(),
        description_md: desc,
        channels: spec
            .channels
            .iter()
            .zip(&bodes)
            .zip(&names)
            .map(|((&(p, q), b), n)| (n.clone(), format!("g{}{}", p + 1, q + 1), b))
            .collect(),
        model: &marked,
        mag_range_db: mag_range,
        phase_range_deg: phase_range(&bodes),
        gain_unit: format!("{}/({})", model.outputs[p0].unit, model.inputs[q0].unit),
    }
    .build();
    let phase_min = bodes
        .iter()
        .flat_map(|b| b.phase_deg.iter())
        .cloned()
        .fold(f64::INFINITY, f64::min);
    let phase_max = bodes
        .iter()
        .flat_map(|b| b.phase_deg.iter())
        .cloned()
        .fold(f64::NEG_INFINITY, f64::max);
    let mut j = json_header(id, reproduces, &title);
    j.insert("model".into(), model_json(&lm, isolator_zeta));
    j.insert("modes_marked".into(), json!(shown));
    j.insert(
        "inputs".into(),
        json!({"channels": names, "grid": {"omega_min_rad_per_s": OMEGA_RANGE.0, "omega_max_rad_per_s": OMEGA_RANGE.1, "n": omega.len()}}),
    );
    j.insert(
        "headline".into(),
        json!({
            "phase_min_deg": phase_min,
            "phase_max_deg": phase_max,
            "magnitude_max_db": mags.iter().flatten().cloned().fold(f64::NEG_INFINITY, f64::max),
        }),
    );
    let statement = if model.ilas {
        "Section 2: phase plots for the ILAS case are confined to -180 deg <= phi <= 0 deg"
    } else {
        "Section 2, Concept 5: since this is a non-ILAS concept, phase is no longer confined to -180 deg <= phi <= 0 deg"
    };
    j.insert(
        "comparison".into(),
        json!([{"report": statement, "acoss_phase_range_deg": [phase_min, phase_max]}]),
    );
    j.insert("differs_from_report".into(), json!(PUBLISHED_MODES_NOTE));
    Ok(Product::Figure(Box::new(fig), Value::Object(j)))
}

/// A phase range in 45° steps covering all curves (at least [−225°, 45°]).
fn phase_range(bodes: &[acoss_analyses::freq::Bode]) -> (f64, f64) {
    let lo = bodes
        .iter()
        .flat_map(|b| b.phase_deg.iter())
        .cloned()
        .fold(-180.0, f64::min);
    let hi = bodes
        .iter()
        .flat_map(|b| b.phase_deg.iter())
        .cloned()
        .fold(0.0, f64::max);
    (((lo - 10.0) / 45.0).floor() * 45.0, ((hi + 10.0) / 45.0).ceil() * 45.0)
}
