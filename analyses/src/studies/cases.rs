//! CASES (NASA Langley, seed `002`): the boom stand-in and its animated mode shapes, the
//! impulse response, the sine-dwell campaign, ERA, influence coefficients, the LQG design
//! from the identified model and the time-to-damp test.

use super::{FigureStudy, TableStudy};
use crate::cases::beam::{self, BeamModel, ModeKind, PAPER_FREQUENCIES};
use crate::cases::control::{DampTest, LqgCompensator, LqgSettings, design, time_to_damp};
use crate::cases::shapes::{StationPoint, StructureModes, from_beam};
use crate::cases::sid::{DwellTest, SidOptions, SidResult, dwell_amplitude, identify, peaks, plan};
use crate::cases::sim::{
    ActuatorKind, CasesConfig, CasesPlant, SensorKind, SensorModel, Station, impulse_response, last_time_above,
};
use crate::cases::{CasesError, CasesPrinted};
use crate::fmt::short;
use crate::plot::{
    Curve, Dash, FigureData, Glyph, Guide, LinePanel, LinePlot, Mark, Part, PlanePanel, PlanePoint, PointSet, Quantity,
    Scale, StructurePlot, Timeline, Tone,
};
use serde_json::{Value, json};

/// What differs from the paper in every CASES item.
pub const DIFF: &str = "**What differs from the paper.** The CASES finite-element model (663 grid points, \
2050 beam elements) is not public; acoss uses a 48-element 3-D Euler–Bernoulli frame stand-in on a free \
rigid orbiter (`assets/cases/cases-boom.toml`), tuned so its first eight flexible modes match the paper's \
frequency table (largest mismatch 3.7 %, 2nd bending X). Sensor and actuator stations, the 12-bit \
converters, the sine-dwell durations and the deflection budget of the tests (1/6 m, so that the largest optical \
range is the paper's 1 m) are stated assumptions; the paper gives the range rule, noise levels and limits.";

/// Pairs whose noise-free forced response at the mode's best sensor is at least this many
/// quantisation steps are "well excited".
pub const WELL_EXCITED_LSB: f64 = 4.0;
/// The default regulator weight scale ρ (see [`LqgSettings::rho`]).
pub const DEFAULT_LQR_WEIGHT: f64 = 2e-4;
/// Frames per animated cycle of the mode shapes.
pub const FRAMES_PER_CYCLE: usize = 24;

/// The simulator: configuration, FE stand-in, plant, sensor model and the test plan.
#[derive(Debug, Clone)]
pub struct Bench {
    /// Configuration.
    pub cfg: CasesConfig,
    /// FE stand-in.
    pub model: BeamModel,
    /// The truth plant.
    pub truth: CasesPlant,
    /// Sensor ranges, noise and quantisation.
    pub sm: SensorModel,
    /// The planned sine-dwell tests.
    pub tests: Vec<DwellTest>,
}

/// Builds the simulator from the configuration text (`assets/cases/cases-boom.toml`).
pub fn bench(cfg_text: &str) -> Result<Bench, CasesError> {
    let cfg = CasesConfig::from_toml(cfg_text)?;
    let model = beam::solve(&cfg.boom, 6 + cfg.n_flexible + 8)?;
    let truth = CasesPlant::new(&model, &cfg)?;
    let disc = truth.discrete()?;
    let tests = plan(&truth, &SidOptions::default())?;
    let pk = peaks(&truth, &disc, &tests);
    let kinds: Vec<SensorKind> = truth.sensors.iter().map(|s| s.kind).collect();
    let sm = SensorModel::from_peaks(&pk, &kinds, &cfg.noise);
    Ok(Bench {
        cfg,
        model,
        truth,
        sm,
        tests,
    })
}

/// An identification campaign: the sine dwells simulated with a seed, ERA and refinement.
#[derive(Debug, Clone)]
pub struct Campaign {
    /// The identification results.
    pub sid: SidResult,
    /// Noise seed.
    pub seed: u64,
    /// ERA order.
    pub order: usize,
}

/// Runs the campaign.
pub fn campaign(b: &Bench, seed: u64, order: usize) -> Result<Campaign, CasesError> {
    let opts = SidOptions {
        seed,
        order,
        ..SidOptions::default()
    };
    let sid = identify(&b.truth, &b.sm, &b.tests, &opts)?;
    Ok(Campaign { sid, seed, order })
}

fn pct(x: f64) -> String {
    format!("{:+.2} %", 100.0 * x)
}

fn sensor_index(truth: &CasesPlant, name: &str) -> Result<usize, CasesError> {
    truth
        .sensors
        .iter()
        .position(|s| s.name == name)
        .ok_or_else(|| CasesError::InvalidParameter {
            field: "sensors".into(),
            value: name.into(),
            reason: "no such sensor in the CASES configuration".into(),
        })
}

fn actuator_index(truth: &CasesPlant, name: &str) -> Result<usize, CasesError> {
    truth
        .actuators
        .iter()
        .position(|a| a.name == name)
        .ok_or_else(|| CasesError::InvalidParameter {
            field: "actuators".into(),
            value: name.into(),
            reason: "no such actuator in the CASES configuration".into(),
        })
}

// ---------------------------------------------------------------------------------------
// Mode shapes.

fn stations(cfg: &CasesConfig) -> Vec<StationPoint> {
    vec![
        StationPoint {
            label: "tip: 2 BLT, 3 AMED, 3 gyros, 2 accel".into(),
            node: cfg.station_node(Station::Tip),
            kind: "actuator".into(),
        },
        StationPoint {
            label: "mid-boom: 2 AMED, 2 gyros, 1 accel".into(),
            node: cfg.station_node(Station::Mid),
            kind: "actuator".into(),
        },
    ]
}

/// The boom's structure with its flexible mode shapes.
pub fn boom_structure(b: &Bench) -> StructureModes {
    from_beam(&b.model, &b.cfg.target_nodes(), &stations(&b.cfg), b.cfg.n_flexible)
}

