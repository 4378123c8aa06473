//! Expected-likelihood surfaces of ACOSS-16 Section 4 (Figs 4-4..4-6) and their extensions:
//! the 3×3 advanced concept and a broad frequency sweep.

use super::{Entry, Kind, Product, Status, json_header, nice_step};
use crate::context::{Ctx, LoadedModel};
use crate::error::BadInput;
use acoss_analyses::ident::bias::{order_mismatch_b2_bias, order_mismatch_w2_bias};
use acoss_analyses::likelihood::expected::KalmanLikelihood;
use acoss_analyses::likelihood::sweep::{Minimum, Surface, coupling, minima, sweep, with_mode};
use acoss_analyses::likelihood::{Discretization, KalmanSetup, LikelihoodError};
use acoss_viz::figure::{Axis, Figure, Marker, Panel, Series, Style};
use acoss_viz::surface::{SurfaceFigure, SurfacePoint};
use indicatif::{ProgressBar, ProgressStyle};
use serde_json::{Value, json};

const BASELINE: &str = "acoss2-baseline";
const ADVANCED: &str = "acoss2-advanced";
/// The identified mode of every default sweep (the first non-isolator roll mode).
const DEFAULT_MODE: u32 = 9;
/// Dips shallower than this (per sample) are rounding wiggles: I* ≈ 40 is computed to
/// ~1e-13, the shallowest physical dips of the broad sweep are ~4e-7.
const DIP_MIN_PROMINENCE: f64 = 1e-9;
/// A dip "is near" a truth mode within this relative frequency distance (4 ζ* for ζ* = 0.5 %:
/// two half-power bandwidths).
const DIP_MATCH: f64 = 0.02;
/// Floor of the stem chart's log₁₀ axis.
const STEM_FLOOR: f64 = -8.0;
/// |κ| below this counts as "nearly orthogonal" influence coefficients (the five such modes of
/// the advanced model have |κ| ≤ 3e-5; the weakest mode with a dip has 5.6e-4).
const KAPPA_ORTHOGONAL: f64 = 1e-4;

fn nearest_index(v: &[f64], x: f64) -> usize {
    v.iter()
        .enumerate()
        .min_by(|a, b| (a.1 - x).abs().total_cmp(&(b.1 - x).abs()))
        .map_or(0, |p| p.0)
}

/// What a sweep item computes.
#[derive(Debug, Clone, Copy)]
struct Spec {
    id: &'static str,
    reproduces: &'static str,
    caption: &'static str,
    model: &'static str,
    /// ω range relative to the truth mode, points.
    omega: (f64, f64, usize),
    /// ζ range relative to the truth mode, points.
    zeta: (f64, f64, usize),
    /// Log-spaced ω grid.
    log_omega: bool,
    /// Kalman filter on (the report's default W_d = W*) or off (W_d = 0).
    filter: bool,
}

const SPECS: &[Spec] = &[
    Spec {
        id: "fig-4-4",
        reproduces: "ACOSS-16 Fig. 4-4",
        caption: "Expected Likelihood Function: Coarse Sweep",
        model: BASELINE,
        omega: (0.8, 1.2, 41),
        zeta: (0.2, 3.0, 41),
        log_omega: false,
        filter: true,
    },
    Spec {
        id: "fig-4-5",
        reproduces: "ACOSS-16 Fig. 4-5",
        caption: "Expected Likelihood Function: Fine Sweep",
        model: BASELINE,
        omega: (0.985, 1.015, 121),
        zeta: (0.6, 1.5, 121),
        log_omega: false,
        filter: true,
    },
    Spec {
        id: "fig-4-6",
        reproduces: "ACOSS-16 Fig. 4-6",
        caption: "Expected Likelihood Function: Fine Sweep, No Process Noise in the Filter (W_d = 0)",
        model: BASELINE,
        omega: (0.985, 1.015, 121),
        zeta: (0.6, 1.5, 121),
        log_omega: false,
        filter: false,
    },
    Spec {
        id: "likelihood-advanced",
        reproduces: "ACOSS-16 Figs. 4-5/4-6 for the advanced concept (3×3, new)",
        caption: "Expected Likelihood Function, Advanced Concept (3×3): Fine Sweep",
        model: ADVANCED,
        omega: (0.985, 1.015, 101),
        zeta: (0.6, 1.5, 101),
        log_omega: false,
        filter: true,
    },
    Spec {
        id: "likelihood-broad-sweep",
        reproduces: "ACOSS-16 remark after Fig. 4-4 (broad frequency sweep, new)",
        caption: "Expected Likelihood Function, Broad Frequency Sweep (advanced concept, 3×3)",
        model: ADVANCED,
        omega: (1.5, 110.0, 1201),
        zeta: (0.5, 2.0, 16),
        log_omega: true,
        filter: true,
    },
];

