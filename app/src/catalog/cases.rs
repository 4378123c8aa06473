//! CASES (NASA Langley, seed `002`): the boom stand-in and its animated mode shapes, the
//! impulse response, the sine-dwell campaign, ERA, influence coefficients, the LQG design
//! from the identified model and the time-to-damp test.

use super::{Entry, Kind, Product, Status, Table, json_header, nice_step};
use crate::context::Ctx;
use crate::error::BadInput;
use acoss_analyses::cases::beam::{self, BeamModel, ModeKind, PAPER_FREQUENCIES};
use acoss_analyses::cases::control::{DampTest, LqgCompensator, LqgSettings, design, time_to_damp};
use acoss_analyses::cases::shapes::{StationPoint, StructureModes, from_beam};
use acoss_analyses::cases::sid::{DwellTest, SidOptions, SidResult, dwell_amplitude, identify, peaks, plan};
use acoss_analyses::cases::sim::{CasesConfig, CasesPlant, SensorKind, SensorModel, impulse_response, last_time_above};
use acoss_analyses::cases::{CasesError, CasesPrinted};
use acoss_viz::figure::{Axis, Dash, Figure, Marker, Panel, Series, Style, palette};
use acoss_viz::plane::{Glyph, Part, PlaneFigure, PlanePanel, PointSet};
use acoss_viz::structure::StructureFigure;
use acoss_viz::timeline::{Channel, TimelineFigure};
use serde_json::{Value, json};
use std::collections::HashMap;
use std::sync::{Arc, Mutex, OnceLock};

const FE_NOTE: &str = "the CASES FE model (663 grid points, 2050 beam elements) is not public: a documented 3-D frame stand-in (assets/cases/cases-boom.toml) tuned to the paper's frequency table (within 3.8 %) replaces it";
const DIFF: &str = "**What differs from the paper.** The CASES finite-element model (663 grid points, \
2050 beam elements) is not public; acoss uses a 48-element 3-D Euler–Bernoulli frame stand-in on a free \
rigid orbiter (`assets/cases/cases-boom.toml`), tuned so its first eight flexible modes match the paper's \
frequency table (largest mismatch 3.7 %, 2nd bending X). Sensor and actuator stations, the 12-bit \
converters, the sine-dwell durations and the deflection budget of the tests (1/6 m, so that the largest optical \
range is the paper's 1 m) are stated assumptions; the paper gives the range rule, noise levels and limits.";

/// Product of the cached simulator build.
struct Base {
    cfg: CasesConfig,
    model: BeamModel,
    truth: CasesPlant,
    sm: SensorModel,
    tests: Vec<DwellTest>,
}

/// The identification campaign (cached per seed: several items share it).
struct Campaign {
    base: Arc<Base>,
    sid: SidResult,
    seed: u64,
}

fn cases_err(e: CasesError) -> anyhow::Error {
    match e {
        CasesError::InvalidParameter { .. } => BadInput(format!("{}: {e}", acoss_assets::CASES_BOOM.path)).into(),
        other => anyhow::anyhow!(other),
    }
}

fn base() -> anyhow::Result<Arc<Base>> {
    static BASE: OnceLock<Arc<Base>> = OnceLock::new();
    if let Some(b) = BASE.get() {
        return Ok(b.clone());
    }
    let cfg = CasesConfig::from_toml(acoss_assets::CASES_BOOM.text).map_err(cases_err)?;
    let model = beam::solve(&cfg.boom, 6 + cfg.n_flexible + 8).map_err(cases_err)?;
    let truth = CasesPlant::new(&model, &cfg).map_err(cases_err)?;
    let disc = truth.discrete().map_err(cases_err)?;
    let tests = plan(&truth, &SidOptions::default()).map_err(cases_err)?;
    let pk = peaks(&truth, &disc, &tests);
    let kinds: Vec<SensorKind> = truth.sensors.iter().map(|s| s.kind).collect();
    let sm = SensorModel::from_peaks(&pk, &kinds, &cfg.noise);
    let b = Arc::new(Base {
        cfg,
        model,
        truth,
        sm,
        tests,
    });
    Ok(BASE.get_or_init(|| b).clone())
}

fn seed(ctx: &Ctx) -> u64 {
    ctx.options.seed.unwrap_or(1)
}

/// Campaigns by (seed, ERA order).
type CampaignCache = HashMap<(u64, usize), Arc<Campaign>>;

fn era_order(ctx: &Ctx) -> anyhow::Result<usize> {
    let n = ctx.options.era_order.unwrap_or(SidOptions::default().order);
    if !(2..=40).contains(&n) || !n.is_multiple_of(2) {
        return Err(BadInput(format!("option --era-order = {n}: must be even and in 2..=40")).into());
    }
    Ok(n)
}

fn campaign(ctx: &Ctx) -> anyhow::Result<Arc<Campaign>> {
    static CACHE: OnceLock<Mutex<CampaignCache>> = OnceLock::new();
    let s = seed(ctx);
    let order = era_order(ctx)?;
    let cache = CACHE.get_or_init(|| Mutex::new(HashMap::new()));
    if let Some(c) = cache
        .lock()
        .map_err(|_| anyhow::anyhow!("campaign cache poisoned"))?
        .get(&(s, order))
    {
        return Ok(c.clone());
    }
    let b = base()?;
    let bar = if ctx.show_progress {
        let pb = indicatif::ProgressBar::new_spinner();
        pb.set_message(format!(
            "CASES: {} sine-dwell tests, ERA and influence coefficients (seed {s})",
            b.tests.len()
        ));
        pb.enable_steady_tick(std::time::Duration::from_millis(120));
        Some(pb)
    } else {
        None
    };
    let opts = SidOptions {
        seed: s,
        order,
        ..SidOptions::default()
    };
    let sid = identify(&b.truth, &b.sm, &b.tests, &opts).map_err(cases_err)?;
    if let Some(pb) = bar {
        pb.finish_and_clear();
    }
    let c = Arc::new(Campaign { base: b, sid, seed: s });
    cache
        .lock()
        .map_err(|_| anyhow::anyhow!("campaign cache poisoned"))?
        .insert((s, order), c.clone());
    Ok(c)
}

fn printed() -> anyhow::Result<CasesPrinted> {
    CasesPrinted::from_toml(acoss_assets::CASES_PRINTED.text).map_err(cases_err)
}