fn mode_table_md(s: &StructureModes, scales: &[f64], paper: Option<&[f64]>) -> String {
    let mut md = String::from("| mode | description | f (Hz) |");
    if paper.is_some() {
        md.push_str(" paper (Hz) | deviation |");
    }
    md.push_str(" scale |\n|---|---|---|");
    if paper.is_some() {
        md.push_str("---|---|");
    }
    md.push_str("---|\n");
    for (k, m) in s.modes.iter().enumerate() {
        md.push_str(&format!("| {} | {} | {:.4} |", k + 1, m.label, m.freq_hz));
        if let Some(p) = paper {
            md.push_str(&format!(" {:.3} | {} |", p[k], pct(m.freq_hz / p[k] - 1.0)));
        }
        md.push_str(&format!(" ×{} |\n", short(scales[k], 3)));
    }
    md
}

/// (mode number 7.., description, model Hz, rel dev vs paper, paper Hz).
pub fn fe_rows(model: &BeamModel) -> Vec<(usize, String, f64, f64, f64)> {
    PAPER_FREQUENCIES
        .iter()
        .enumerate()
        .map(|(k, t)| {
            let m = beam::find_mode(model, t.kind, t.order);
            let f = m.map(|m| m.freq_hz).unwrap_or(f64::NAN);
            let d = m.map(|m| m.description()).unwrap_or_default();
            (7 + k, d, f, f / t.freq_hz - 1.0, t.freq_hz)
        })
        .collect()
}

/// Animated mode shapes of a structure; with `boom` (the CASES stand-in) the paper's
/// frequency table is compared.
pub fn mode_shapes(
    structure: StructureModes,
    source: &str,
    boom: Option<&Bench>,
) -> Result<FigureStudy<Value>, CasesError> {
    let scales: Vec<f64> = (0..structure.modes.len())
        .map(|k| structure.display_scale(k, 0.12))
        .collect();
    let paper: Option<Vec<f64>> = boom.map(|_| PAPER_FREQUENCIES.iter().map(|t| t.freq_hz).collect());
    let mut about = format!(
        "Structure `{}` ({} nodes, {} polylines, {} stations), coordinates in {}. Each mode is animated on the \
         `phase_deg` timeline (degrees of one cycle); displacements are multiplied by the scale in the table so \
         that the largest is 12 % of the structure's extent ({} {}). The PNG shows every mode at its largest \
         deflection, seen from the same camera.\n\n",
        structure.name,
        structure.nodes.len(),
        structure.lines.len(),
        structure.points.len(),
        structure.length_unit,
        crate::fmt::short(structure.extent(), 3),
        structure.length_unit
    );
    about.push_str(&mode_table_md(&structure, &scales, paper.as_deref()));
    if boom.is_some() {
        about.push_str(
            "\nGreen points: the 24 RAMS targets (with ribs of ±0.6 m so torsion shows); red: the tip and \
             mid-boom stations; grey box: the orbiter (rigid base).\n\n",
        );
        about.push_str(DIFF);
    }
    let modes_json: Vec<Value> = structure
        .modes
        .iter()
        .enumerate()
        .map(|(k, m)| {
            let mut o = json!({"mode": k + 1, "label": m.label, "freq_hz": m.freq_hz, "display_scale": scales[k]});
            if let Some(p) = &paper {
                o["paper_freq_hz"] = json!(p[k]);
                o["rel_dev"] = json!(m.freq_hz / p[k] - 1.0);
            }
            o
        })
        .collect();
    let mut record = json!({
        "inputs": {"structure": structure.name, "source": source, "nodes": structure.nodes.len(), "frames_per_cycle": FRAMES_PER_CYCLE},
        "headline": {"modes": modes_json},
    });
    if let Some(b) = boom {
        record["boom"] = serde_json::to_value(&b.cfg.boom).map_err(|e| CasesError::InvalidParameter {
            field: "boom".into(),
            value: String::new(),
            reason: e.to_string(),
        })?;
        record["comparison"] = json!({"printed": "frequency table, modes 7-14", "largest_rel_dev": fe_rows(&b.model).iter().map(|r| r.3.abs()).fold(0.0, f64::max)});
    }
    Ok(FigureStudy {
        caption: if boom.is_some() {
            "CASES boom: animated mode shapes".into()
        } else {
            format!("{}: animated mode shapes", structure.name)
        },
        about_md: about,
        record,
        figure: FigureData::single(Part::Structure(StructurePlot {
            structure,
            scales,
            frames_per_cycle: FRAMES_PER_CYCLE,
        })),
    })
}

/// The paper's frequency table beside the stand-in's.
pub fn fe_table(b: &Bench, cfg_path: &str) -> TableStudy<Value> {
    let rows = fe_rows(&b.model);
    let flex: Vec<_> = b.model.modes.iter().filter(|m| m.kind != ModeKind::Rigid).collect();
    let order_ok = rows
        .iter()
        .zip(flex.iter())
        .all(|(r, m)| (m.freq_hz - r.2).abs() <= 1e-12 * r.2.max(1.0));
    let table_rows: Vec<Vec<String>> = rows
        .iter()
        .map(|r| {
            vec![
                r.0.to_string(),
                r.1.clone(),
                format!("{:.3}", r.4),
                format!("{:.5}", r.2),
                format!("{:+.4}", r.3),
            ]
        })
        .collect();
    let next = flex
        .get(8)
        .map(|m| format!("{} at {:.3} Hz", m.description(), m.freq_hz))
        .unwrap_or_default();
    let notes = format!(
        "Model: {cfg_path} (tuned values and assumptions in the asset file). Six rigid-body modes (1-6) at 0 Hz \
         (free orbiter base). The eight lowest flexible modes come in the paper's order: {}. Next mode: {}.\n",
        if order_ok { "yes" } else { "NO" },
        next
    );
    TableStudy {
        title: "CASES frequency table: paper vs acoss stand-in".into(),
        header: ["mode", "description", "paper_hz", "acoss_hz", "rel_dev"]
            .iter()
            .map(|s| s.to_string())
            .collect(),
        rows: table_rows,
        notes_md: notes,
        record: json!({
            "title": "CASES FE frequencies: paper vs stand-in",
            "rows": rows.iter().map(|r| json!({"mode": r.0, "description": r.1, "paper_hz": r.4, "acoss_hz": r.2, "rel_dev": r.3})).collect::<Vec<_>>(),
            "paper_order": order_ok,
        }),
    }
}