/// The catalogue entries.
pub fn entries() -> Vec<Entry> {
    SPECS
        .iter()
        .map(|s| Entry {
            id: s.id,
            reproduces: s.reproduces,
            kind: Kind::Figure,
            status: Status::Approximated,
            note: match s.id {
                "fig-4-4" => "the report's 14-mode Shuttle/RMS truth is not public: 7-mode baseline roll axis at 200 Hz, mode 9 swept",
                "fig-4-5" => "as fig-4-4; filter bias here ω −0.10 %, ζ −7.5 % (report's Shuttle case: 2 %, 4 %)",
                "fig-4-6" => "as fig-4-4 with W_d = 0: only the order-mismatch bias is left (ω +0.002 %, ζ +0.8 %)",
                "likelihood-advanced" => "new: 21-mode 3×3 truth, mode 9 swept",
                _ => "new: dips near coupled modes, none near the five modes with κ ≈ 0 (below 1e-4 in magnitude)",
            },
            run: Some(match s.id {
                "fig-4-4" => |c| run(c, "fig-4-4"),
                "fig-4-5" => |c| run(c, "fig-4-5"),
                "fig-4-6" => |c| run(c, "fig-4-6"),
                "likelihood-advanced" => |c| run(c, "likelihood-advanced"),
                _ => |c| run(c, "likelihood-broad-sweep"),
            }),
        })
        .collect()
}

fn lik_err(e: LikelihoodError) -> anyhow::Error {
    match e {
        LikelihoodError::InvalidOption { .. } | LikelihoodError::InvalidModel(_) => {
            anyhow::Error::new(BadInput(e.to_string()))
        }
        other => anyhow::anyhow!(other),
    }
}

/// The truth of a spec: the baseline roll axis (SISO, b₄) or the advanced 3×3 model.
fn truth_model(ctx: &Ctx, spec: &Spec) -> anyhow::Result<LoadedModel> {
    let mut lm = ctx.model_or(spec.model)?;
    if ctx.uses_report_inputs() && spec.model == BASELINE {
        let ids = lm.model.group("roll").map(|g| g.modes.clone()).unwrap_or_default();
        lm.model = lm.model.with_modes(&ids).siso(0, 0);
        lm.source
            .push_str(" (roll axis: torque x → rotation x at node 44, modes 9, 10, 11, 16, 22, 26, 29)");
    }
    Ok(lm)
}

fn setup_json(s: &KalmanSetup) -> Value {
    json!({
        "sample_time_s": s.sample_time_s, "sample_rate_hz": 1.0 / s.sample_time_s, "u0": s.u0, "r0": s.r0,
        "w0_truth": s.w0_truth, "w0_filter": s.w0_filter, "t_id_s": s.t_id_s,
        "discretization": s.discretization,
    })
}

fn minimum_json(m: &Minimum) -> Value {
    json!({
        "omega_rad_per_s": m.omega_rad_per_s, "zeta": m.zeta,
        "bias_omega_pct": m.bias_omega_pct, "bias_zeta_pct": m.bias_zeta_pct,
        "truth_mode": m.truth_mode, "i_star": m.i_star,
        "predicted_sigma_omega_rad_per_s": m.sigma_omega_rad_per_s, "predicted_sigma_zeta": m.sigma_zeta,
        "nr_iterations": m.iterations,
    })
}