macro_rules! dwell_entries {
    ($($k:literal => $f:ident),*) => {
        $(fn $f(ctx: &Ctx) -> anyhow::Result<Product> { sine_dwell(ctx, $k - 1) })*
        fn dwell_entries() -> Vec<Entry> {
            vec![$(Entry {
                id: concat!("cases-sine-dwell-", $k),
                reproduces: concat!("CASES sine-dwell test of flexible mode ", $k, " and 'EFFECTS OF QUANTIZATION'"),
                kind: Kind::Figure,
                status: Status::Approximated,
                note: "best-excited actuator of the mode, forced then free decay at its best sensor; noise, quantisation and the 6 × peak range rule of the paper; stand-in FE model",
                run: Some($f),
            }),*]
        }
    };
}

dwell_entries!(1 => dwell_1, 2 => dwell_2, 3 => dwell_3, 4 => dwell_4, 5 => dwell_5, 6 => dwell_6, 7 => dwell_7, 8 => dwell_8);

/// The catalogue entries.
pub fn entries() -> Vec<Entry> {
    let mut v = vec![
        Entry {
            id: "cases-modes",
            reproduces: "CASES frequency table (modes 7-14) and FE model sketch",
            kind: Kind::Figure,
            status: Status::Approximated,
            note: FE_NOTE,
            run: Some(modes),
        },
        Entry {
            id: "cases-fe-modes",
            reproduces: "CASES 'TABLE - List of frequencies obtained from the FEM and used in the simulations'",
            kind: Kind::Table,
            status: Status::Approximated,
            note: FE_NOTE,
            run: Some(fe_table),
        },
        Entry {
            id: "cases-impulse",
            reproduces: "CASES 'OPEN-LOOP RESPONSE TO AN IMPULSE 1 N-SEC'",
            kind: Kind::Figure,
            status: Status::Approximated,
            note: "1 N·s on the tip thruster (y); tip displacement of the stand-in model",
            run: Some(impulse),
        },
    ];
    v.extend(dwell_entries());
    v.extend([
        Entry {
            id: "cases-era",
            reproduces: "CASES 'SYSTEM IDENTIFICATION RESULTS' (ERA: singular values, stabilisation, MAC)",
            kind: Kind::Figure,
            status: Status::Approximated,
            note: "ERA on the free decays of all 7 actuators per mode, refined by nonlinear least squares; stand-in FE model",
            run: Some(era_figure),
        },
        Entry {
            id: "cases-id",
            reproduces: "CASES 'SYSTEM IDENTIFICATION RESULTS' table (truth / paper / acoss)",
            kind: Kind::Table,
            status: Status::Approximated,
            note: "identified from the simulated campaign at the paper's noise and quantisation; truth = stand-in model",
            run: Some(id_table),
        },
        Entry {
            id: "cases-influence",
            reproduces: "CASES 'ACTUATOR INFLUENCE COEFFICIENTS' (BPER vs BID)",
            kind: Kind::Table,
            status: Status::Approximated,
            note: "least squares and b-coefficient envelope for all 56 mode-actuator pairs, mass-normalised through collocated gyros/accelerometers and compared with the stand-in's FE b (the paper's BPER/BID numbers belong to its unpublished FE model)",
            run: Some(influence_table),
        },
        Entry {
            id: "cases-closed-loop",
            reproduces: "CASES 'CLOSED-LOOP PERFORMANCE' (time to damp)",
            kind: Kind::Figure,
            status: Status::Approximated,
            note: "LQG from the identified model only, run on the truth simulator with noise and quantisation",
            run: Some(closed_loop),
        },
    ]);
    v
}

fn pct(x: f64) -> String {
    format!("{:+.2} %", 100.0 * x)
}

// ---------------------------------------------------------------------------------------
// Mode shapes.

fn stations(cfg: &CasesConfig) -> Vec<StationPoint> {
    vec![
        StationPoint {
            label: "tip: 2 BLT, 3 AMED, 3 gyros, 2 accel".into(),
            node: cfg.station_node(acoss_analyses::cases::sim::Station::Tip),
            kind: "actuator".into(),
        },
        StationPoint {
            label: "mid-boom: 2 AMED, 2 gyros, 1 accel".into(),
            node: cfg.station_node(acoss_analyses::cases::sim::Station::Mid),
            kind: "actuator".into(),
        },
    ]
}

fn mode_table_md(s: &StructureModes, scales: &[f64], paper: Option<&[f64]>) -> String {
    let mut md = String::from("| mode | description | f (Hz) |");
    if paper.is_some() {
        md.push_str(" paper (Hz) | deviation |");
    }
    md.push_str(" display scale |\n|---|---|---|");
    if paper.is_some() {
        md.push_str("---|---|");
    }
    md.push_str("---|\n");
    for (k, m) in s.modes.iter().enumerate() {
        md.push_str(&format!("| {} | {} | {:.4} |", k + 1, m.label, m.freq_hz));
        if let Some(p) = paper {
            md.push_str(&format!(" {:.3} | {} |", p[k], pct(m.freq_hz / p[k] - 1.0)));
        }
        md.push_str(&format!(" ×{:.3e} |\n", scales[k]));
    }
    md
}

fn modes(ctx: &Ctx) -> anyhow::Result<Product> {
    let id = "cases-modes";
    let title = "CASES boom: animated mode shapes";
    let mut j = json_header(id, "CASES frequency table (modes 7-14)", title);
    let (structure, boom): (StructureModes, Option<Arc<Base>>) = match &ctx.structure_override {
        Some((s, _)) => (s.clone(), None),
        None => {
            if ctx.model_override.is_some() {
                return Err(BadInput(
                    "cases-modes: --model must be a structure file (schema = \"acoss-structure-modes/1\", see the README), not a modal model".into(),
                )
                .into());
            }
            let b = base()?;
            let s = from_beam(&b.model, &b.cfg.target_nodes(), &stations(&b.cfg), b.cfg.n_flexible);
            (s, Some(b))
        }
    };
    let scales: Vec<f64> = (0..structure.modes.len())
        .map(|k| structure.display_scale(k, 0.12))
        .collect();
    let paper: Option<Vec<f64>> = boom
        .as_ref()
        .map(|_| PAPER_FREQUENCIES.iter().map(|t| t.freq_hz).collect());
    let mut desc = format!(
        "## {title}\n\nStructure `{}` ({} nodes, {} polylines, {} stations). Each mode is animated on the \
         `phase` timeline over one cycle; displacements are multiplied by the display scale in the table so \
         that the largest is 12 % of the structure's extent ({:.1} {}).\n\n",
        structure.name,
        structure.nodes.len(),
        structure.lines.len(),
        structure.points.len(),
        structure.extent(),
        structure.length_unit
    );
    desc.push_str(&mode_table_md(&structure, &scales, paper.as_deref()));
    if boom.is_some() {
        desc.push_str(
            "\nGreen points: the 24 RAMS targets (with ribs of ±0.6 m so torsion shows); red: the tip and \
             mid-boom stations; grey box: the orbiter (rigid base).\n\n",
        );
        desc.push_str(DIFF);
    }
    // PNG/CSV projections.
    let projections = match &boom {
        Some(b) => boom_projections(id, title, &desc, &b.model, &scales),
        None => generic_projections(id, title, &desc, &structure, &scales),
    };
    j.insert(
        "inputs".into(),
        json!({
            "structure": structure.name,
            "source": match &ctx.structure_override { Some((_, src)) => src.clone(), None => acoss_assets::CASES_BOOM.path.into() },
            "nodes": structure.nodes.len(),
            "frames_per_cycle": 24,
        }),
    );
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
    j.insert("headline".into(), json!({ "modes": modes_json }));
    if let Some(b) = &boom {
        j.insert("boom".into(), serde_json::to_value(&b.cfg.boom)?);
        j.insert(
            "comparison".into(),
            json!({"printed": "frequency table, modes 7-14", "largest_rel_dev": fe_rows(&b.model).iter().map(|r| r.3.abs()).fold(0.0, f64::max)}),
        );
    }
    let sf = StructureFigure {
        id: id.into(),
        description_md: desc,
        structure,
        scales,
        frames_per_cycle: 24,
        projections,
    };
    Ok(Product::Structure(Box::new(sf), Value::Object(j)))
}