fn time_plot(t: Vec<f64>, panels: Vec<LinePanel>) -> LinePlot {
    let (a, b) = (t.first().copied().unwrap_or(0.0), t.last().copied().unwrap_or(1.0));
    LinePlot {
        x: Quantity::time_s(),
        x_scale: Scale::Linear,
        x_range_hint: Some((a, b)),
        xs: t,
        panels,
        timeline: Timeline::Seconds,
    }
}

fn level(k: usize, name: &str, csv: &str, v: f64, n: usize) -> Curve {
    Curve::reference(k, name, csv, vec![v; n]).with_dash(Dash::Dashed)
}

/// The open-loop response to the paper's impulse on the tip thruster.
pub fn impulse(b: &Bench, pr: &CasesPrinted) -> Result<FigureStudy<Value>, CasesError> {
    let truth = &b.truth;
    let disc = truth.discrete()?;
    let a = actuator_index(truth, "BLT tip y")?;
    let tip = sensor_index(truth, "T24 head y")?;
    let p = truth.sensors.len();
    let duration = 4500.0;
    let n = (duration / truth.dt_s).round() as usize;
    let y = impulse_response(truth, &disc, a, pr.impulse.impulse_n_s, n);
    let tip_y: Vec<f64> = (0..n).map(|k| y[k * p + tip]).collect();
    // Detectability: the simulator's 3σ optical noise at the tip (0.15 % of its range, 6 ×
    // the peak of the identification tests); the paper's tip range is 1 m ("OPTICAL - .04
    // TO 1 M, DEPENDS ON TARGET LOCATION"), i.e. 1.5 mm.
    let paper_tip_range_m = 1.0;
    let noise3 = 3.0 * b.sm.sigma[tip];
    let paper_noise3 = b.cfg.noise.optical_3sigma_pct / 100.0 * paper_tip_range_m;
    let t_1cm = last_time_above(&tip_y, truth.dt_s, 0.01);
    let t_noise = last_time_above(&tip_y, truth.dt_s, noise3);
    let step = 10;
    let x: Vec<f64> = (0..n).step_by(step).map(|k| k as f64 * truth.dt_s).collect();
    let yy: Vec<f64> = (0..n).step_by(step).map(|k| tip_y[k]).collect();
    let nx = x.len();
    let peak = tip_y.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let log_env: Vec<f64> = yy.iter().map(|v| v.abs().max(1e-12).log10()).collect();
    let lo = (noise3.log10() - 1.0).floor();
    let mut p1 = LinePanel::new(
        "tip",
        "tip displacement (head y, T24)",
        Quantity::new("displacement", "m", "tip_m"),
    );
    p1.curves = vec![
        Curve::series(0, "tip displacement", "tip_m", yy),
        level(1, "+1 cm", "plus_1cm_m", 0.01, nx),
        level(1, "−1 cm", "minus_1cm_m", -0.01, nx),
    ];
    let mut p2 = LinePanel::new(
        "log",
        "log₁₀ |tip displacement|",
        Quantity::new("log₁₀ |y| (y in m)", "", "log10_abs_tip"),
    );
    p2.y_range_hint = Some((lo, (peak * 1.1).log10().ceil()));
    p2.y_step_hint = Some(1.0);
    p2.curves = vec![
        Curve::series(0, "log₁₀ |tip displacement|", "log10_abs_tip", log_env),
        level(1, "1 cm", "log10_1cm", -2.0, nx),
        level(2, "optical 3σ noise", "log10_noise3", noise3.log10(), nx),
    ];
    let mut guides = Vec::new();
    if let Some(t) = t_1cm {
        guides.push(Guide {
            at: t,
            label: format!("last above 1 cm: {t:.0} s"),
        });
    }
    p2.x_guides = guides;
    let about = format!(
        "Ideal impulse of {} N·s on the tip thruster (modal velocities jump by b·I), free decay of \
         the 6 rigid + 8 flexible modes, noise-free tip displacement seen by the optical head y (target T24, \
         relative to the base), on the `time` timeline.\n\n| quantity | acoss | paper |\n|---|---|---|\n| peak tip displacement | {:.2} cm | — |\n\
         | last time above 1 cm | {} | \"does not fall below 1 cm for over {} s\" |\n\
         | last time above the optical 3σ noise ({:.2} mm; paper's 1 m tip range: 1.5 mm) | {} | \"does not damp to an undetectable motion for {} s\" |\n\n{DIFF}",
        pr.impulse.impulse_n_s,
        100.0 * peak,
        t_1cm.map(|t| format!("{t:.0} s")).unwrap_or("never".into()),
        pr.impulse.below_1cm_after_s,
        1e3 * noise3,
        t_noise.map(|t| format!("{t:.0} s")).unwrap_or("never".into()),
        pr.impulse.undetectable_after_s,
    );
    Ok(FigureStudy {
        caption: "CASES open-loop response to a 1 N·s impulse (tip thruster y)".into(),
        about_md: about,
        record: json!({
            "inputs": {"impulse_n_s": pr.impulse.impulse_n_s, "actuator": "BLT tip y", "sensor": "T24 head y", "duration_s": duration, "sample_rate_hz": b.cfg.sample_rate_hz},
            "headline": {"peak_tip_m": peak, "last_above_1cm_s": t_1cm, "last_above_optical_3sigma_s": t_noise, "optical_3sigma_m": noise3,
                "paper_tip_range_m": paper_tip_range_m, "paper_tip_3sigma_m": paper_noise3, "simulator_tip_range_m": b.sm.range[tip]},
            "comparison": {"printed_below_1cm_after_s": pr.impulse.below_1cm_after_s, "printed_undetectable_after_s": pr.impulse.undetectable_after_s,
                   "acoss_above_1cm_beyond_printed": t_1cm.map(|t| t > pr.impulse.below_1cm_after_s)},
        }),
        figure: FigureData::single(Part::Lines(time_plot(x, vec![p1, p2]))),
    })
}

