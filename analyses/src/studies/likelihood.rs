//! Expected-likelihood surfaces of ACOSS-16 Section 4 (Figs 4-4..4-6) and their extensions:
//! I*(ω, ζ) of a one-mode identification model against a truth, with and without the
//! Kalman filter, its minima (biases), slices and — for a broad frequency sweep — the dips
//! near coupled truth modes (the remark after Fig. 4-4).

use super::{FigureStudy, SourcedModel};
use crate::fmt::short;
use crate::ident::bias::{order_mismatch_b2_bias, order_mismatch_w2_bias};
use crate::likelihood::expected::KalmanLikelihood;
use crate::likelihood::sweep::{Minimum, Surface, coupling, minima, sweep, with_mode};
use crate::likelihood::{Discretization, KalmanSetup, LikelihoodError};
use crate::model::ModalModel;
use crate::plot::{
    Curve, FigureData, LinePanel, LinePlot, Mark, Part, Quantity, Scale, SurfacePlot, SurfacePoint, Timeline, Tone,
};
use serde_json::{Value, json};

/// Dips shallower than this (per sample) are rounding wiggles: I* ≈ 40 is computed to
/// ~1e-13, the shallowest physical dips of the broad sweep are ~4e-7.
pub const DIP_MIN_PROMINENCE: f64 = 1e-9;
/// A dip "is near" a truth mode within this relative frequency distance (4 ζ* for ζ* = 0.5 %:
/// two half-power bandwidths).
pub const DIP_MATCH: f64 = 0.02;
/// Floor of the stem chart's log₁₀ axis.
pub const STEM_FLOOR: f64 = -8.0;
/// |κ| below this counts as "nearly orthogonal" influence coefficients (the five such modes of
/// the advanced model have |κ| ≤ 3e-5; the weakest mode with a dip has 5.6e-4).
pub const KAPPA_ORTHOGONAL: f64 = 1e-4;

/// The grid of a sweep.
#[derive(Debug, Clone, Copy)]
pub struct SweepGrid {
    /// ω: (from, to, points), relative to the truth mode on a linear grid, absolute (rad/s)
    /// on a log grid.
    pub omega: (f64, f64, usize),
    /// ζ: (from, to, points) relative to the truth mode.
    pub zeta: (f64, f64, usize),
    /// Log-spaced ω.
    pub log_omega: bool,
}

/// Settings of a likelihood sweep.
#[derive(Debug, Clone)]
pub struct LikelihoodSettings {
    /// Caption.
    pub caption: String,
    /// The source item, for the prose.
    pub reproduces: String,
    /// The truth mode swept.
    pub mode: u32,
    /// Sampling, intensities, filter.
    pub setup: KalmanSetup,
    /// The grid.
    pub grid: SweepGrid,
    /// The report's statement compared.
    pub comparison: String,
}