fn boom_projections(id: &str, title: &str, desc: &str, model: &BeamModel, scales: &[f64]) -> Figure {
    let p = &model.params;
    let nn = p.n_nodes();
    let x: Vec<f64> = (0..nn).map(|n| p.node_z_m(n)).collect();
    let flex: Vec<_> = model
        .modes
        .iter()
        .filter(|m| m.freq_hz > 0.0)
        .take(scales.len())
        .collect();
    let panels = flex
        .iter()
        .enumerate()
        .map(|(k, m)| {
            let s = scales[k];
            let comp = |d: usize, mul: f64| (0..nn).map(|n| s * mul * m.shape[6 * n + d]).collect::<Vec<f64>>();
            let series = vec![
                Series {
                    name: "u_x (scaled)".into(),
                    csv_name: format!("m{}_ux_scaled_m", k + 1),
                    y: comp(0, 1.0),
                    style: Style::solid(0),
                },
                Series {
                    name: "u_y (scaled)".into(),
                    csv_name: format!("m{}_uy_scaled_m", k + 1),
                    y: comp(1, 1.0),
                    style: Style::solid(1),
                },
                Series {
                    name: "rib-end twist θ_z·0.6 m (scaled)".into(),
                    csv_name: format!("m{}_twist_scaled_m", k + 1),
                    y: comp(5, acoss_analyses::cases::shapes::RIB_HALF_LENGTH_M),
                    style: Style::reference(Dash::Dashed, [44, 160, 44]),
                },
            ];
            let top = series
                .iter()
                .flat_map(|s| s.y.iter())
                .fold(0.0f64, |a, v| a.max(v.abs()))
                .max(1e-9)
                * 1.15;
            Panel {
                name: format!("m{}", k + 1),
                title: format!("mode {}: {} — {:.4} Hz", k + 1, m.description(), m.freq_hz),
                y_axis: Axis::linear("displacement", "m", (-top, top), nice_step(top / 2.0), "y"),
                series,
                markers: vec![],
            }
        })
        .collect();
    Figure {
        id: id.into(),
        title: title.into(),
        description_md: desc.into(),
        x_axis: Axis::linear("position along the boom z", "m", (0.0, p.length_m), 4.0, "z_m"),
        x,
        panels,
    }
}

fn generic_projections(id: &str, title: &str, desc: &str, s: &StructureModes, scales: &[f64]) -> Figure {
    let n = s.nodes.len();
    let x: Vec<f64> = (0..n).map(|i| i as f64).collect();
    let panels = s
        .modes
        .iter()
        .enumerate()
        .map(|(k, m)| {
            let series: Vec<Series> = ["x", "y", "z"]
                .iter()
                .enumerate()
                .map(|(d, name)| Series {
                    name: format!("d{name} (scaled)"),
                    csv_name: format!("m{}_d{name}_scaled", k + 1),
                    y: m.shape.iter().map(|v| scales[k] * v[d]).collect(),
                    style: Style::solid(d),
                })
                .collect();
            let top = series
                .iter()
                .flat_map(|s| s.y.iter())
                .fold(0.0f64, |a, v| a.max(v.abs()))
                .max(1e-9)
                * 1.15;
            Panel {
                name: format!("m{}", k + 1),
                title: format!("mode {}: {} — {:.4} Hz", k + 1, m.label, m.freq_hz),
                y_axis: Axis::linear("displacement", &s.length_unit, (-top, top), nice_step(top / 2.0), "y"),
                series,
                markers: vec![],
            }
        })
        .collect();
    Figure {
        id: id.into(),
        title: title.into(),
        description_md: desc.into(),
        x_axis: Axis::linear(
            "node index",
            "",
            (0.0, (n.max(2) - 1) as f64),
            nice_step(n as f64 / 8.0).max(1.0),
            "node",
        ),
        x,
        panels,
    }
}

/// (mode number 7.., description, model Hz, rel dev vs paper, paper Hz).
fn fe_rows(model: &BeamModel) -> Vec<(usize, String, f64, f64, f64)> {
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

fn fe_table(_ctx: &Ctx) -> anyhow::Result<Product> {
    let b = base()?;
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
        "Model: {} (tuned values and assumptions in the asset file). Six rigid-body modes (1-6) at 0 Hz \
         (free orbiter base). The eight lowest flexible modes come in the paper's order: {}. Next mode: {}.\n",
        acoss_assets::CASES_BOOM.path,
        if order_ok { "yes" } else { "NO" },
        next
    );
    let mut j = json_header(
        "cases-fe-modes",
        "CASES frequency table",
        "CASES FE frequencies: paper vs stand-in",
    );
    j.insert(
        "rows".into(),
        json!(
            rows.iter()
                .map(|r| json!({"mode": r.0, "description": r.1, "paper_hz": r.4, "acoss_hz": r.2, "rel_dev": r.3}))
                .collect::<Vec<_>>()
        ),
    );
    j.insert("paper_order".into(), json!(order_ok));
    Ok(Product::Table(Table {
        id: "cases-fe-modes".into(),
        title: "CASES frequency table: paper vs acoss stand-in".into(),
        header: ["mode", "description", "paper_hz", "acoss_hz", "rel_dev"]
            .iter()
            .map(|s| s.to_string())
            .collect(),
        rows: table_rows,
        notes_md: notes,
        json: Value::Object(j),
    }))
}