/// The sine-dwell test of flexible mode `k` (0-based): forced response and free decay at
/// its best sensor, and a zoom on the last two cycles of the dwell (quantisation).
pub fn sine_dwell(b: &Bench, c: &Campaign, pr: &CasesPrinted, k: usize) -> Result<FigureStudy<Value>, CasesError> {
    let truth = &b.truth;
    let tr = &c.sid.traces[k];
    let md = &c.sid.modes[k];
    let act = &truth.actuators[tr.test.actuator];
    let sensor = &truth.sensors[tr.sensor];
    let caption = format!(
        "CASES sine dwell, flexible mode {} ({}): {} at {:.4} Hz, measured at {}",
        k + 1,
        truth.labels[truth.n_rigid + k],
        act.name,
        tr.test.freq_hz,
        sensor.name
    );
    let unit = sensor.kind.unit();
    let t_dwell = tr.test.n_dwell as f64 * truth.dt_s;
    let lsb = b.sm.lsb[tr.sensor];
    let mut p = LinePanel::new(
        "trace",
        format!("{} ({unit}): forced response, then free decay", sensor.name),
        Quantity::new(sensor.name.clone(), unit, "y"),
    );
    p.curves = vec![
        Curve::series(1, "measured (noise + quantisation)", "y_measured", tr.y_meas.clone()),
        Curve::reference(0, "noise free", "y_true", tr.y_true.clone()).with_dash(Dash::Dashed),
    ];
    p.x_guides = vec![Guide {
        at: t_dwell,
        label: format!("end of dwell ({t_dwell:.0} s)"),
    }];
    let mut z = LinePanel::new(
        "zoom",
        format!(
            "last two cycles of the dwell at 40 Hz (quantisation step {} {unit})",
            short(lsb, 3)
        ),
        Quantity::new(sensor.name.clone(), unit, "y_zoom"),
    );
    z.curves = vec![
        Curve::series(1, "measured (zoom)", "y_zoom_measured", tr.zoom_meas.clone()),
        Curve::reference(0, "noise free (zoom)", "y_zoom_true", tr.zoom_true.clone()).with_dash(Dash::Dashed),
    ];
    let inf = c
        .sid
        .influence
        .iter()
        .find(|i| i.mode == k && i.actuator == tr.test.actuator)
        .copied();
    let about = format!(
        "The actuator drives a sine at its limit ({} {}) at the FE prediction for {:.0} s, then the \
         structure decays freely. Sensor range {} {unit} (6 × the peak over all {} tests), noise 3σ = {} % of \
         range, quantisation step {} {unit}. Both panels are time series on the `time` timeline.\n\n| | truth | paper | acoss |\n|---|---|---|---|\n\
         | frequency (Hz) | {:.5} | {:.3} | {:.5} |\n| damping (%) | {:.3} | {:.3} | {:.3} |\n\n\
         Residue c·b at this sensor: truth {}, least squares {}, envelope {} (response {:.1} quantisation steps).\n\n\
         The paper's chart shows the mid-boom deflection for mode 8 with the mid torque wheel: about 4 mm peak-to-peak in \
         0.2 mm steps.\n\n{DIFF}",
        act.limit,
        if act.kind == ActuatorKind::Thruster {
            "N"
        } else {
            "N·m"
        },
        t_dwell,
        short(b.sm.range[tr.sensor], 3),
        b.tests.len(),
        if sensor.kind == SensorKind::Optical {
            b.cfg.noise.optical_3sigma_pct
        } else {
            b.cfg.noise.inertial_3sigma_pct
        },
        short(lsb, 3),
        md.freq_true_hz,
        pr.modes[k].freq_paper_hz,
        md.freq_hz,
        100.0 * md.zeta_true,
        pr.modes[k].damp_paper_pct,
        100.0 * md.zeta,
        short(inf.map(|i| i.residue_true).unwrap_or(f64::NAN), 5),
        short(inf.map(|i| i.residue_ls).unwrap_or(f64::NAN), 5),
        short(inf.map(|i| i.residue_envelope).unwrap_or(f64::NAN), 5),
        inf.map(|i| i.response_lsb).unwrap_or(f64::NAN),
    );
    // The paper's quantisation chart: mode 8 (4th bending Y) excited by the mid-boom
    // torque wheel about x, mid-boom optical target seen by head y.
    let chart = if k == 7 {
        let mid_t = b.cfg.boom.mid_node() / (b.cfg.boom.n_elements / b.cfg.n_targets);
        let name = format!("T{mid_t} head y");
        let s = sensor_index(truth, &name)?;
        let a = actuator_index(truth, "AMED mid x")?;
        let scale = c
            .sid
            .tests
            .iter()
            .find(|t| t.mode == k && t.actuator == a)
            .map(|t| t.amplitude / truth.actuators[a].limit)
            .unwrap_or(1.0);
        let amp = scale * dwell_amplitude(truth, k, a, s, t_dwell);
        Some(
            json!({"sensor": name, "actuator": "AMED mid x", "peak_to_peak_m": 2.0 * amp, "quantisation_step_m": b.sm.lsb[s],
                    "range_m": b.sm.range[s], "steps_per_peak_to_peak": 2.0 * amp / b.sm.lsb[s],
                    "printed": "about 4 mm peak-to-peak in about 0.2 mm steps (20 steps; mode 8, mid torque wheel)"}),
        )
    } else {
        None
    };
    Ok(FigureStudy {
        caption,
        about_md: about,
        record: json!({
            "inputs": {"mode": k + 1, "actuator": act.name, "sensor": sensor.name, "freq_hz": tr.test.freq_hz, "dwell_s": t_dwell, "seed": c.seed,
                "range": b.sm.range[tr.sensor], "sigma": b.sm.sigma[tr.sensor], "quantisation_step": lsb},
            "headline": {"freq_hz": md.freq_hz, "zeta": md.zeta, "freq_rel_err": md.freq_hz / md.freq_true_hz - 1.0, "zeta_rel_err": md.zeta / md.zeta_true - 1.0,
                "residue_true": inf.map(|i| i.residue_true), "residue_ls": inf.map(|i| i.residue_ls), "residue_envelope": inf.map(|i| i.residue_envelope)},
            "comparison": {"paper_freq_hz": pr.modes[k].freq_paper_hz, "paper_damping_pct": pr.modes[k].damp_paper_pct, "quantisation_chart": chart},
        }),
        figure: FigureData {
            parts: vec![
                Part::Lines(time_plot(tr.t_s.clone(), vec![p])),
                Part::Lines(time_plot(tr.zoom_t_s.clone(), vec![z])),
            ],
        },
    })
}