/// Displayed height: log₁₀(1 + (I* − min)/s) with s = 1e-4 of the grid's span, so that the
/// narrow valley and the broad plateau are both visible.
fn compress(v: f64, min: f64, span: f64) -> f64 {
    (1.0 + (v - min) / (1e-4 * span).max(f64::MIN_POSITIVE)).log10()
}

/// One 1-D slice through the minimum.
struct Slice<'a> {
    axis: Axis,
    x: Vec<f64>,
    y: Vec<f64>,
    truth_x: f64,
    min_x: f64,
    title: &'a str,
}

fn slice_figure(id: &str, k: usize, s: Slice) -> Figure {
    let top =
        s.y.iter()
            .cloned()
            .filter(|v| v.is_finite())
            .fold(0.0, f64::max)
            .max(1e-300);
    let step = nice_step(top / 5.0);
    let ymax = (top / step).ceil() * step;
    let near = |t: f64| {
        s.x.iter()
            .enumerate()
            .min_by(|a, b| (a.1 - t).abs().total_cmp(&(b.1 - t).abs()))
            .map_or(0, |p| p.0)
    };
    let truth_y = s.y[near(s.truth_x)];
    Figure {
        id: format!("{id}-slice-{k}"),
        title: s.title.into(),
        description_md: String::new(),
        x_axis: s.axis,
        panels: vec![Panel {
            name: format!("slice{k}"),
            title: s.title.into(),
            y_axis: Axis::linear("I* − min I*", "per sample", (0.0, ymax), step, "i_star_minus_min"),
            series: vec![Series {
                name: "I* − min I* (slice through the minimum)".into(),
                csv_name: "i_star_minus_min".into(),
                y: s.y,
                style: Style::solid(0),
            }],
            markers: vec![
                Marker {
                    x: s.truth_x,
                    y: truth_y,
                    label: "truth".into(),
                },
                Marker {
                    x: s.min_x,
                    y: 0.0,
                    label: "min".into(),
                },
            ],
        }],
        x: s.x,
    }
}

/// The remark after Fig. 4-4 as a stem chart over ω: log₁₀|κ_j| at every truth mode j and
/// log₁₀ of the prominence of every dip of I* along ω at the grid damping `zeta[j]`. Stems
/// are drawn as near-vertical segments separated by gaps (NaN).
fn dip_stems(
    id: &str,
    truth: &acoss_analyses::model::ModalModel,
    mode_id: u32,
    surface: &Surface,
    j: usize,
    axis: Axis,
) -> anyhow::Result<Figure> {
    let dips = surface.frequency_dips(j, DIP_MIN_PROMINENCE);
    let kappa = coupling(truth, mode_id).map_err(lik_err)?;
    let (w_lo, w_hi) = (surface.omega[0], surface.omega[surface.omega.len() - 1]);
    // (frequency, which series, log₁₀ height)
    let mut stems: Vec<(f64, usize, f64)> = truth
        .modes
        .iter()
        .zip(&kappa)
        .filter(|(m, _)| m.omega_rad_per_s > w_lo && m.omega_rad_per_s < w_hi)
        .map(|(m, &(_, k))| (m.omega_rad_per_s, 0, k.abs().log10().max(STEM_FLOOR)))
        .chain(
            dips.iter()
                .map(|d| (d.omega_rad_per_s, 1, d.prominence.log10().max(STEM_FLOOR))),
        )
        .collect();
    stems.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut x = Vec::new();
    let mut y = [Vec::new(), Vec::new()];
    for &(w, which, h) in &stems {
        for (xf, yv) in [(1.0 - 1e-6, STEM_FLOOR), (1.0, h), (1.0 + 1e-6, f64::NAN)] {
            x.push(w * xf);
            y[which].push(yv);
            y[1 - which].push(f64::NAN);
        }
    }
    let markers = truth
        .modes
        .iter()
        .zip(&kappa)
        .filter(|(m, k)| k.1.abs() < KAPPA_ORTHOGONAL && m.omega_rad_per_s > w_lo && m.omega_rad_per_s < w_hi)
        .map(|(m, _)| Marker {
            x: m.omega_rad_per_s,
            y: STEM_FLOOR + 0.2,
            label: format!("{} (κ≈0)", m.id),
        })
        .collect();
    let title = format!("dips of I* along ω at ζ = {:.4}: |κ| and prominence", surface.zeta[j]);
    let [yk, yd] = y;
    Ok(Figure {
        id: format!("{id}-dips"),
        title: title.clone(),
        description_md: String::new(),
        x_axis: axis,
        panels: vec![Panel {
            name: "dips".into(),
            title,
            y_axis: Axis::linear(
                "log₁₀ |κ| or log₁₀ prominence",
                "prominence per sample",
                (STEM_FLOOR, 0.5),
                1.0,
                "log10_value",
            ),
            series: vec![
                Series {
                    name: "log₁₀ |κ_j| at truth mode j".into(),
                    csv_name: "log10_abs_kappa".into(),
                    y: yk,
                    style: Style::solid(2),
                },
                Series {
                    name: "log₁₀ prominence of a dip of I*".into(),
                    csv_name: "log10_dip_prominence".into(),
                    y: yd,
                    style: Style {
                        width: 3.0,
                        ..Style::solid(1)
                    },
                },
            ],
            markers,
        }],
        x,
    })
}