// ---------------------------------------------------------------------------------------
// Impulse response.

fn sensor_index(truth: &CasesPlant, name: &str) -> anyhow::Result<usize> {
    truth
        .sensors
        .iter()
        .position(|s| s.name == name)
        .ok_or_else(|| anyhow::anyhow!("no sensor `{name}` in the CASES configuration"))
}

fn impulse(_ctx: &Ctx) -> anyhow::Result<Product> {
    let id = "cases-impulse";
    let title = "CASES open-loop response to a 1 N·s impulse (tip thruster y)";
    let b = base()?;
    let pr = printed()?;
    let truth = &b.truth;
    let disc = truth.discrete().map_err(cases_err)?;
    let a = truth
        .actuators
        .iter()
        .position(|a| a.name == "BLT tip y")
        .ok_or_else(|| anyhow::anyhow!("no actuator `BLT tip y`"))?;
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
    let peak = tip_y.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let top = peak * 1.1;
    let lvl = |v: f64, name: &str, csv: &str, c: [u8; 3]| Series {
        name: name.into(),
        csv_name: csv.into(),
        y: vec![v; x.len()],
        style: Style::reference(Dash::Dashed, c),
    };
    let log_env: Vec<f64> = yy.iter().map(|v| v.abs().max(1e-12).log10()).collect();
    let lo = (noise3.log10() - 1.0).floor();
    let desc = format!(
        "## {title}\n\nIdeal impulse of {} N·s on the tip thruster (modal velocities jump by b·I), free decay of \
         the 6 rigid + 8 flexible modes, noise-free tip displacement seen by the optical head y (target T24, \
         relative to the base).\n\n| quantity | acoss | paper |\n|---|---|---|\n| peak tip displacement | {:.2} cm | — |\n\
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
    let fig = Figure {
        id: id.into(),
        title: title.into(),
        description_md: desc,
        x_axis: Axis::linear("time", "s", (0.0, duration), 500.0, "t_s"),
        x: x.clone(),
        panels: vec![
            Panel {
                name: "tip".into(),
                title: "tip displacement (head y, T24)".into(),
                y_axis: Axis::linear("displacement", "m", (-top, top), nice_step(top / 2.0), "tip_m"),
                series: vec![
                    Series {
                        name: "tip displacement".into(),
                        csv_name: "tip_m".into(),
                        y: yy.clone(),
                        style: Style::solid(0),
                    },
                    lvl(0.01, "+1 cm", "plus_1cm_m", [200, 0, 120]),
                    lvl(-0.01, "−1 cm", "minus_1cm_m", [200, 0, 120]),
                ],
                markers: vec![],
            },
            Panel {
                name: "log".into(),
                title: "log₁₀ |tip displacement|".into(),
                y_axis: Axis::linear(
                    "log₁₀ |y| (y in m)",
                    "",
                    (lo, (top.log10()).ceil()),
                    1.0,
                    "log10_abs_tip",
                ),
                series: vec![
                    Series {
                        name: "log₁₀ |tip displacement|".into(),
                        csv_name: "log10_abs_tip".into(),
                        y: log_env,
                        style: Style::solid(0),
                    },
                    lvl(-2.0, "1 cm", "log10_1cm", [200, 0, 120]),
                    lvl(noise3.log10(), "optical 3σ noise", "log10_noise3", [90, 90, 90]),
                ],
                markers: vec![],
            },
        ],
    };
    let mut j = json_header(id, "CASES 'OPEN-LOOP RESPONSE TO AN IMPULSE 1 N-SEC'", title);
    j.insert("inputs".into(), json!({"impulse_n_s": pr.impulse.impulse_n_s, "actuator": "BLT tip y", "sensor": "T24 head y", "duration_s": duration, "sample_rate_hz": b.cfg.sample_rate_hz}));
    j.insert("headline".into(), json!({"peak_tip_m": peak, "last_above_1cm_s": t_1cm, "last_above_optical_3sigma_s": t_noise, "optical_3sigma_m": noise3,
        "paper_tip_range_m": paper_tip_range_m, "paper_tip_3sigma_m": paper_noise3, "simulator_tip_range_m": b.sm.range[tip]}));
    j.insert(
        "comparison".into(),
        json!({"printed_below_1cm_after_s": pr.impulse.below_1cm_after_s, "printed_undetectable_after_s": pr.impulse.undetectable_after_s,
               "acoss_above_1cm_beyond_printed": t_1cm.map(|t| t > pr.impulse.below_1cm_after_s)}),
    );
    Ok(Product::Figure(Box::new(fig), Value::Object(j)))
}

// ---------------------------------------------------------------------------------------
// Sine dwell.

fn sine_dwell(ctx: &Ctx, k: usize) -> anyhow::Result<Product> {
    let c = campaign(ctx)?;
    let truth = &c.base.truth;
    let tr = &c.sid.traces[k];
    let md = &c.sid.modes[k];
    let id = format!("cases-sine-dwell-{}", k + 1);
    let act = &truth.actuators[tr.test.actuator];
    let sensor = &truth.sensors[tr.sensor];
    let title = format!(
        "CASES sine dwell, flexible mode {} ({}): {} at {:.4} Hz, measured at {}",
        k + 1,
        truth.labels[truth.n_rigid + k],
        act.name,
        tr.test.freq_hz,
        sensor.name
    );
    let unit = sensor.kind.unit();
    let top = tr.y_true.iter().chain(&tr.y_meas).fold(0.0f64, |m, v| m.max(v.abs())) * 1.1;
    let t_dwell = tr.test.n_dwell as f64 * truth.dt_s;
    let t_end = *tr.t_s.last().unwrap_or(&1.0);
    let lsb = c.base.sm.lsb[tr.sensor];
    let main = Figure {
        id: format!("{id}-main"),
        title: "forced response and free decay".into(),
        description_md: String::new(),
        x_axis: Axis::linear("time", "s", (0.0, t_end), nice_step(t_end / 8.0), "t_s"),
        x: tr.t_s.clone(),
        panels: vec![Panel {
            name: "trace".into(),
            title: format!("{} ({unit}); dwell ends at {:.0} s", sensor.name, t_dwell),
            y_axis: Axis::linear(&sensor.name, unit, (-top, top), nice_step(top / 2.0), "y"),
            series: vec![
                Series {
                    name: "measured (noise + quantisation)".into(),
                    csv_name: "y_measured".into(),
                    y: tr.y_meas.clone(),
                    style: Style::solid(1),
                },
                Series {
                    name: "noise free".into(),
                    csv_name: "y_true".into(),
                    y: tr.y_true.clone(),
                    style: Style::reference(Dash::Dashed, [20, 20, 20]),
                },
            ],
            markers: vec![Marker {
                x: t_dwell,
                y: 0.0,
                label: "end of dwell".into(),
            }],
        }],
    };
    let zt0 = *tr.zoom_t_s.first().unwrap_or(&0.0);
    let zt1 = *tr.zoom_t_s.last().unwrap_or(&1.0);
    let ztop = tr
        .zoom_true
        .iter()
        .chain(&tr.zoom_meas)
        .fold(0.0f64, |m, v| m.max(v.abs()))
        * 1.1;
    let zoom = Figure {
        id: format!("{id}-zoom"),
        title: "zoom".into(),
        description_md: String::new(),
        x_axis: Axis::linear("time", "s", (zt0, zt1), nice_step((zt1 - zt0) / 6.0), "t_zoom_s"),
        x: tr.zoom_t_s.clone(),
        panels: vec![Panel {
            name: "zoom".into(),
            title: format!("last two cycles of the dwell at 40 Hz (quantisation step {lsb:.3e} {unit})"),
            y_axis: Axis::linear(
                &sensor.name,
                unit,
                (-ztop.max(lsb), ztop.max(lsb)),
                nice_step(ztop.max(lsb) / 2.0),
                "y_zoom",
            ),
            series: vec![
                Series {
                    name: "measured (zoom)".into(),
                    csv_name: "y_zoom_measured".into(),
                    y: tr.zoom_meas.clone(),
                    style: Style::solid(1),
                },
                Series {
                    name: "noise free (zoom)".into(),
                    csv_name: "y_zoom_true".into(),
                    y: tr.zoom_true.clone(),
                    style: Style::reference(Dash::Dashed, [20, 20, 20]),
                },
            ],
            markers: vec![],
        }],
    };
    let inf = c
        .sid
        .influence
        .iter()
        .find(|i| i.mode == k && i.actuator == tr.test.actuator)
        .copied();
    let pr = printed()?;
    let desc = format!(
        "## {title}\n\nThe actuator drives a sine at its limit ({} {}) at the FE prediction for {:.0} s, then the \
         structure decays freely. Sensor range {:.3e} {unit} (6 × the peak over all {} tests), noise 3σ = {} % of \
         range, quantisation step {:.3e} {unit}.\n\n| | truth | paper | acoss |\n|---|---|---|---|\n\
         | frequency (Hz) | {:.5} | {:.3} | {:.5} |\n| damping (%) | {:.3} | {:.3} | {:.3} |\n\n\
         Residue c·b at this sensor: truth {:+.4e}, least squares {:+.4e}, envelope {:+.4e} (response {:.1} quantisation steps).\n\n\
         The paper's chart shows the mid-boom deflection for mode 8 with the mid torque wheel: about 4 mm peak-to-peak in \
         0.2 mm steps.\n\n{DIFF}",
        act.limit,
        if act.kind == acoss_analyses::cases::sim::ActuatorKind::Thruster {
            "N"
        } else {
            "N·m"
        },
        t_dwell,
        c.base.sm.range[tr.sensor],
        c.base.tests.len(),
        if sensor.kind == SensorKind::Optical {
            c.base.cfg.noise.optical_3sigma_pct
        } else {
            c.base.cfg.noise.inertial_3sigma_pct
        },
        lsb,
        md.freq_true_hz,
        pr.modes[k].freq_paper_hz,
        md.freq_hz,
        100.0 * md.zeta_true,
        pr.modes[k].damp_paper_pct,
        100.0 * md.zeta,
        inf.map(|i| i.residue_true).unwrap_or(f64::NAN),
        inf.map(|i| i.residue_ls).unwrap_or(f64::NAN),
        inf.map(|i| i.residue_envelope).unwrap_or(f64::NAN),
        inf.map(|i| i.response_lsb).unwrap_or(f64::NAN),
    );
    // The paper's quantisation chart: mode 8 (4th bending Y) excited by the mid-boom
    // torque wheel about x, mid-boom optical target seen by head y.
    let chart = if k == 7 {
        let mid_t = c.base.cfg.boom.mid_node() / (c.base.cfg.boom.n_elements / c.base.cfg.n_targets);
        let name = format!("T{mid_t} head y");
        let s = sensor_index(truth, &name)?;
        let a = truth
            .actuators
            .iter()
            .position(|x| x.name == "AMED mid x")
            .ok_or_else(|| anyhow::anyhow!("no actuator `AMED mid x`"))?;
        let scale = c
            .sid
            .tests
            .iter()
            .find(|t| t.mode == k && t.actuator == a)
            .map(|t| t.amplitude / truth.actuators[a].limit)
            .unwrap_or(1.0);
        let amp = scale * dwell_amplitude(truth, k, a, s, t_dwell);
        Some(
            json!({"sensor": name, "actuator": "AMED mid x", "peak_to_peak_m": 2.0 * amp, "quantisation_step_m": c.base.sm.lsb[s],
                    "range_m": c.base.sm.range[s], "steps_per_peak_to_peak": 2.0 * amp / c.base.sm.lsb[s],
                    "printed": "about 4 mm peak-to-peak in about 0.2 mm steps (20 steps; mode 8, mid torque wheel)"}),
        )
    } else {
        None
    };
    let mut j = json_header(&id, "CASES sine-dwell tests; 'EFFECTS OF QUANTIZATION'", &title);
    j.insert("inputs".into(), json!({"mode": k + 1, "actuator": act.name, "sensor": sensor.name, "freq_hz": tr.test.freq_hz, "dwell_s": t_dwell, "seed": c.seed,
        "range": c.base.sm.range[tr.sensor], "sigma": c.base.sm.sigma[tr.sensor], "quantisation_step": lsb}));
    j.insert("headline".into(), json!({"freq_hz": md.freq_hz, "zeta": md.zeta, "freq_rel_err": md.freq_hz / md.freq_true_hz - 1.0, "zeta_rel_err": md.zeta / md.zeta_true - 1.0,
        "residue_true": inf.map(|i| i.residue_true), "residue_ls": inf.map(|i| i.residue_ls), "residue_envelope": inf.map(|i| i.residue_envelope)}));
    j.insert("comparison".into(), json!({"paper_freq_hz": pr.modes[k].freq_paper_hz, "paper_damping_pct": pr.modes[k].damp_paper_pct, "quantisation_chart": chart}));
    let pf = PlaneFigure {
        id: id.clone(),
        title,
        description_md: desc,
        parts: vec![Part::Lines(Box::new(main)), Part::Lines(Box::new(zoom))],
    };
    Ok(Product::Plane(Box::new(pf), Value::Object(j)))
}

// ---------------------------------------------------------------------------------------
// ERA.

fn era_figure(ctx: &Ctx) -> anyhow::Result<Product> {
    let c = campaign(ctx)?;
    let id = "cases-era";
    let title = "CASES ERA: Hankel singular values, stabilisation diagram, MAC";
    let nsv = 40;
    let x: Vec<f64> = (1..=nsv).map(|i| i as f64).collect();
    let sv_series: Vec<Series> = c
        .sid
        .modes
        .iter()
        .enumerate()
        .map(|(k, m)| {
            let s0 = m.era.singular_values[0];
            Series {
                name: format!("mode {} tests", k + 1),
                csv_name: format!("log10_sv_mode{}", k + 1),
                y: (0..nsv)
                    .map(|i| {
                        m.era
                            .singular_values
                            .get(i)
                            .map(|v| (v / s0).max(1e-12).log10())
                            .unwrap_or(f64::NAN)
                    })
                    .collect(),
                style: Style::solid(k),
            }
        })
        .collect();
    let lo = sv_series
        .iter()
        .flat_map(|s| s.y.iter())
        .filter(|v| v.is_finite())
        .fold(0.0f64, |a, v| a.min(*v))
        .floor();
    let order = era_order(ctx)? as f64;
    let svfig = Figure {
        id: format!("{id}-sv"),
        title: "singular values".into(),
        description_md: String::new(),
        x_axis: Axis::linear("index", "", (0.0, nsv as f64 + 1.0), 5.0, "index"),
        x,
        panels: vec![Panel {
            name: "sv".into(),
            title: format!("Hankel singular values σᵢ/σ₁ (order used: {order})"),
            y_axis: Axis::linear("log₁₀ σᵢ/σ₁", "", (lo, 0.5), 1.0, "log10_sv"),
            series: sv_series,
            markers: vec![Marker {
                x: order,
                y: 0.0,
                label: "order".into(),
            }],
        }],
    };
    // Stabilisation diagram on a log-frequency axis, points within ±20 % of each prediction.
    let mut stable = Vec::new();
    let mut unstable = Vec::new();
    let mut max_order = 2usize;
    for m in &c.sid.modes {
        for sp in &m.era.stabilization {
            if (sp.freq_hz / m.freq_true_hz - 1.0).abs() < 0.2 && sp.freq_hz > 0.0 {
                let pt = (sp.freq_hz.log10(), sp.order as f64);
                if sp.stable {
                    stable.push(pt)
                } else {
                    unstable.push(pt)
                }
                max_order = max_order.max(sp.order);
            }
        }
    }
    let truth_lines: Vec<PointSet> = vec![PointSet {
        name: "truth frequencies".into(),
        csv_name: "truth".into(),
        points: c.sid.modes.iter().map(|m| (m.freq_true_hz.log10(), 0.0)).collect(),
        glyph: Glyph::Ring,
        color: [200, 0, 120],
    }];
    let mut sets = vec![
        PointSet {
            name: "stable (Δf < 1 %, Δζ < 5 %)".into(),
            csv_name: "stable".into(),
            points: stable,
            glyph: Glyph::Dot,
            color: palette(0),
        },
        PointSet {
            name: "not stable".into(),
            csv_name: "unstable".into(),
            points: unstable,
            glyph: Glyph::Cross,
            color: [150, 150, 150],
        },
    ];
    sets.extend(truth_lines);
    let stab = PlanePanel {
        name: "stab".into(),
        title: "stabilisation diagram (each mode's tests, ±20 % around the prediction)".into(),
        x_axis: Axis::linear("log₁₀ frequency (f in Hz)", "", (-1.6, 0.6), 0.2, "log10_f"),
        y_axis: Axis::linear("model order", "", (-2.0, max_order as f64 + 2.0), 4.0, "order"),
        curves: vec![],
        sets,
        markers: vec![],
        animation: None,
    };
    // MAC matrix as glyphs.
    let nf = c.sid.modes.len();
    let mut hi = Vec::new();
    let mut mid = Vec::new();
    let mut markers = Vec::new();
    for (i, m) in c.sid.modes.iter().enumerate() {
        for (q, &v) in m.mac_all.iter().enumerate() {
            let pt = ((q + 1) as f64, (i + 1) as f64);
            if v >= 0.9 {
                hi.push(pt);
            } else if v >= 0.05 {
                mid.push(pt);
            }
            if i == q {
                markers.push(Marker {
                    x: pt.0 + 0.3,
                    y: pt.1 - 0.25,
                    label: format!("{v:.4}"),
                });
            }
        }
    }
    let mac = PlanePanel {
        name: "mac".into(),
        title: "MAC(identified, truth): ● ≥ 0.9, ○ 0.05–0.9, blank < 0.05".into(),
        x_axis: Axis::linear("truth flexible mode", "", (0.3, nf as f64 + 2.7), 1.0, "truth_mode"),
        y_axis: Axis::linear(
            "identified flexible mode",
            "",
            (0.3, nf as f64 + 0.7),
            1.0,
            "identified_mode",
        ),
        curves: vec![],
        sets: vec![
            PointSet {
                name: "MAC ≥ 0.9".into(),
                csv_name: "mac_high".into(),
                points: hi,
                glyph: Glyph::Dot,
                color: [44, 160, 44],
            },
            PointSet {
                name: "0.05 ≤ MAC < 0.9".into(),
                csv_name: "mac_mid".into(),
                points: mid,
                glyph: Glyph::Ring,
                color: [230, 110, 20],
            },
        ],
        markers,
        animation: None,
    };
    let mut md = String::from(
        "| mode | f truth (Hz) | f acoss (Hz) | ζ truth (%) | ζ ERA (%) | ζ refined (%) | MAC | EMAC | MPC | decimation | gap order |\n|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for (k, m) in c.sid.modes.iter().enumerate() {
        md.push_str(&format!(
            "| {} | {:.5} | {:.5} | {:.3} | {:.3} | {:.3} | {:.4} | {:.3} | {:.3} | {} | {} |\n",
            k + 1,
            m.freq_true_hz,
            m.freq_hz,
            100.0 * m.zeta_true,
            100.0 * m.era_estimate.1,
            100.0 * m.zeta,
            m.mac_truth,
            m.emac,
            m.mpc,
            m.decimation,
            m.era.gap_order
        ));
    }
    let o = SidOptions {
        order: era_order(ctx)?,
        ..SidOptions::default()
    };
    let desc = format!(
        "## {title}\n\nPer flexible mode, ERA (Juang & Pappa 1985) on the free decays of the 7 sine-dwell tests \
         (one per actuator; block averaging to ≈{} samples per period; {} block rows, up to {} block columns, \
         outputs weighted by 1/range; order {}, `--era-order`; \"gap order\" is the order the largest \
         singular-value gap would choose), of the significant modes near the FE prediction the nearest, then a \
         weighted nonlinear least-squares refinement of its pole and shape (variable projection; up to {} other \
         ERA modes stay in the fit). Seed {}.\n\n{md}\n{DIFF}",
        o.samples_per_cycle, o.block_rows, o.max_block_cols, o.order, o.refine_other_modes, c.seed
    );
    let mut j = json_header(id, "CASES 'SYSTEM IDENTIFICATION RESULTS'", title);
    j.insert("inputs".into(), json!({"seed": c.seed, "samples_per_cycle": o.samples_per_cycle, "block_rows": o.block_rows, "max_block_cols": o.max_block_cols, "order": o.order, "refine": o.refine, "tests": c.sid.tests.len()}));
    j.insert(
        "headline".into(),
        json!(c.sid.modes.iter().map(|m| json!({"mode": m.mode + 1, "freq_hz": m.freq_hz, "zeta": m.zeta, "era_freq_hz": m.era_estimate.0, "era_zeta": m.era_estimate.1,
            "freq_rel_err": m.freq_hz / m.freq_true_hz - 1.0, "zeta_rel_err": m.zeta / m.zeta_true - 1.0, "mac": m.mac_truth, "emac": m.emac, "mpc": m.mpc, "mac_row": m.mac_all, "gap_order": m.era.gap_order})).collect::<Vec<_>>()),
    );
    let pr = printed()?;
    j.insert(
        "comparison".into(),
        json!(
            pr.modes
                .iter()
                .map(
                    |p| json!({"mode": p.mode, "paper_freq_hz": p.freq_paper_hz, "paper_damping_pct": p.damp_paper_pct})
                )
                .collect::<Vec<_>>()
        ),
    );
    let pf = PlaneFigure {
        id: id.into(),
        title: title.into(),
        description_md: desc,
        parts: vec![
            Part::Lines(Box::new(svfig)),
            Part::Plane(Box::new(stab)),
            Part::Plane(Box::new(mac)),
        ],
    };
    Ok(Product::Plane(Box::new(pf), Value::Object(j)))
}

// ---------------------------------------------------------------------------------------
// Tables.

fn id_table(ctx: &Ctx) -> anyhow::Result<Product> {
    let c = campaign(ctx)?;
    let pr = printed()?;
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
         paper = the paper's identified values. Seed {}. Largest acoss errors: frequency {:.2e} relative, damping {:.2} % \
         relative (targets 0.1 % and 10 %); the paper's largest damping error is {:.0} % (mode 1: 1.674 % vs 0.5 %).\n",
        c.seed,
        worst_f,
        100.0 * worst_z,
        100.0 * worst_paper
    );
    let mut j = json_header(
        "cases-id",
        "CASES 'SYSTEM IDENTIFICATION RESULTS'",
        "CASES identification: truth / paper / acoss",
    );
    j.insert("inputs".into(), json!({"seed": c.seed}));
    j.insert(
        "headline".into(),
        json!({"worst_freq_rel_err": worst_f, "worst_zeta_rel_err": worst_z}),
    );
    j.insert(
        "comparison".into(),
        json!({"paper_worst_zeta_rel_err": worst_paper, "targets": {"freq_rel": 1e-3, "zeta_rel": 0.1}}),
    );
    Ok(Product::Table(Table {
        id: "cases-id".into(),
        title: "CASES identification: truth / paper / acoss".into(),
        header: header.iter().map(|s| s.to_string()).collect(),
        rows,
        notes_md: notes,
        json: Value::Object(j),
    }))
}