/// ERA results: Hankel singular values, the stabilisation diagram and the MAC matrix.
pub fn era(c: &Campaign, pr: &CasesPrinted) -> FigureStudy<Value> {
    let nsv = 40;
    let x: Vec<f64> = (1..=nsv).map(|i| i as f64).collect();
    let order = c.order as f64;
    let mut sv = LinePanel::new(
        "sv",
        format!("Hankel singular values σᵢ/σ₁ (order used: {order})"),
        Quantity::new("log₁₀ σᵢ/σ₁", "", "log10_sv"),
    );
    sv.y_step_hint = Some(1.0);
    sv.curves = c
        .sid
        .modes
        .iter()
        .enumerate()
        .map(|(k, m)| {
            let s0 = m.era.singular_values[0];
            Curve::series(
                k,
                format!("mode {} tests", k + 1),
                format!("log10_sv_mode{}", k + 1),
                (0..nsv)
                    .map(|i| {
                        m.era
                            .singular_values
                            .get(i)
                            .map(|v| (v / s0).max(1e-12).log10())
                            .unwrap_or(f64::NAN)
                    })
                    .collect(),
            )
        })
        .collect();
    sv.x_guides = vec![Guide {
        at: order,
        label: format!("ERA order {order}"),
    }];
    let svp = LinePlot {
        x: Quantity::new("index", "", "index"),
        x_scale: Scale::Linear,
        x_range_hint: Some((0.0, nsv as f64 + 1.0)),
        xs: x,
        panels: vec![sv],
        timeline: Timeline::None,
    };
    // Stabilisation diagram on a log-frequency axis, points within ±20 % of each prediction.
    let mut stable = Vec::new();
    let mut unstable = Vec::new();
    let mut max_order = 2usize;
    for (k, m) in c.sid.modes.iter().enumerate() {
        for sp in &m.era.stabilization {
            if (sp.freq_hz / m.freq_true_hz - 1.0).abs() < 0.2 && sp.freq_hz > 0.0 {
                let pt = PlanePoint {
                    x: sp.freq_hz.log10(),
                    y: sp.order as f64,
                    hover: format!(
                        "mode {} tests, order {}: f = {} Hz{}",
                        k + 1,
                        sp.order,
                        short(sp.freq_hz, 5),
                        if sp.stable { " (stable)" } else { "" }
                    ),
                };
                if sp.stable {
                    stable.push(pt)
                } else {
                    unstable.push(pt)
                }
                max_order = max_order.max(sp.order);
            }
        }
    }
    let stab = PlanePanel {
        name: "stab".into(),
        title: "stabilisation diagram (each mode's tests, ±20 % around the prediction)".into(),
        x: Quantity::new("log₁₀ frequency (f in Hz)", "", "log10_f"),
        y: Quantity::new("model order", "", "order"),
        equal_aspect: false,
        window_hint: Some(((-1.6, 0.6), (-2.0, max_order as f64 + 2.0))),
        curves: vec![],
        sets: vec![
            PointSet {
                name: "stable (Δf < 1 %, Δζ < 5 %)".into(),
                csv: "stable".into(),
                glyph: Glyph::Dot,
                tone: Tone::Series(0),
                points: stable,
            },
            PointSet {
                name: "not stable".into(),
                csv: "unstable".into(),
                glyph: Glyph::Cross,
                tone: Tone::Muted,
                points: unstable,
            },
            PointSet {
                name: "truth frequencies".into(),
                csv: "truth".into(),
                glyph: Glyph::Ring,
                tone: Tone::Reference(1),
                points: c
                    .sid
                    .modes
                    .iter()
                    .enumerate()
                    .map(|(k, m)| PlanePoint {
                        x: m.freq_true_hz.log10(),
                        y: 0.0,
                        hover: format!("truth mode {}: f = {} Hz", k + 1, short(m.freq_true_hz, 5)),
                    })
                    .collect(),
            },
        ],
        marks: vec![],
        animation: None,
    };
    // MAC matrix as glyphs, each with its value on hover.
    let nf = c.sid.modes.len();
    let mut hi = Vec::new();
    let mut mid = Vec::new();
    let mut marks = Vec::new();
    for (i, m) in c.sid.modes.iter().enumerate() {
        for (q, &v) in m.mac_all.iter().enumerate() {
            let pt = PlanePoint {
                x: (q + 1) as f64,
                y: (i + 1) as f64,
                hover: format!("MAC(identified {}, truth {}) = {}", i + 1, q + 1, short(v, 4)),
            };
            if i == q {
                marks.push(Mark {
                    x: pt.x,
                    y: pt.y,
                    label: format!("{v:.4}"),
                    hover: pt.hover.clone(),
                });
            }
            if v >= 0.9 {
                hi.push(pt);
            } else if v >= 0.05 {
                mid.push(pt);
            }
        }
    }
    let mac = PlanePanel {
        name: "mac".into(),
        title: "MAC(identified, truth): dot ≥ 0.9, ring 0.05–0.9, blank < 0.05".into(),
        x: Quantity::new("truth flexible mode", "", "truth_mode"),
        y: Quantity::new("identified flexible mode", "", "identified_mode"),
        equal_aspect: true,
        window_hint: Some(((0.3, nf as f64 + 0.7), (0.3, nf as f64 + 0.7))),
        curves: vec![],
        sets: vec![
            PointSet {
                name: "MAC ≥ 0.9".into(),
                csv: "mac_high".into(),
                glyph: Glyph::Dot,
                tone: Tone::Series(2),
                points: hi,
            },
            PointSet {
                name: "0.05 ≤ MAC < 0.9".into(),
                csv: "mac_mid".into(),
                glyph: Glyph::Ring,
                tone: Tone::Series(1),
                points: mid,
            },
        ],
        marks,
        animation: None,
    };
    let mut md = String::from(
        "| mode | f truth (Hz) | f acoss (Hz) | ζ truth (%) | ζ ERA (%) | ζ refined (%) | MAC | gap order |\n|---|---|---|---|---|---|---|---|\n",
    );
    for (k, m) in c.sid.modes.iter().enumerate() {
        md.push_str(&format!(
            "| {} | {:.5} | {:.5} | {:.3} | {:.3} | {:.3} | {:.4} | {} |\n",
            k + 1,
            m.freq_true_hz,
            m.freq_hz,
            100.0 * m.zeta_true,
            100.0 * m.era_estimate.1,
            100.0 * m.zeta,
            m.mac_truth,
            m.era.gap_order
        ));
    }
    let o = SidOptions {
        order: c.order,
        ..SidOptions::default()
    };
    let about = format!(
        "Per flexible mode, ERA (Juang & Pappa 1985) on the free decays of the 7 sine-dwell tests \
         (one per actuator; block averaging to ≈{} samples per period; {} block rows, up to {} block columns, \
         outputs weighted by 1/range; order {}, `--era-order`; \"gap order\" is the order the largest \
         singular-value gap would choose), of the significant modes near the FE prediction the nearest, then a \
         weighted nonlinear least-squares refinement of its pole and shape (variable projection; up to {} other \
         ERA modes stay in the fit). Seed {}. EMAC, MPC and the decimation of every mode are in the JSON.\n\n{md}\n{DIFF}",
        o.samples_per_cycle, o.block_rows, o.max_block_cols, o.order, o.refine_other_modes, c.seed
    );
    FigureStudy {
        caption: "CASES ERA: Hankel singular values, stabilisation diagram, MAC".into(),
        about_md: about,
        record: json!({
            "inputs": {"seed": c.seed, "samples_per_cycle": o.samples_per_cycle, "block_rows": o.block_rows, "max_block_cols": o.max_block_cols, "order": o.order, "refine": o.refine, "tests": c.sid.tests.len()},
            "headline": c.sid.modes.iter().map(|m| json!({"mode": m.mode + 1, "freq_hz": m.freq_hz, "zeta": m.zeta, "era_freq_hz": m.era_estimate.0, "era_zeta": m.era_estimate.1,
                "freq_rel_err": m.freq_hz / m.freq_true_hz - 1.0, "zeta_rel_err": m.zeta / m.zeta_true - 1.0, "mac": m.mac_truth, "emac": m.emac, "mpc": m.mpc, "mac_row": m.mac_all, "gap_order": m.era.gap_order})).collect::<Vec<_>>(),
            "comparison": pr.modes.iter().map(|p| json!({"mode": p.mode, "paper_freq_hz": p.freq_paper_hz, "paper_damping_pct": p.damp_paper_pct})).collect::<Vec<_>>(),
        }),
        figure: FigureData {
            parts: vec![Part::Lines(svp), Part::Plane(stab), Part::Plane(mac)],
        },
    }
}