fn run(ctx: &Ctx, id: &str) -> anyhow::Result<Product> {
    let spec = SPECS.iter().find(|s| s.id == id).expect("registered");
    let lm = truth_model(ctx, spec)?;
    let truth = &lm.model;
    let mode_id = ctx.options.sweep_mode.unwrap_or(DEFAULT_MODE);
    let tm = truth.mode(mode_id).ok_or_else(|| {
        BadInput(format!(
            "{}: option --mode = {mode_id}: the truth model has no mode {mode_id}",
            lm.source
        ))
    })?;
    let (w_t, z_t) = (tm.omega_rad_per_s, tm.zeta);
    let setup = ctx.kalman_setup(KalmanSetup::report())?;
    // Fig. 4-6: the filter is designed with W_d = 0 (no filter) unless --w0-filter says otherwise.
    let setup = if !spec.filter && ctx.options.w0_filter.is_none() {
        KalmanSetup {
            w0_filter: 0.0,
            ..setup
        }
    } else {
        setup
    };
    let lik = KalmanLikelihood::new(truth, &setup).map_err(lik_err)?;
    let model = truth.with_modes(&[mode_id]);
    // Linear grids are relative to the truth mode; the log grid is absolute (rad/s).
    let grid = |(a, b, n): (f64, f64, usize), log: bool, scale: f64| -> Vec<f64> {
        (0..n)
            .map(|k| {
                let f = k as f64 / (n - 1) as f64;
                if log {
                    a * (b / a).powf(f)
                } else {
                    scale * (a + f * (b - a))
                }
            })
            .collect()
    };
    let omega = grid(spec.omega, spec.log_omega, w_t);
    let zeta = grid(spec.zeta, false, z_t);
    let bar = if ctx.show_progress {
        let b = ProgressBar::new(omega.len() as u64);
        b.set_style(
            ProgressStyle::with_template("{elapsed_precise} [{bar:40}] {pos}/{len} frequencies {msg}")
                .expect("valid template")
                .progress_chars("=> "),
        );
        b.set_message(id.to_string());
        Some(b)
    } else {
        None
    };
    let progress = |k: usize| {
        if let Some(b) = &bar {
            b.set_position(k as u64);
        }
    };
    let surface: Surface = sweep(&lik, &model, mode_id, &omega, &zeta, &progress).map_err(lik_err)?;
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    let max_minima = if spec.log_omega { 12 } else { 3 };
    let mins = minima(&lik, &model, truth, &surface, w_t, z_t, max_minima).map_err(lik_err)?;
    let (gmin, _, _) = surface.grid_min();
    let gmax = surface
        .i_star
        .iter()
        .flatten()
        .cloned()
        .fold(f64::NEG_INFINITY, f64::max);
    let floor = mins.iter().map(|m| m.i_star).fold(gmin, f64::min);
    let span = gmax - floor;
    let z: Vec<Vec<f64>> = surface
        .i_star
        .iter()
        .map(|r| r.iter().map(|&v| compress(v, floor, span)).collect())
        .collect();
    // Slices through the minimum nearest the truth (fine 1-D grids).
    let best = mins.first();
    let (w_hat, z_hat) = best.map_or((w_t, z_t), |m| (m.omega_rad_per_s, m.zeta));
    let (w_lo, w_hi) = (omega[0], omega[omega.len() - 1]);
    let (z_lo, z_hi) = (zeta[0], zeta[zeta.len() - 1]);
    let w_slice = if spec.log_omega {
        grid((w_lo, w_hi, 2001), true, 1.0)
    } else {
        grid((w_lo / w_t, w_hi / w_t, 401), false, w_t)
    };
    let z_slice = grid((z_lo / z_t, z_hi / z_t, 401), false, z_t);
    let eval = |w: f64, zz: f64| {
        lik.evaluate(&with_mode(&model, mode_id, w, zz))
            .map(|e| e.i_star - floor)
    };
    let sw = w_slice
        .iter()
        .map(|&w| eval(w, z_hat))
        .collect::<Result<Vec<_>, _>>()
        .map_err(lik_err)?;
    let sz = z_slice
        .iter()
        .map(|&zz| eval(w_hat, zz))
        .collect::<Result<Vec<_>, _>>()
        .map_err(lik_err)?;
    let omega_axis = if spec.log_omega {
        Axis::omega((omega[0], omega[omega.len() - 1]))
    } else {
        Axis::linear(
            "frequency ω",
            "rad/s",
            (omega[0], omega[omega.len() - 1]),
            nice_step((omega[omega.len() - 1] - omega[0]) / 6.0),
            "omega_rad_per_s",
        )
    };
    let zeta_axis = Axis::linear(
        "damping ratio ζ",
        "",
        (zeta[0], zeta[zeta.len() - 1]),
        nice_step((zeta[zeta.len() - 1] - zeta[0]) / 6.0),
        "zeta",
    );
    let mut slices = vec![
        slice_figure(
            id,
            0,
            Slice {
                axis: omega_axis.clone(),
                x: w_slice,
                y: sw,
                truth_x: w_t,
                min_x: w_hat,
                title: &format!("I* along ω at ζ = {z_hat:.5}"),
            },
        ),
        slice_figure(
            id,
            1,
            Slice {
                axis: zeta_axis.clone(),
                x: z_slice,
                y: sz,
                truth_x: z_t,
                min_x: z_hat,
                title: &format!("I* along ζ at ω = {w_hat:.5} rad/s"),
            },
        ),
    ];
    if spec.log_omega {
        slices.push(dip_stems(
            id,
            truth,
            mode_id,
            &surface,
            nearest_index(&zeta, z_t),
            omega_axis.clone(),
        )?);
    }
    let mut points = vec![SurfacePoint {
        x: w_t,
        y: z_t,
        label: format!("truth mode {mode_id}"),
        color: [230, 30, 30],
    }];
    for (k, m) in mins
        .iter()
        .enumerate()
        .take(if spec.log_omega { 1 } else { usize::MAX })
    {
        points.push(SurfacePoint {
            x: m.omega_rad_per_s,
            y: m.zeta,
            label: if k == 0 {
                "minimum".into()
            } else {
                format!("local min near mode {}", m.truth_mode)
            },
            color: if k == 0 { [255, 255, 255] } else { [255, 160, 0] },
        });
    }
    // The remark after Fig. 4-4: dips along ω at ζ = ζ* near truth modes, none where the
    // influence coefficients are nearly orthogonal (coupling κ ≈ 0).
    let frequency_view = if spec.log_omega {
        let j = nearest_index(&zeta, z_t);
        let dips = surface.frequency_dips(j, DIP_MIN_PROMINENCE);
        let kappa = coupling(truth, mode_id).map_err(lik_err)?;
        let nearest = |w: f64| {
            truth.modes.iter().min_by(|a, b| {
                (a.omega_rad_per_s / w)
                    .ln()
                    .abs()
                    .total_cmp(&(b.omega_rad_per_s / w).ln().abs())
            })
        };
        for d in &dips {
            points.push(SurfacePoint {
                x: d.omega_rad_per_s,
                y: zeta[j],
                label: nearest(d.omega_rad_per_s).map_or("dip".into(), |m| format!("dip (mode {})", m.id)),
                color: [255, 160, 0],
            });
        }
        let per_mode: Vec<Value> = truth
            .modes
            .iter()
            .zip(&kappa)
            .map(|(m, &(_, k))| {
                let dip = dips.iter().find(|d| (d.omega_rad_per_s / m.omega_rad_per_s - 1.0).abs() < DIP_MATCH);
                json!({"mode": m.id, "omega_rad_per_s": m.omega_rad_per_s, "coupling_kappa": k, "dip_within_2pct": dip.is_some(),
                       "dip_omega_rad_per_s": dip.map(|d| d.omega_rad_per_s), "dip_prominence": dip.map(|d| d.prominence)})
            })
            .collect();
        json!({
            "zeta": zeta[j],
            "min_prominence": DIP_MIN_PROMINENCE,
            "match_tolerance_rel": DIP_MATCH,
            "coupling_definition": "κ_j = (b_k·b_j)(c_k·c_j)/(|b_k|²|c_k|²), k the identified mode",
            "dips": dips.iter().map(|d| json!({"omega_rad_per_s": d.omega_rad_per_s, "i_star": d.i_star, "prominence": d.prominence,
                "nearest_truth_mode": nearest(d.omega_rad_per_s).map(|m| m.id)})).collect::<Vec<_>>(),
            "modes": per_mode,
        })
    } else {
        Value::Null
    };
    // (5-35): order-mismatch estimate for the one-mode model (ζ known, ω and b free), SISO.
    let estimate_535 = if truth.n_inputs() == 1 && truth.n_outputs() == 1 {
        let bp: Vec<(f64, f64)> = truth
            .modes
            .iter()
            .filter(|m| m.id != mode_id)
            .map(|m| {
                let bk = tm.b[0] * if truth.ilas { tm.b[0] } else { tm.c[0] };
                let bi = m.b[0] * if truth.ilas { m.b[0] } else { m.c[0] };
                (bi / bk, m.omega_rad_per_s / w_t)
            })
            .collect();
        json!({"note": "(5-35a,b): one-mode SISO model, ζ known, ω and b free (the sweep here frees ω and ζ with b fixed)", "rel_bias_b2": order_mismatch_b2_bias(z_t, &bp), "rel_bias_omega2": order_mismatch_w2_bias(z_t, &bp)})
    } else {
        Value::Null
    };
    // The broad sweep's finding in words (the stem panel shows it).
    let dip_summary = match frequency_view.get("modes").and_then(Value::as_array) {
        Some(modes) => {
            let list = |f: &dyn Fn(&Value) -> bool| {
                modes
                    .iter()
                    .filter(|m| f(m))
                    .filter_map(|m| m["mode"].as_u64())
                    .map(|k| k.to_string())
                    .collect::<Vec<_>>()
                    .join(", ")
            };
            let orth = |m: &Value| m["coupling_kappa"].as_f64().is_some_and(|k| k.abs() < KAPPA_ORTHOGONAL);
            let dip = |m: &Value| m["dip_within_2pct"].as_bool() == Some(true);
            format!(
                " Bottom right: log₁₀|κ_j| of every truth mode (κ_j = (b_k·b_j)(c_k·c_j)/(|b_k|²|c_k|²)) and log₁₀ prominence of every dip of I* along ω at ζ*.\n\n**Broad sweep (remark after Fig. 4-4):** dips within 2 % of modes {}; the nearly orthogonal modes (|κ| < {KAPPA_ORTHOGONAL:e}: {}) have none within 2 % ({} do).",
                list(&dip),
                list(&orth),
                modes.iter().filter(|m| orth(m) && dip(m)).count()
            )
        }
        None => String::new(),
    };
    let desc = format!(
        "## {id} — {}\n\nReproduces **{}** in kind: the expected negative log likelihood I*(ω, ζ) (4-11b)′ of a one-mode identification model (mode {mode_id}'s influence coefficients fixed at their truth values) against the **{}** truth `{}` ({} modes, {}×{}), sampled at {:.0} Hz ({}), U = {:e}, R = {:e}, truth process noise W* = {:e}, filter designed with W_d = {:e}{}. Grid: {} × {} points, ω {:.4}..{:.4} rad/s ({}), ζ {:.5}..{:.5}.\n\nLeft: the surface log₁₀(1 + (I* − min)/(10⁻⁴·span)) in 3-D and as a colour-banded heat map (truth red, minimum white, other local minima orange); middle: slices through the minimum.{}\n\n**Minimum nearest the truth:** {}.\n\n**Differs from the report:** the report's 14-mode Shuttle/RMS truth and its first mode (ω* = 0.5692 rad/s) are not public; the published ACOSS modes are used instead.\n",
        spec.caption,
        spec.reproduces,
        if truth.n_inputs() == 1 { "SISO" } else { "MIMO" },
        truth.name,
        truth.n_modes(),
        truth.n_outputs(),
        truth.n_inputs(),
        1.0 / setup.sample_time_s,
        if setup.discretization == Discretization::SmallT { "small-T forms (4-5a,b)" } else { "exact zero-order hold" },
        setup.u0,
        setup.r0,
        setup.w0_truth,
        setup.w0_filter,
        if setup.w0_filter == 0.0 { " (no Kalman filter)" } else { "" },
        omega.len(),
        zeta.len(),
        omega[0],
        omega[omega.len() - 1],
        if spec.log_omega { "log-spaced" } else { "linear" },
        zeta[0],
        zeta[zeta.len() - 1],
        dip_summary,
        best.map_or("none found on the grid".into(), |m| format!(
            "ω = {:.5} rad/s ({:+.4} %), ζ = {:.5} ({:+.3} %); predicted 1σ after T_ID = {} s: σ_ω = {:.2e} rad/s, σ_ζ = {:.2e}",
            m.omega_rad_per_s, m.bias_omega_pct, m.zeta, m.bias_zeta_pct, setup.t_id_s, m.sigma_omega_rad_per_s, m.sigma_zeta
        ))
    );
    let sf = SurfaceFigure {
        id: id.into(),
        title: format!("{id}: {}", spec.caption),
        description_md: desc,
        x_axis: omega_axis,
        y_axis: zeta_axis,
        x: omega.clone(),
        y: zeta.clone(),
        z,
        z_label: "log₁₀(1 + (I* − min)/(1e-4·span))".into(),
        z_csv: "log10_compressed".into(),
        raw: surface.i_star.clone(),
        raw_csv: "i_star_per_sample".into(),
        points,
        slices,
    };
    let mut j = json_header(id, spec.reproduces, &sf.title);
    j.insert("inputs".into(), json!({
        "truth": {"name": truth.name, "source": lm.source, "n_modes": truth.n_modes()},
        "identified_mode": mode_id, "truth_omega_rad_per_s": w_t, "truth_zeta": z_t,
        "setup": setup_json(&setup),
        "grid": {"omega": [omega[0], omega[omega.len() - 1], omega.len()], "zeta": [zeta[0], zeta[zeta.len() - 1], zeta.len()], "log_omega": spec.log_omega},
    }));
    j.insert("minima".into(), Value::Array(mins.iter().map(minimum_json).collect()));
    j.insert(
        "headline".into(),
        json!({
            "grid_min_i_star": gmin, "grid_max_i_star": gmax, "n_local_minima": mins.len(),
            "frequency_dips_at_truth_zeta": frequency_view,
            "order_mismatch_estimate_5_35": estimate_535,
        }),
    );
    j.insert("comparison".into(), json!(match id {
        "fig-4-5" => "report (14-mode Shuttle truth, not public): minimum biased by 2 % in frequency and 4 % in damping with the filter; here the roll-axis biases are in `minima`",
        "fig-4-6" => "report: with W_d = 0 the minimum matches the truth within the grid increments; here `minima` gives the remaining order-mismatch bias",
        _ => "no printed values (report figures are surface sketches of an unpublished model)",
    }));
    Ok(Product::Surface(Box::new(sf), Value::Object(j)))
}