/// Pairs whose noise-free forced response at the mode's best sensor is at least this many
/// quantisation steps are "well excited".
pub const WELL_EXCITED_LSB: f64 = 4.0;

fn influence_table(ctx: &Ctx) -> anyhow::Result<Product> {
    let c = campaign(ctx)?;
    let truth = &c.base.truth;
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
    let mut j = json_header(
        "cases-influence",
        "CASES 'ACTUATOR INFLUENCE COEFFICIENTS'",
        "CASES influence coefficients",
    );
    j.insert(
        "inputs".into(),
        json!({"seed": c.seed, "well_excited_lsb": WELL_EXCITED_LSB}),
    );
    j.insert(
        "headline".into(),
        json!({"well_excited_pairs": well.len(), "worst_ls_rel_err": worst_ls, "worst_envelope_rel_err": worst_env}),
    );
    j.insert("comparison".into(), json!("the paper's BPER/BID tables belong to its unpublished FE model and actuator order; acoss compares the mass-normalised identified b with its own FE b, as the paper compares BID with BPER"));
    Ok(Product::Table(Table {
        id: "cases-influence".into(),
        title: "CASES actuator influence coefficients (residues c·b)".into(),
        header: header.iter().map(|s| s.to_string()).collect(),
        rows,
        notes_md: notes,
        json: Value::Object(j),
    }))
}