/// The identification table: truth / paper / acoss.
pub fn id_table(c: &Campaign, pr: &CasesPrinted) -> TableStudy<Value> {
    let header = [
        "mode",
        "freq_true_hz",
        "freq_paper_hz",
        "freq_acoss_hz",
        "damp_true_pct",
        "damp_paper_pct",
        "damp_acoss_pct",
    ];
    let rows: Vec<Vec<String>> = c
        .sid
        .modes
        .iter()
        .zip(&pr.modes)
        .map(|(m, p)| {
            vec![
                (m.mode + 1).to_string(),
                format!("{:.5}", m.freq_true_hz),
                format!("{:.3}", p.freq_paper_hz),
                format!("{:.5}", m.freq_hz),
                format!("{:.3}", 100.0 * m.zeta_true),
                format!("{:.3}", p.damp_paper_pct),
                format!("{:.3}", 100.0 * m.zeta),
            ]
        })
        .collect();
    let worst_f = c
        .sid
        .modes
        .iter()
        .map(|m| (m.freq_hz / m.freq_true_hz - 1.0).abs())
        .fold(0.0, f64::max);
    let worst_z = c
        .sid
        .modes
        .iter()
        .map(|m| (m.zeta / m.zeta_true - 1.0).abs())
        .fold(0.0, f64::max);
    let worst_paper = pr
        .modes
        .iter()
        .map(|p| (p.damp_paper_pct / p.damp_true_pct - 1.0).abs())
        .fold(0.0, f64::max);
    let notes = format!(
        "Truth = the stand-in simulator (its frequencies differ from the paper's by up to 3.7 %, see cases-fe-modes); \
         paper = the paper's identified values. Seed {}. Largest acoss errors: frequency {} relative, damping {:.2} % \
         relative (targets 0.1 % and 10 %); the paper's largest damping error is {:.0} % (mode 1: 1.674 % vs 0.5 %).\n",
        c.seed,
        short(worst_f, 3),
        100.0 * worst_z,
        100.0 * worst_paper
    );
    TableStudy {
        title: "CASES identification: truth / paper / acoss".into(),
        header: header.iter().map(|s| s.to_string()).collect(),
        rows,
        notes_md: notes,
        record: json!({
            "inputs": {"seed": c.seed},
            "headline": {"worst_freq_rel_err": worst_f, "worst_zeta_rel_err": worst_z},
            "comparison": {"paper_worst_zeta_rel_err": worst_paper, "targets": {"freq_rel": 1e-3, "zeta_rel": 0.1}},
        }),
    }
}