fn nearest_index(v: &[f64], x: f64) -> usize {
    v.iter()
        .enumerate()
        .min_by(|a, b| (a.1 - x).abs().total_cmp(&(b.1 - x).abs()))
        .map_or(0, |p| p.0)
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

fn omega_quantity() -> Quantity {
    Quantity::omega()
}

fn zeta_quantity() -> Quantity {
    Quantity::new("damping ratio ζ", "", "zeta")
}

/// A slice through the minimum as a one-panel line plot.
#[allow(clippy::too_many_arguments)]
fn slice(
    name: &str,
    title: String,
    x: Quantity,
    log: bool,
    xs: Vec<f64>,
    y: Vec<f64>,
    truth_x: f64,
    min_x: f64,
) -> LinePlot {
    let near = |t: f64| nearest_index(&xs, t);
    let truth_y = y[near(truth_x)];
    let mut p = LinePanel::new(
        name,
        title,
        Quantity::new("I* − min I*", "per sample", "i_star_minus_min"),
    );
    p.curves = vec![Curve::series(
        0,
        "I* − min I* (slice through the minimum)",
        "i_star_minus_min",
        y,
    )];
    p.marks = vec![
        Mark {
            x: truth_x,
            y: truth_y,
            label: "truth".into(),
            hover: format!(
                "truth: {} = {}, I* − min = {} per sample",
                x.label,
                short(truth_x, 6),
                short(truth_y, 4)
            ),
        },
        Mark {
            x: min_x,
            y: 0.0,
            label: "min".into(),
            hover: format!("minimum: {} = {}", x.label, short(min_x, 6)),
        },
    ];
    let (lo, hi) = (xs[0], xs[xs.len() - 1]);
    LinePlot {
        x,
        x_scale: if log { Scale::Log10 } else { Scale::Linear },
        x_range_hint: Some((lo, hi)),
        xs,
        panels: vec![p],
        timeline: Timeline::None,
    }
}

/// The remark after Fig. 4-4 as a stem chart over ω: log₁₀|κ_j| at every truth mode j and
/// log₁₀ of the prominence of every dip of I* along ω at the grid damping `zeta[j]`. Stems
/// are near-vertical segments separated by gaps (NaN).
fn dip_stems(truth: &ModalModel, mode_id: u32, surface: &Surface, j: usize) -> Result<LinePlot, LikelihoodError> {
    let dips = surface.frequency_dips(j, DIP_MIN_PROMINENCE);
    let kappa = coupling(truth, mode_id)?;
    let (w_lo, w_hi) = (surface.omega[0], surface.omega[surface.omega.len() - 1]);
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
    let marks = truth
        .modes
        .iter()
        .zip(&kappa)
        .filter(|(m, k)| k.1.abs() < KAPPA_ORTHOGONAL && m.omega_rad_per_s > w_lo && m.omega_rad_per_s < w_hi)
        .map(|(m, k)| Mark {
            x: m.omega_rad_per_s,
            y: STEM_FLOOR + 0.2,
            label: format!("{} (κ≈0)", m.id),
            hover: format!(
                "mode {}: ω = {} rad/s, κ = {}",
                m.id,
                short(m.omega_rad_per_s, 5),
                short(k.1, 3)
            ),
        })
        .collect();
    let title = format!("dips of I* along ω at ζ = {:.4}: |κ| and prominence", surface.zeta[j]);
    let [yk, yd] = y;
    let mut p = LinePanel::new(
        "dips",
        title,
        Quantity::new("log₁₀ |κ| or log₁₀ prominence", "prominence per sample", "log10_value"),
    );
    p.y_range_hint = Some((STEM_FLOOR, 0.5));
    p.y_step_hint = Some(1.0);
    p.curves = vec![
        Curve::series(2, "log₁₀ |κ_j| at truth mode j", "log10_abs_kappa", yk),
        Curve::series(1, "log₁₀ prominence of a dip of I*", "log10_dip_prominence", yd),
    ];
    p.marks = marks;
    let (lo, hi) = (x.first().copied().unwrap_or(w_lo), x.last().copied().unwrap_or(w_hi));
    Ok(LinePlot {
        x: omega_quantity(),
        x_scale: Scale::Log10,
        x_range_hint: Some((w_lo.min(lo), w_hi.max(hi))),
        xs: x,
        panels: vec![p],
        timeline: Timeline::None,
    })
}

/// The sweep of I*(ω, ζ) of mode `s.mode` against `lm` (the truth), with minima, slices,
/// and — on a log grid — the dips along ω.
pub fn likelihood_surface(
    lm: &SourcedModel,
    s: &LikelihoodSettings,
    progress: &(dyn Fn(usize) + Sync),
) -> Result<FigureStudy<Value>, LikelihoodError> {
    let truth = &lm.model;
    let mode_id = s.mode;
    let tm = truth.mode(mode_id).ok_or_else(|| {
        LikelihoodError::InvalidModel(format!("the truth model has no mode {mode_id} (option --mode)"))
    })?;
    let (w_t, z_t) = (tm.omega_rad_per_s, tm.zeta);
    let setup = s.setup;
    let lik = KalmanLikelihood::new(truth, &setup)?;
    let model = truth.with_modes(&[mode_id]);
    let grid = |(a, b, n): (f64, f64, usize), log: bool, scale: f64| -> Vec<f64> {
        (0..n)
            .map(|k| {
                let f = k as f64 / (n - 1).max(1) as f64;
                if log {
                    a * (b / a).powf(f)
                } else {
                    scale * (a + f * (b - a))
                }
            })
            .collect()
    };
    let g = s.grid;
    let omega = grid(g.omega, g.log_omega, w_t);
    let zeta = grid(g.zeta, false, z_t);
    let surface: Surface = sweep(&lik, &model, mode_id, &omega, &zeta, progress)?;
    let max_minima = if g.log_omega { 12 } else { 3 };
    let mins = minima(&lik, &model, truth, &surface, w_t, z_t, max_minima)?;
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
    let best = mins.first();
    let (w_hat, z_hat) = best.map_or((w_t, z_t), |m| (m.omega_rad_per_s, m.zeta));
    let (w_lo, w_hi) = (omega[0], omega[omega.len() - 1]);
    let (z_lo, z_hi) = (zeta[0], zeta[zeta.len() - 1]);
    let w_slice = if g.log_omega {
        grid((w_lo, w_hi, 2001), true, 1.0)
    } else {
        grid((w_lo / w_t, w_hi / w_t, 401), false, w_t)
    };
    let z_slice = grid((z_lo / z_t, z_hi / z_t, 401), false, z_t);
    let eval = |w: f64, zz: f64| {
        lik.evaluate(&with_mode(&model, mode_id, w, zz))
            .map(|e| e.i_star - floor)
    };
    let sw = w_slice.iter().map(|&w| eval(w, z_hat)).collect::<Result<Vec<_>, _>>()?;
    let sz = z_slice
        .iter()
        .map(|&zz| eval(w_hat, zz))
        .collect::<Result<Vec<_>, _>>()?;
    let mut parts_after = vec![
        slice(
            "slice-0",
            format!("I* along ω at ζ = {z_hat:.5}"),
            omega_quantity(),
            g.log_omega,
            w_slice,
            sw,
            w_t,
            w_hat,
        ),
        slice(
            "slice-1",
            format!("I* along ζ at ω = {w_hat:.5} rad/s"),
            zeta_quantity(),
            false,
            z_slice,
            sz,
            z_t,
            z_hat,
        ),
    ];
    if g.log_omega {
        parts_after.push(dip_stems(truth, mode_id, &surface, nearest_index(&zeta, z_t))?);
    }
    let mut points = vec![SurfacePoint {
        x: w_t,
        y: z_t,
        label: format!("truth mode {mode_id}"),
        hover: format!(
            "truth mode {mode_id}: ω = {} rad/s, ζ = {}",
            short(w_t, 6),
            short(z_t, 4)
        ),
        tone: Tone::Alert,
    }];
    for (k, m) in mins.iter().enumerate().take(if g.log_omega { 1 } else { usize::MAX }) {
        points.push(SurfacePoint {
            x: m.omega_rad_per_s,
            y: m.zeta,
            label: if k == 0 {
                "minimum".into()
            } else {
                format!("local min near mode {}", m.truth_mode)
            },
            hover: format!(
                "minimum: ω = {} rad/s ({:+.4} %), ζ = {} ({:+.3} %), I* = {}",
                short(m.omega_rad_per_s, 6),
                m.bias_omega_pct,
                short(m.zeta, 5),
                m.bias_zeta_pct,
                short(m.i_star, 8)
            ),
            tone: if k == 0 { Tone::Ink } else { Tone::Series(1) },
        });
    }
    let frequency_view = if g.log_omega {
        let j = nearest_index(&zeta, z_t);
        let dips = surface.frequency_dips(j, DIP_MIN_PROMINENCE);
        let kappa = coupling(truth, mode_id)?;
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
                hover: format!(
                    "dip at ω = {} rad/s, prominence {}",
                    short(d.omega_rad_per_s, 5),
                    short(d.prominence, 3)
                ),
                tone: Tone::Series(1),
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
    let about = format!(
        "{}the expected negative log likelihood I*(ω, ζ) (4-11b)′ of a one-mode identification model (mode {mode_id}'s influence coefficients fixed at their truth values) against the **{}** truth `{}` ({} modes, {}×{}), sampled at {:.0} Hz ({}), U = {:e}, R = {:e}, truth process noise W* = {:e}, filter designed with W_d = {:e}{}. Grid: {} × {} points, ω {:.4}..{:.4} rad/s ({}), ζ {:.5}..{:.5}.\n\nTop: the surface log₁₀(1 + (I* − min)/(10⁻⁴·span)) in 3-D (shape) and the heat map of I* itself (hover a cell for its value; the colour bar spans the lower half of the grid's values, higher ones saturate); truth red, minimum black, other local minima orange. Bottom: slices through the minimum.{}\n\n**Minimum nearest the truth:** {}.\n{}",
        super::opening(&s.reproduces, " in kind: ", "The "),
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
        if g.log_omega { "log-spaced" } else { "linear" },
        zeta[0],
        zeta[zeta.len() - 1],
        dip_summary,
        best.map_or("none found on the grid".into(), |m| format!(
            "ω = {:.5} rad/s ({:+.4} %), ζ = {:.5} ({:+.3} %); predicted 1σ after T_ID = {} s: σ_ω = {} rad/s, σ_ζ = {}",
            m.omega_rad_per_s,
            m.bias_omega_pct,
            m.zeta,
            m.bias_zeta_pct,
            setup.t_id_s,
            short(m.sigma_omega_rad_per_s, 3),
            short(m.sigma_zeta, 3)
        )),
        super::differs_md(
            &s.reproduces,
            "the report's 14-mode Shuttle/RMS truth and its first mode (ω* = 0.5692 rad/s) are not public; the published ACOSS modes are used instead."
        )
    );
    let surface_plot = SurfacePlot {
        name: "likelihood".into(),
        title: "I*(ω, ζ)".into(),
        x: omega_quantity(),
        x_scale: if g.log_omega { Scale::Log10 } else { Scale::Linear },
        y: zeta_quantity(),
        xs: omega.clone(),
        ys: zeta.clone(),
        value: Quantity::new("I*", "per sample", "i_star_per_sample"),
        values: surface.i_star.clone(),
        shown: Some((
            Quantity::new("log₁₀(1 + (I* − min)/(1e-4·span))", "", "log10_compressed"),
            z,
        )),
        points,
        heat_only: false,
    };
    let mut parts = vec![Part::Surface(surface_plot)];
    parts.extend(parts_after.into_iter().map(Part::Lines));
    Ok(FigureStudy {
        caption: s.caption.clone(),
        about_md: about,
        record: json!({
            "inputs": {
                "truth": {"name": truth.name, "source": lm.source, "n_modes": truth.n_modes()},
                "identified_mode": mode_id, "truth_omega_rad_per_s": w_t, "truth_zeta": z_t,
                "setup": setup_json(&setup),
                "grid": {"omega": [omega[0], omega[omega.len() - 1], omega.len()], "zeta": [zeta[0], zeta[zeta.len() - 1], zeta.len()], "log_omega": g.log_omega},
            },
            "minima": mins.iter().map(minimum_json).collect::<Vec<_>>(),
            "headline": {
                "grid_min_i_star": gmin, "grid_max_i_star": gmax, "n_local_minima": mins.len(),
                "frequency_dips_at_truth_zeta": frequency_view,
                "order_mismatch_estimate_5_35": estimate_535,
            },
            "comparison": s.comparison,
        }),
        figure: FigureData { parts },
    })
}