// ---------------------------------------------------------------------------------------
// Closed loop.

/// The default regulator weight scale ρ (see [`LqgSettings::rho`]).
pub const DEFAULT_LQR_WEIGHT: f64 = 2e-4;

/// The closed-loop test for a campaign.
fn closed_loop_test(ctx: &Ctx) -> anyhow::Result<(Arc<Campaign>, LqgSettings, LqgCompensator, DampTest)> {
    let c = campaign(ctx)?;
    let truth = &c.base.truth;
    let rho = ctx.options.lqr_weight.unwrap_or(DEFAULT_LQR_WEIGHT);
    if !(rho.is_finite() && rho > 0.0) {
        return Err(BadInput(format!("option --lqr-weight = {rho}: must be finite and > 0")).into());
    }
    let s = LqgSettings {
        rho,
        process_noise: 1e-2,
        excite_actuator: truth
            .actuators
            .iter()
            .position(|a| a.name == "BLT tip y")
            .ok_or_else(|| anyhow::anyhow!("no actuator `BLT tip y`"))?,
        excite_freq_hz: c.sid.modes[0].freq_hz,
        forcing_s: 60.0,
        total_s: 3000.0,
        tip_sensor: sensor_index(truth, "T24 head y")?,
        threshold_fraction: 0.1,
        seed: c.seed,
    };
    let comp = design(&c.sid.identified, &c.base.sm, &s).map_err(cases_err)?;
    let test = time_to_damp(truth, &c.base.sm, &comp, &s).map_err(cases_err)?;
    Ok((c, s, comp, test))
}