/// The influence-coefficient table (residues and mass-normalised b).
pub fn influence_table(b: &Bench, c: &Campaign) -> TableStudy<Value> {
    let truth = &b.truth;
    let header = [
        "mode",
        "actuator",
        "b_true",
        "b_ls",
        "b_envelope",
        "sensor",
        "residue_true",
        "residue_ls",
        "residue_envelope",
        "rel_err_ls",
        "rel_err_envelope",
        "response_lsb",
        "well_excited",
    ];
    let rows: Vec<Vec<String>> = c
        .sid
        .influence
        .iter()
        .map(|i| {
            let rel = |v: f64| {
                if i.response_lsb >= WELL_EXCITED_LSB && i.residue_true != 0.0 {
                    format!("{:+.4}", v / i.residue_true - 1.0)
                } else {
                    "—".into()
                }
            };
            vec![
                (i.mode + 1).to_string(),
                truth.actuators[i.actuator].name.clone(),
                format!("{:+.4e}", i.b_true),
                format!("{:+.4e}", i.b_ls),
                format!("{:+.4e}", i.b_envelope),
                truth.sensors[i.sensor].name.clone(),
                format!("{:+.4e}", i.residue_true),
                format!("{:+.4e}", i.residue_ls),
                format!("{:+.4e}", i.residue_envelope),
                rel(i.residue_ls),
                rel(i.residue_envelope),
                format!("{:.1}", i.response_lsb),
                (i.response_lsb >= WELL_EXCITED_LSB).to_string(),
            ]
        })
        .collect();
    let well: Vec<_> = c
        .sid
        .influence
        .iter()
        .filter(|i| i.response_lsb >= WELL_EXCITED_LSB)
        .collect();
    let worst_ls = well
        .iter()
        .map(|i| (i.residue_ls / i.residue_true - 1.0).abs())
        .fold(0.0, f64::max);
    let worst_env = well
        .iter()
        .map(|i| (i.residue_envelope / i.residue_true - 1.0).abs())
        .fold(0.0, f64::max);
    let norm: Vec<String> = c
        .sid
        .modes
        .iter()
        .map(|m| match m.normalization {
            Some((a, s)) => format!(
                "{}: {} ↔ {}",
                m.mode + 1,
                truth.actuators[a].name,
                truth.sensors[s].name
            ),
            None => format!("{}: none (unit weighted norm)", m.mode + 1),
        })
        .collect();
    let notes = format!(
        "b: the modal influence coefficient of each actuator, mass-normalised like the FE shapes (the paper's BPER \
         vs BID): each identified mode is scaled by its best collocated pair, whose driving-point residue is φ² \
         ({}); the truth's sign is aligned with the identified shape. \
         Residue = c_s·b at the mode's best sensor s (independent of any normalisation). Well excited: forced response ≥ {WELL_EXCITED_LSB} quantisation steps \
         ({} of {} pairs); worst relative error there: least squares {:.2} %, envelope {:.2} %. The envelope method \
         uses y(t) = b[1 − e^(−ζωt)]/(ω·2ζω) at the end of the dwell with ERA's ω, ζ and the sign from the phase. \
         Seed {}.\n",
        norm.join("; "),
        well.len(),
        c.sid.influence.len(),
        100.0 * worst_ls,
        100.0 * worst_env,
        c.seed
    );
    TableStudy {
        title: "CASES actuator influence coefficients (residues c·b)".into(),
        header: header.iter().map(|s| s.to_string()).collect(),
        rows,
        notes_md: notes,
        record: json!({
            "title": "CASES influence coefficients",
            "inputs": {"seed": c.seed, "well_excited_lsb": WELL_EXCITED_LSB},
            "headline": {"well_excited_pairs": well.len(), "worst_ls_rel_err": worst_ls, "worst_envelope_rel_err": worst_env},
            "comparison": "the paper's BPER/BID tables belong to its unpublished FE model and actuator order; acoss compares the mass-normalised identified b with its own FE b, as the paper compares BID with BPER",
        }),
    }
}

/// The closed-loop test settings for a campaign with regulator weight ρ.
pub fn closed_loop_settings(b: &Bench, c: &Campaign, rho: f64) -> Result<LqgSettings, CasesError> {
    let truth = &b.truth;
    Ok(LqgSettings {
        rho,
        process_noise: 1e-2,
        excite_actuator: actuator_index(truth, "BLT tip y")?,
        excite_freq_hz: c.sid.modes[0].freq_hz,
        forcing_s: 60.0,
        total_s: 3000.0,
        tip_sensor: sensor_index(truth, "T24 head y")?,
        threshold_fraction: 0.1,
        seed: c.seed,
    })
}

/// LQG from the identified model and the time-to-damp test on the truth simulator.
pub fn closed_loop(b: &Bench, c: &Campaign, pr: &CasesPrinted, rho: f64) -> Result<FigureStudy<Value>, CasesError> {
    let s = closed_loop_settings(b, c, rho)?;
    let comp: LqgCompensator = design(&c.sid.identified, &b.sm, &s)?;
    let test: DampTest = time_to_damp(&b.truth, &b.sm, &comp, &s)?;
    let truth = &b.truth;
    let t = &test.open.t_s;
    let n = t.len();
    let speedup = match (test.open.time_to_damp_s, test.closed.time_to_damp_s) {
        (Some(o), Some(cl)) if cl > 0.0 => Some(o / cl),
        _ => None,
    };
    let limit = |k: usize| truth.actuators[k].limit;
    let cmd_series: Vec<(usize, &str)> = vec![
        (s.excite_actuator, "BLT tip y"),
        (0, "BLT tip x"),
        (2, "AMED tip x"),
        (5, "AMED mid x"),
    ];
    let tip_panel = |name: &str, title: &str, curve: &str, k: usize, y: &[f64], sfx: &str| {
        let csv_sfx = if sfx.is_empty() { "" } else { "_2" };
        let mut p = LinePanel::new(
            name,
            title,
            Quantity::new("tip displacement", "m", format!("tip_{name}_m")),
        );
        p.curves = vec![
            Curve::series(k, curve, format!("tip_{name}_m"), y.to_vec()),
            level(
                1,
                &format!("threshold (+){sfx}"),
                &format!("threshold_plus_m{csv_sfx}"),
                test.threshold_m,
                n,
            ),
            level(
                1,
                &format!("threshold (−){sfx}"),
                &format!("threshold_minus_m{csv_sfx}"),
                -test.threshold_m,
                n,
            ),
        ];
        p.x_guides = vec![Guide {
            at: s.forcing_s,
            label: format!("release ({} s)", s.forcing_s),
        }];
        p
    };
    let mut cmd = LinePanel::new(
        "commands",
        "commands / limit",
        Quantity::new("command / limit", "", "u_over_limit"),
    );
    cmd.y_range_hint = Some((-1.1, 1.1));
    cmd.y_step_hint = Some(0.5);
    for (k, (a, name)) in cmd_series.iter().enumerate() {
        cmd.curves.push(Curve::series(
            k,
            format!("{name} / limit (closed loop)"),
            format!("u_{}_over_limit", name.replace(' ', "_").to_lowercase()),
            test.closed.u[*a].iter().map(|v| v / limit(*a)).collect(),
        ));
    }
    let panels = vec![
        tip_panel(
            "open",
            "tip displacement, loop open after 60 s (0.5 % damping)",
            "open loop",
            0,
            &test.open.tip_m,
            "",
        ),
        tip_panel(
            "closed",
            "tip displacement, LQG on after 60 s",
            "closed loop",
            2,
            &test.closed.tip_m,
            " ",
        ),
        cmd,
    ];
    let mut rows = String::from("| | open loop | closed loop | paper |\n|---|---|---|---|\n");
    let ttd = |v: Option<f64>| v.map(|t| format!("{t:.0} s")).unwrap_or("not within the run".into());
    rows.push_str(&format!(
        "| time to damp to {:.0} % | {} | {} | closed ≈ open / {:.0} |\n",
        100.0 * s.threshold_fraction,
        ttd(test.open.time_to_damp_s),
        ttd(test.closed.time_to_damp_s),
        pr.closed_loop.speedup
    ));
    rows.push_str(&format!(
        "| equivalent damping | {:.2} % | {:.2} % | {:.1} % / {:.1} % |\n",
        100.0 * test.open.zeta_equivalent,
        100.0 * test.closed.zeta_equivalent,
        pr.closed_loop.open_loop_damping_pct,
        pr.closed_loop.closed_loop_damping_pct
    ));
    rows.push_str(&format!(
        "| speed-up | — | {} | ≈ {:.0}× |\n",
        speedup.map(|v| format!("{v:.1}×")).unwrap_or("—".into()),
        pr.closed_loop.speedup
    ));
    let maxr = test.closed.max_command_ratio.iter().fold(0.0f64, |a, v| a.max(*v));
    let about = format!(
        "LQG designed from the **identified** model only (8 modes, 16 states; 2 jets + 5 torque wheels; \
         48 optical channels (24 targets × 2 heads), 5 rate gyros, 3 accelerometers): DLQR at 40 Hz with \
         Q = ρ·diag(1/ω², 0) on the modal displacements (ρ = {}), R = I; steady-state Kalman filter with process \
         noise {} I through the actuators and the sensor noise + quantisation variances. Run on the truth simulator \
         (6 rigid + 8 flexible modes) with noise and quantisation (seed {}); time series on the `time` timeline. Envelope at release {:.3} m, threshold {:.3} m.\n\n{rows}\n\
         Regulator damping of the identified modes: {}. Largest command / limit after release: {:.2} \
         (saturated {:.2} % of the samples). Riccati residuals: regulator {}, filter {}.\n\n{DIFF}",
        short(s.rho, 3),
        s.process_noise,
        c.seed,
        test.envelope_at_release_m,
        test.threshold_m,
        comp.regulator_zeta
            .iter()
            .map(|z| format!("{:.2} %", 100.0 * z))
            .collect::<Vec<_>>()
            .join(", "),
        maxr,
        100.0 * test.closed.saturated_fraction,
        short(comp.regulator_residual, 2),
        short(comp.filter_residual, 2)
    );
    Ok(FigureStudy {
        caption: "CASES closed-loop performance: tip thruster at the first resonance for 60 s, then free decay".into(),
        about_md: about,
        record: json!({
            "inputs": {"lqr_weight": s.rho, "process_noise": s.process_noise, "excitation": "BLT tip y", "excite_freq_hz": s.excite_freq_hz, "forcing_s": s.forcing_s, "total_s": s.total_s, "threshold_fraction": s.threshold_fraction, "seed": c.seed},
            "headline": {"time_to_damp_open_s": test.open.time_to_damp_s, "time_to_damp_closed_s": test.closed.time_to_damp_s, "speedup": speedup,
                "zeta_equivalent_open": test.open.zeta_equivalent, "zeta_equivalent_closed": test.closed.zeta_equivalent, "max_command_over_limit": test.closed.max_command_ratio,
                "saturated_fraction": test.closed.saturated_fraction, "regulator_zeta": comp.regulator_zeta, "estimator_spectral_radius": comp.estimator_radius,
                "regulator_riccati_residual": comp.regulator_residual, "filter_riccati_residual": comp.filter_residual},
            "comparison": {"paper_speedup": pr.closed_loop.speedup, "paper_closed_loop_damping_pct": pr.closed_loop.closed_loop_damping_pct},
        }),
        figure: FigureData::single(Part::Lines(time_plot(t.clone(), panels))),
    })
}