fn closed_loop(ctx: &Ctx) -> anyhow::Result<Product> {
    let id = "cases-closed-loop";
    let title = "CASES closed-loop performance: tip thruster at the first resonance for 60 s, then free decay";
    let (c, s, comp, test) = closed_loop_test(ctx)?;
    let pr = printed()?;
    let truth = &c.base.truth;
    let t = &test.open.t_s;
    let top = test
        .open
        .tip_m
        .iter()
        .chain(&test.closed.tip_m)
        .fold(0.0f64, |m, v| m.max(v.abs()))
        * 1.1;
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
    let mut cmd = Vec::new();
    for (k, (a, name)) in cmd_series.iter().enumerate() {
        cmd.push(Series {
            name: format!("{name} / limit (closed loop)"),
            csv_name: format!("u_{}_over_limit", name.replace(' ', "_").to_lowercase()),
            y: test.closed.u[*a].iter().map(|v| v / limit(*a)).collect(),
            style: Style::solid(k),
        });
    }
    let level = |v: f64, name: &str, csv: &str| Series {
        name: name.into(),
        csv_name: csv.into(),
        y: vec![v; t.len()],
        style: Style::reference(Dash::Dashed, [200, 0, 120]),
    };
    // One panel per run: the tip displacement with the ± threshold (legend names carry
    // `sfx` so the two panels' CSV columns stay distinct).
    let tip_panel = |name: &str, title: &str, curve: &str, k: usize, y: &[f64], sfx: &str| {
        let csv_sfx = if sfx.is_empty() { "" } else { "_2" };
        Panel {
            name: name.into(),
            title: title.into(),
            y_axis: Axis::linear(
                "tip displacement",
                "m",
                (-top, top),
                nice_step(top / 2.0),
                &format!("tip_{name}_m"),
            ),
            series: vec![
                Series {
                    name: curve.into(),
                    csv_name: format!("tip_{name}_m"),
                    y: y.to_vec(),
                    style: Style::solid(k),
                },
                level(
                    test.threshold_m,
                    &format!("threshold (+){sfx}"),
                    &format!("threshold_plus_m{csv_sfx}"),
                ),
                level(
                    -test.threshold_m,
                    &format!("threshold (−){sfx}"),
                    &format!("threshold_minus_m{csv_sfx}"),
                ),
            ],
            markers: vec![],
        }
    };
    let t_end = s.total_s;
    let fig = Figure {
        id: id.into(),
        title: title.into(),
        description_md: String::new(),
        x_axis: Axis::linear("time", "s", (0.0, t_end), 250.0, "t_s"),
        x: t.clone(),
        panels: vec![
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
            Panel {
                name: "commands".into(),
                title: "commands / limit".into(),
                y_axis: Axis::linear("command / limit", "", (-1.1, 1.1), 0.5, "u_over_limit"),
                series: cmd.clone(),
                markers: vec![],
            },
        ],
    };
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
    let desc = format!(
        "## {title}\n\nLQG designed from the **identified** model only (8 modes, 16 states; 2 jets + 5 torque wheels; \
         48 optical channels (24 targets × 2 heads), 5 rate gyros, 3 accelerometers): DLQR at 40 Hz with \
         Q = ρ·diag(1/ω², 0) on the modal displacements (ρ = {}), R = I; steady-state Kalman filter with process \
         noise {} I through the actuators and the sensor noise + quantisation variances. Run on the truth simulator \
         (6 rigid + 8 flexible modes) with noise and quantisation (seed {}). Envelope at release {:.3} m, threshold {:.3} m.\n\n{rows}\n\
         Regulator damping of the identified modes: {}. Largest command / limit after release: {:.2} \
         (saturated {:.2} % of the samples). Riccati residuals: regulator {:.1e}, filter {:.1e}.\n\n{DIFF}",
        s.rho,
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
        comp.regulator_residual,
        comp.filter_residual
    );
    let mut fig = fig;
    fig.description_md = desc;
    let channel = |group: &str, name: &str, k: usize, v: &[f64]| Channel {
        group: group.into(),
        name: name.into(),
        color: palette(k),
        t_s: t.clone(),
        values: v.to_vec(),
    };
    let mut channels = vec![
        channel("tip displacement (m)", "open loop", 0, &test.open.tip_m),
        channel("tip displacement (m)", "closed loop", 2, &test.closed.tip_m),
    ];
    for (k, sr) in cmd.iter().enumerate() {
        channels.push(channel("commands / limit", &sr.name, k, &sr.y));
    }
    let mut j = json_header(id, "CASES 'CLOSED-LOOP PERFORMANCE'", title);
    j.insert("inputs".into(), json!({"lqr_weight": s.rho, "process_noise": s.process_noise, "excitation": "BLT tip y", "excite_freq_hz": s.excite_freq_hz, "forcing_s": s.forcing_s, "total_s": s.total_s, "threshold_fraction": s.threshold_fraction, "seed": c.seed}));
    j.insert("headline".into(), json!({"time_to_damp_open_s": test.open.time_to_damp_s, "time_to_damp_closed_s": test.closed.time_to_damp_s, "speedup": speedup,
        "zeta_equivalent_open": test.open.zeta_equivalent, "zeta_equivalent_closed": test.closed.zeta_equivalent, "max_command_over_limit": test.closed.max_command_ratio,
        "saturated_fraction": test.closed.saturated_fraction, "regulator_zeta": comp.regulator_zeta, "estimator_spectral_radius": comp.estimator_radius,
        "regulator_riccati_residual": comp.regulator_residual, "filter_riccati_residual": comp.filter_residual}));
    j.insert("comparison".into(), json!({"paper_speedup": pr.closed_loop.speedup, "paper_closed_loop_damping_pct": pr.closed_loop.closed_loop_damping_pct}));
    Ok(Product::Timeline(
        Box::new(TimelineFigure { figure: fig, channels }),
        Value::Object(j),
    ))
}
