//! Identification from records (issue 14): the figures of `acoss simulate`,
//! `acoss identify` and the Monte-Carlo checks `ident-monte-carlo`,
//! `ident-monte-carlo-roll` and `ident-add-one-mode` (ACOSS-16 Fig. 6-3).
//!
//! Compute first ([`crate::mle`]), then describe what is plotted from the results.

use super::FigureStudy;
use crate::fmt::short;
use crate::freq::{log_grid, singular_values};
use crate::ident::ParamKind;
use crate::mle::experiment::{Design, Experiment};
use crate::mle::procedure::{Identification, MonteCarlo};
use crate::model::{ModalModel, OutputKind};
use crate::plot::{
    Curve, FigureData, Glyph, Guide, LinePanel, LinePlot, Mark, Part, PlaneCurve, PlanePanel, PlanePoint, PointSet,
    Quantity, Scale, Timeline, Tone,
};
use faer::c64;
use serde_json::{Value, json};

/// Samples of a time history drawn (the record itself holds every sample).
pub const MAX_DRAWN_SAMPLES: usize = 20_000;
/// Most modes drawn per iteration panel of `acoss identify` (legends must fit).
pub const MAX_MODE_CURVES: usize = 5;

/// `unit`, given at the level of `from` (e.g. `m/s` for a rate output), at the level of
/// `to` (`m`, `m/s`, `m/s²`).
pub fn unit_at(unit: &str, from: OutputKind, to: OutputKind) -> String {
    let base = match from {
        OutputKind::Position => unit,
        OutputKind::Rate => unit.strip_suffix("/s").unwrap_or(unit),
        OutputKind::Acceleration => unit
            .strip_suffix("/s²")
            .or_else(|| unit.strip_suffix("/s^2"))
            .unwrap_or(unit),
    };
    match to {
        OutputKind::Position => base.to_string(),
        OutputKind::Rate => format!("{base}/s"),
        OutputKind::Acceleration => format!("{base}/s²"),
    }
}

/// The record's column names and units: time, inputs, outputs (the outputs' units at the
/// level of `kind`, from the model's own).
pub fn record_header(model: &ModalModel, kind: OutputKind) -> Vec<(String, String)> {
    let mut h = vec![("t".to_string(), "s".to_string())];
    h.extend(model.inputs.iter().map(|c| (c.name.clone(), c.unit.clone())));
    h.extend(
        model
            .outputs
            .iter()
            .map(|c| (c.name.clone(), unit_at(&c.unit, c.kind, kind))),
    );
    h
}

/// Welch H1 estimate of $G(j\omega)$ at `omega` from the record (Hann segments of `seg`
/// samples, half overlap), column-major $n_o\times n_i$ per frequency; `None` where
/// $S_{uu}$ is singular.
pub fn h1_estimate(exp: &Experiment, omega: &[f64], seg: usize) -> Vec<Option<Vec<c64>>> {
    let (n, ni, no) = (exp.n_samples(), exp.n_in, exp.n_out);
    let seg = seg.min(n).max(8);
    let hop = seg / 2;
    let win: Vec<f64> = (0..seg)
        .map(|k| 0.5 - 0.5 * (2.0 * std::f64::consts::PI * k as f64 / seg as f64).cos())
        .collect();
    let t = exp.sample_time_s;
    omega
        .iter()
        .map(|&w| {
            let mut suu = vec![c64::new(0.0, 0.0); ni * ni];
            let mut syu = vec![c64::new(0.0, 0.0); no * ni];
            let mut start = 0;
            let rot: Vec<c64> = (0..seg).map(|k| c64::cis(-w * t * k as f64)).collect();
            while start + seg <= n {
                let mut xu = vec![c64::new(0.0, 0.0); ni];
                let mut xy = vec![c64::new(0.0, 0.0); no];
                for k in 0..seg {
                    let r = rot[k] * win[k];
                    let i = start + k;
                    for (x, u) in xu.iter_mut().zip(&exp.u[i * ni..(i + 1) * ni]) {
                        *x += r * u;
                    }
                    for (x, y) in xy.iter_mut().zip(&exp.y[i * no..(i + 1) * no]) {
                        *x += r * y;
                    }
                }
                for a in 0..ni {
                    for b in 0..ni {
                        suu[a * ni + b] += xu[a] * xu[b].conj();
                    }
                    for j in 0..no {
                        syu[a * no + j] += xy[j] * xu[a].conj();
                    }
                }
                start += hop;
            }
            // G = S_yu S_uu⁻¹: solve G S_uu = S_yu row by row (Gauss–Jordan on S_uuᵀ).
            let inv = invert(&suu, ni)?;
            let mut g = vec![c64::new(0.0, 0.0); no * ni];
            for j in 0..no {
                for b in 0..ni {
                    let mut acc = c64::new(0.0, 0.0);
                    for a in 0..ni {
                        acc += syu[a * no + j] * inv[a * ni + b];
                    }
                    g[b * no + j] = acc;
                }
            }
            Some(g)
        })
        .collect()
}

/// Inverse of a small complex matrix (`m[a * n + b]`, symmetric indexing is irrelevant
/// for the Hermitian S_uu), `None` when it is singular to 1e-12 of its largest pivot.
fn invert(m: &[c64], n: usize) -> Option<Vec<c64>> {
    let a = faer::Mat::<c64>::from_fn(n, n, |i, j| m[i * n + j]);
    let lu = a.full_piv_lu();
    let u = lu.U();
    let piv: Vec<f64> = (0..n).map(|i| u[(i, i)].norm()).collect();
    let big = piv.iter().cloned().fold(0.0, f64::max);
    if big.is_nan() || big <= 0.0 || piv.iter().any(|p| *p <= 1e-12 * big) {
        return None;
    }
    let inv = faer::linalg::solvers::DenseSolveCore::inverse(&lu);
    Some((0..n * n).map(|k| inv[(k / n, k % n)]).collect())
}

fn sigma_panel(name: &str, title: &str, unit: &str) -> LinePanel {
    let mut p = LinePanel::new(name, title, Quantity::new("singular value σ", unit, "sigma"));
    p.y_scale = Scale::Log10;
    p
}

fn omega_grid(model: &ModalModel, exp: &Experiment) -> Vec<f64> {
    let lo = model
        .modes
        .iter()
        .map(|m| m.omega_rad_per_s)
        .filter(|w| *w > 0.0)
        .fold(f64::INFINITY, f64::min);
    let hi = model.modes.iter().map(|m| m.omega_rad_per_s).fold(0.0, f64::max);
    let nyq = std::f64::consts::PI / exp.sample_time_s;
    let (lo, hi) = if lo.is_finite() {
        (lo / 3.0, (hi * 3.0).min(0.8 * nyq))
    } else {
        (0.1, 0.8 * nyq)
    };
    log_grid(lo, hi.max(lo * 10.0), 400)
}

/// The figure of `acoss simulate`: time histories on the time timeline, and the H1
/// estimate of the singular values of G against the truth's σ(G).
pub fn simulation_study(
    truth: &ModalModel,
    truth_source: &str,
    design: &Design,
    exp: &Experiment,
) -> FigureStudy<Value> {
    let kind = design.output;
    let hdr = record_header(truth, kind);
    let model = truth.with_output_kind(kind);
    let n = exp.n_samples();
    let drawn = n.min(MAX_DRAWN_SAMPLES);
    let t: Vec<f64> = (0..drawn).map(|k| k as f64 * exp.sample_time_s).collect();
    let mut pu = LinePanel::new(
        "inputs",
        "Test signal at the actuators (commanded)",
        Quantity::new(
            "input u",
            model.inputs.first().map_or(String::new(), |c| c.unit.clone()),
            "u",
        ),
    );
    for l in 0..exp.n_in {
        let (name, _) = &hdr[1 + l];
        pu.curves.push(Curve::series(
            l,
            name.clone(),
            format!("u_{}", l + 1),
            (0..drawn).map(|k| exp.u[k * exp.n_in + l]).collect(),
        ));
    }
    let mut py = LinePanel::new(
        "outputs",
        format!("Measured outputs ({})", kind.as_str()),
        Quantity::new("output y", &hdr[1 + exp.n_in].1, "y"),
    );
    for j in 0..exp.n_out {
        let (name, _) = &hdr[1 + exp.n_in + j];
        py.curves.push(Curve::series(
            j,
            name.clone(),
            format!("y_{}", j + 1),
            (0..drawn).map(|k| exp.y[k * exp.n_out + j]).collect(),
        ));
    }
    for p in [&mut pu, &mut py] {
        let m = p
            .curves
            .iter()
            .flat_map(|c| c.y.iter())
            .fold(0.0f64, |a, b| a.max(b.abs()));
        if m > 0.0 {
            p.y_range_hint = Some((-1.05 * m, 1.05 * m));
        }
    }
    let time = LinePlot {
        x: Quantity::time_s(),
        x_scale: Scale::Linear,
        x_range_hint: None,
        xs: t,
        panels: vec![pu, py],
        timeline: Timeline::Seconds,
    };
    let omega = omega_grid(&model, exp);
    let sv = singular_values(&model, &omega);
    let k = exp.n_in.min(exp.n_out);
    // Segments: the largest power of two ≤ N/8 (at least 15 half-overlapping segments,
    // so that S_uu has full rank for up to 7 inputs), at most 16384.
    let seg = (1usize << (usize::BITS - 1 - (n / 8).max(16).leading_zeros())).min(16_384);
    let est = h1_estimate(exp, &omega, seg);
    let mut pg = sigma_panel(
        "sigma",
        "Singular values: estimated from the record (H1, Welch) and the truth's σ(G)",
        &hdr[1 + exp.n_in].1,
    );
    let mut est_sv = vec![vec![f64::NAN; omega.len()]; k];
    for (i, g) in est.iter().enumerate() {
        if let Some(g) = g {
            let s = crate::linalg::svd_small::singular_values(g, exp.n_out, exp.n_in);
            for (j, v) in s.iter().enumerate().take(k) {
                est_sv[j][i] = *v;
            }
        }
    }
    for (j, v) in est_sv.into_iter().enumerate() {
        pg.curves.push(Curve::series(
            j,
            format!("σ{} estimated", j + 1),
            format!("sigma_{}_estimated", j + 1),
            v,
        ));
    }
    for j in 0..k {
        pg.curves.push(Curve::reference(
            j,
            format!("σ{}(G) truth", j + 1),
            format!("sigma_{}_truth", j + 1),
            sv.curve(j),
        ));
    }
    let spectra = LinePlot {
        x: Quantity::omega(),
        x_scale: Scale::Log10,
        x_range_hint: None,
        xs: omega,
        panels: vec![pg],
        timeline: Timeline::None,
    };
    let about = format!(
        "Identification experiment (ACOSS-16 Recommendations, \"an identification simulation\"): truth `{truth_source}` ({} modes), {} at the actuators (U = {}), process noise W = {} shaped like the test signal, measurement noise R = {} at the {} level, {} Hz for {} s ({} samples), quantisation {}, seed {}. The structure is at rest at t = 0. The time histories show the first {} samples; the record holds all. The spectra: H1 estimate G = S_yu S_uu⁻¹ (Hann segments of {} samples, half overlap) against the truth's σ(G).",
        truth.n_modes(),
        design.test_signal.label(),
        short(design.u0, 4),
        short(design.w0, 4),
        short(design.r0, 4),
        kind.as_str(),
        short(1.0 / design.sample_time_s, 6),
        short(design.duration_s, 6),
        n,
        if design.quantization > 0.0 {
            short(design.quantization, 4)
        } else {
            "none".into()
        },
        design.seed,
        drawn,
        seg
    );
    FigureStudy {
        caption: "Identification experiment: time histories and spectra".into(),
        about_md: about,
        record: json!({
            "truth": truth_source, "design": design, "n_samples": n,
            "columns": hdr.iter().map(|(a, b)| format!("{a} ({b})")).collect::<Vec<_>>(),
            "drawn_samples": drawn,
        }),
        figure: FigureData {
            parts: vec![Part::Lines(time), Part::Lines(spectra)],
        },
    }
}

fn param_label(id: &crate::ident::exact::ParamId) -> String {
    format!("mode {} {}", id.mode, id.kind.name())
}

/// The figure of `acoss identify`: I and ω, ζ per iteration (iteration timeline), σ(G)
/// identified vs start vs truth, residual whiteness, and I per model order when modes
/// were added one at a time.
pub fn identification_study(
    id: &Identification,
    start: &ModalModel,
    truth: Option<&ModalModel>,
    exp: &Experiment,
    record_source: &str,
    settings: Value,
) -> FigureStudy<Value> {
    let its: Vec<f64> = (0..id.history.len()).map(|k| k as f64).collect();
    let mut pi = LinePanel::new(
        "likelihood",
        "Negative log likelihood per sample I",
        Quantity::new("I", "", "i"),
    );
    pi.curves
        .push(Curve::series(0, "I", "i", id.history.iter().map(|h| h.value).collect()));
    // At most MAX_MODE_CURVES modes per panel (the legend must fit): those whose ω or ζ
    // moved most, in units of their final σ (the about text says so); every iterate of
    // every parameter is in the JSON.
    let lay_ids = &id.ids;
    let mut movers: Vec<(f64, usize)> = Vec::new();
    for (k, m) in start.modes.iter().enumerate() {
        let moved = lay_ids
            .iter()
            .enumerate()
            .filter(|(_, x)| x.mode == m.id && matches!(x.kind, ParamKind::Omega2 | ParamKind::TwoZetaOmega))
            .map(|(p, _)| ((id.estimate[p] - id.start[p]) / id.sigma[p]).abs())
            .fold(f64::NEG_INFINITY, f64::max);
        if moved.is_finite() {
            movers.push((moved, k));
        }
    }
    movers.sort_by(|a, b| b.0.total_cmp(&a.0));
    let shown_modes: Vec<usize> = {
        let mut v: Vec<usize> = movers.iter().take(MAX_MODE_CURVES).map(|x| x.1).collect();
        v.sort();
        v
    };
    let which = if movers.len() > MAX_MODE_CURVES {
        format!(" ({} of {} modes)", MAX_MODE_CURVES, movers.len())
    } else {
        String::new()
    };
    let mut pw = LinePanel::new(
        "omega",
        format!("ω from the start{which}"),
        Quantity::new("Δω/ω", "%", "d_omega_pct"),
    );
    let mut pz = LinePanel::new(
        "zeta",
        format!("ζ from the start{which}"),
        Quantity::new("Δζ/ζ", "%", "d_zeta_pct"),
    );
    for (k, &mi) in shown_modes.iter().enumerate() {
        let m = &start.modes[mi];
        let p0 = lay_ids
            .iter()
            .position(|x| x.mode == m.id && x.kind == ParamKind::Omega2);
        let p1 = lay_ids
            .iter()
            .position(|x| x.mode == m.id && x.kind == ParamKind::TwoZetaOmega);
        let (w0, z0) = (m.omega_rad_per_s, m.zeta);
        let wz = |a: &[f64]| {
            let w = p0.map_or(w0, |p| a[p].max(0.0).sqrt());
            let z = p1.map_or(z0, |p| a[p] / (2.0 * w));
            (w, z)
        };
        pw.curves.push(Curve::series(
            k,
            format!("mode {}", m.id),
            format!("d_omega_pct_mode_{}", m.id),
            id.history.iter().map(|h| 100.0 * (wz(&h.alpha).0 / w0 - 1.0)).collect(),
        ));
        pz.curves.push(Curve::series(
            k,
            format!("mode {}", m.id),
            format!("d_zeta_pct_mode_{}", m.id),
            id.history.iter().map(|h| 100.0 * (wz(&h.alpha).1 / z0 - 1.0)).collect(),
        ));
    }
    let iter_plot = LinePlot {
        x: Quantity::new("iteration", "", "iteration"),
        x_scale: Scale::Linear,
        x_range_hint: None,
        xs: its,
        panels: vec![pi, pw, pz],
        timeline: Timeline::Sequence("iteration".into()),
    };
    let omega = omega_grid(start, exp);
    let unit = start
        .outputs
        .first()
        .map_or(String::new(), |c| unit_at(&c.unit, c.kind, exp.output));
    let mut pg = sigma_panel("sigma", "σ₁(G): identified, start and truth", &unit);
    let with_kind = |m: &ModalModel| m.with_output_kind(exp.output);
    pg.curves.push(Curve::series(
        0,
        "σ₁ identified",
        "sigma_1_identified",
        singular_values(&with_kind(&id.model), &omega).curve(0),
    ));
    pg.curves.push(Curve::reference(
        0,
        "σ₁ start",
        "sigma_1_start",
        singular_values(&with_kind(start), &omega).curve(0),
    ));
    if let Some(t) = truth {
        pg.curves.push(Curve::reference(
            1,
            "σ₁ truth",
            "sigma_1_truth",
            singular_values(&with_kind(t), &omega).curve(0),
        ));
    }
    let sig = LinePlot {
        x: Quantity::omega(),
        x_scale: Scale::Log10,
        x_range_hint: None,
        xs: omega,
        panels: vec![pg],
        timeline: Timeline::None,
    };
    let lags: Vec<f64> = (1..=id.whiteness.first().map_or(0, |w| w.rho.len()))
        .map(|x| x as f64)
        .collect();
    let mut pr = LinePanel::new(
        "whiteness",
        "Residual autocorrelation ρ(τ) with the 95 % band of white noise",
        Quantity::new("ρ", "", "rho"),
    );
    for w in &id.whiteness {
        pr.curves.push(Curve::series(
            w.output,
            format!("output {}", w.output + 1),
            format!("rho_{}", w.output + 1),
            w.rho.clone(),
        ));
    }
    if let Some(w) = id.whiteness.first() {
        pr.y_guides.push(Guide {
            at: w.band,
            label: format!("+1.96/√N = {}", short(w.band, 3)),
        });
        pr.y_guides.push(Guide {
            at: -w.band,
            label: "−1.96/√N".into(),
        });
    }
    let white = LinePlot {
        x: Quantity::new("lag τ", "samples", "lag"),
        x_scale: Scale::Linear,
        x_range_hint: None,
        xs: lags,
        panels: vec![pr],
        timeline: Timeline::None,
    };
    let mut parts = vec![Part::Lines(iter_plot), Part::Lines(sig), Part::Lines(white)];
    let orders: Vec<&crate::mle::procedure::Stage> =
        id.stages.iter().filter(|s| s.label.starts_with("order")).collect();
    if !orders.is_empty() {
        let mut po = LinePanel::new(
            "order",
            "I per identification-model order (modes added one at a time, cf. Fig. 6-3)",
            Quantity::new("I", "", "i_order"),
        );
        po.curves.push(Curve::series(
            0,
            "I after adding the mode",
            "i_order",
            orders.iter().map(|s| s.value).collect(),
        ));
        po.marks = orders
            .iter()
            .enumerate()
            .map(|(k, s)| Mark {
                x: (k + 1) as f64,
                y: s.value,
                label: String::new(),
                hover: format!("{}: I = {}", s.label, short(s.value, 8)),
            })
            .collect();
        parts.push(Part::Lines(LinePlot {
            x: Quantity::new("model order", "modes", "order"),
            x_scale: Scale::Linear,
            x_range_hint: None,
            xs: (1..=orders.len()).map(|x| x as f64).collect(),
            panels: vec![po],
            timeline: Timeline::None,
        }));
    }
    let params: Vec<Value> = id
        .ids
        .iter()
        .enumerate()
        .map(|(p, pid)| {
            json!({"mode": pid.mode, "parameter": pid.kind.name(), "start": id.start[p], "estimate": id.estimate[p], "sigma": id.sigma[p],
                   "relative_sigma": id.sigma[p] / id.estimate[p].abs()})
        })
        .collect();
    let worst_white = id.whiteness.iter().map(|w| w.outside).fold(0.0, f64::max);
    let about = format!(
        "Maximum-likelihood identification (ACOSS-16 Sections 4–5) of {} parameters of `{}` from `{record_source}` ({} samples), {}: I from {} to {} in {} iterates ({} stages). Parameter covariance (N H)⁻¹, H the Gauss–Newton Hessian of I from the sensitivity filters, condition {}. Residual whiteness: at most {:.0} % of the first {} lags outside the 95 % band (5 % expected for white residuals). The ω and ζ panels show at most 5 modes, those that moved most in units of their σ; every iterate of every parameter is in the JSON (`history`).",
        id.ids.len(),
        start.name,
        id.n_samples,
        settings["filter"].as_str().unwrap_or(""),
        short(id.value_start, 8),
        short(id.value, 8),
        id.history.len(),
        id.stages.len(),
        short(id.condition, 3),
        100.0 * worst_white,
        crate::mle::procedure::WHITENESS_LAGS
    );
    FigureStudy {
        caption: "Identification from a record: likelihood, parameters, σ(G), residuals".into(),
        about_md: about,
        record: json!({
            "record": record_source, "settings": settings, "value_start": id.value_start, "value": id.value,
            "condition": id.condition, "r_d": id.r_d, "r_estimated": id.r_estimated, "residual_var": id.residual_var,
            "stages": id.stages, "history": id.history.iter().map(|h| json!({"stage": h.stage, "value": h.value, "alpha": h.alpha})).collect::<Vec<_>>(),
            "parameter_order": id.ids.iter().map(param_label).collect::<Vec<_>>(), "whiteness": id.whiteness.iter().map(|w| json!({"output": w.output, "band": w.band, "outside": w.outside})).collect::<Vec<_>>(),
            "parameters": params,
        }),
        figure: FigureData { parts },
    }
}

/// One parameter's predicted and empirical accuracy.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Comparison {
    /// Parameter label.
    pub parameter: String,
    /// Truth value.
    pub truth: f64,
    /// Predicted 1σ (exact analysis).
    pub predicted_sigma: f64,
    /// Predicted relative error.
    pub predicted_relative: f64,
    /// Empirical standard deviation.
    pub empirical_std: f64,
    /// Empirical mean − truth.
    pub empirical_bias: f64,
    /// Bias in standard errors of the mean.
    pub bias_in_se: f64,
    /// empirical / predicted.
    pub ratio: f64,
    /// The root mean square of the runs' own $\sqrt{[N\nabla^2I]^{-1}_{pp}}$ (at their
    /// estimates): the spread the records' own information predicts.
    pub fisher_sigma: f64,
    /// empirical / fisher_sigma.
    pub ratio_fisher: f64,
    /// Predicted 1σ by the finite-record analysis from rest
    /// ([`crate::mle::predict::predict_record`]: sampling, TS2 shaping, rigid-body modes and
    /// the start-up transient exact).
    pub record_sigma: f64,
    /// empirical / record_sigma.
    pub ratio_record: f64,
    /// Predicted 1σ with the record-to-record variation of the information
    /// ([`crate::mle::predict::information_spread`], test signals drawn apart from the
    /// Monte Carlo's).
    pub spread_sigma: f64,
    /// empirical / spread_sigma.
    pub ratio_spread: f64,
    /// Whether the parameter is in the acceptance set (predicted relative error < 10 %).
    pub checked: bool,
}

/// Compares a Monte Carlo with predicted standard deviations (both slices in the order of
/// `mc.stats`): `predicted` decides which parameters are checked, `record` is the
/// finite-record prediction, `spread` the one with the record-to-record variation.
pub fn compare(mc: &MonteCarlo, predicted: &[f64], record: &[f64], spread: &[f64]) -> Vec<Comparison> {
    mc.stats
        .iter()
        .zip(predicted.iter().zip(record).zip(spread))
        .map(|(s, ((&p, &pr), &ps))| {
            let truth = s.truth.unwrap_or(f64::NAN);
            let rel = p / truth.abs();
            Comparison {
                parameter: param_label(&s.id),
                truth,
                predicted_sigma: p,
                predicted_relative: rel,
                empirical_std: s.std,
                empirical_bias: s.mean - truth,
                bias_in_se: (s.mean - truth) / s.se_mean,
                ratio: s.std / p,
                fisher_sigma: s.rms_sigma,
                ratio_fisher: s.std / s.rms_sigma,
                record_sigma: pr,
                ratio_record: s.std / pr,
                spread_sigma: ps,
                ratio_spread: s.std / ps,
                checked: rel < 0.1,
            }
        })
        .collect()
}

/// The prediction a Monte Carlo is checked against first.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Primary {
    /// The report's exact analysis ([`crate::ident::exact`], stationary, continuous).
    Exact,
    /// The finite-record analysis ([`crate::mle::predict::predict_record`]).
    Record,
}

impl Primary {
    fn name(self) -> &'static str {
        match self {
            Primary::Exact => "exact analysis",
            Primary::Record => "finite-record analysis",
        }
    }
}

/// The Monte-Carlo chart: empirical/predicted standard deviation per parameter against
/// the predicted relative error, with the acceptance band [0.8, 1.25] and the 95 %
/// sampling band of a standard deviation from `n` runs.
pub fn monte_carlo_study(
    caption: &str,
    about_md: String,
    primary: Primary,
    cmp: &[Comparison],
    n_runs: usize,
    record: Value,
) -> FigureStudy<Value> {
    let band = 1.96 / (2.0 * (n_runs as f64 - 1.0)).sqrt();
    // Which ratio: 0 the primary prediction, 1 the runs' own Fisher, 2 the finite record.
    let pts = |checked: bool, which: u8| -> Vec<PlanePoint> {
        cmp.iter()
            .filter(|c| {
                c.checked == checked
                    && c.ratio.is_finite()
                    && c.predicted_relative > 0.0
                    && c.predicted_relative.is_finite()
            })
            .map(|c| PlanePoint {
                x: c.predicted_relative.log10(),
                y: match which {
                    0 => c.ratio,
                    1 => c.ratio_fisher,
                    2 => c.ratio_record,
                    _ => c.ratio_spread,
                },
                hover: format!(
                    "{}: empirical std = {}; predicted σ = {} ({} %, ratio {}), finite record {} (ratio {}), with record-to-record variation {} (ratio {}), runs' own {} (ratio {}); bias {} SE",
                    c.parameter,
                    short(c.empirical_std, 4),
                    short(c.predicted_sigma, 4),
                    short(100.0 * c.predicted_relative, 3),
                    short(c.ratio, 3),
                    short(c.record_sigma, 4),
                    short(c.ratio_record, 3),
                    short(c.spread_sigma, 4),
                    short(c.ratio_spread, 3),
                    short(c.fisher_sigma, 4),
                    short(c.ratio_fisher, 3),
                    short(c.bias_in_se, 2)
                ),
            })
            .collect()
    };
    let xs: Vec<f64> = cmp
        .iter()
        .filter(|c| c.predicted_relative > 0.0 && c.predicted_relative.is_finite())
        .map(|c| c.predicted_relative.log10())
        .collect();
    let (x0, x1) = (
        xs.iter().cloned().fold(f64::INFINITY, f64::min) - 0.3,
        xs.iter().cloned().fold(f64::NEG_INFINITY, f64::max) + 0.3,
    );
    let (x0, x1) = if x0.is_finite() { (x0, x1) } else { (-6.0, 1.0) };
    let line = |name: &str, csv: &str, y: f64, tone: Tone, dash: crate::plot::Dash| PlaneCurve {
        name: name.into(),
        csv: csv.into(),
        tone,
        dash,
        points: vec![(x0, y), (x1, y)],
        hover: vec![format!("{name}: {}", short(y, 3)); 2],
    };
    use crate::plot::Dash;
    let ymax = cmp
        .iter()
        .flat_map(|c| [c.ratio, c.ratio_record, c.ratio_spread])
        .filter(|r| r.is_finite())
        .fold(1.5, f64::max)
        * 1.1;
    let plane = PlanePanel {
        name: "ratio".into(),
        title: "Empirical / predicted standard deviation per parameter".into(),
        x: Quantity::new("log₁₀ predicted relative 1σ", "", "log10_predicted_relative"),
        y: Quantity::new("empirical std / predicted σ", "", "ratio"),
        equal_aspect: false,
        window_hint: Some(((x0, x1), (0.0, ymax))),
        curves: vec![
            line("ratio 1", "one", 1.0, Tone::Ink, Dash::Solid),
            line("acceptance 0.8", "accept_lo", 0.8, Tone::Alert, Dash::Dashed),
            line("acceptance 1.25", "accept_hi", 1.25, Tone::Alert, Dash::Dashed),
            line(
                &format!("95 % sampling band ({n_runs} runs)"),
                "band_lo",
                1.0 - band,
                Tone::Reference(0),
                Dash::Dotted,
            ),
            line(
                "95 % sampling band (upper)",
                "band_hi",
                1.0 + band,
                Tone::Reference(0),
                Dash::Dotted,
            ),
            PlaneCurve {
                name: "10 % predicted error".into(),
                csv: "ten_percent".into(),
                tone: Tone::Muted,
                dash: Dash::DashDot,
                points: vec![(-1.0, 0.0), (-1.0, ymax)],
                hover: vec!["predicted relative error 10 %".into(); 2],
            },
        ],
        sets: {
            let mut sets = vec![PointSet {
                name: format!("vs {}, predicted error < 10 %", primary.name()),
                csv: "checked".into(),
                glyph: Glyph::Dot,
                tone: Tone::Series(0),
                points: pts(true, 0),
            }];
            if primary == Primary::Exact {
                sets.push(PointSet {
                    name: "vs the finite-record analysis, < 10 %".into(),
                    csv: "checked_record".into(),
                    glyph: Glyph::Dot,
                    tone: Tone::Series(2),
                    points: pts(true, 2),
                });
            }
            sets.push(PointSet {
                name: "vs record-to-record information, < 10 %".into(),
                csv: "checked_spread".into(),
                glyph: Glyph::Cross,
                tone: Tone::Series(1),
                points: pts(true, 3),
            });
            sets.push(PointSet {
                name: format!("vs {}, predicted error ≥ 10 %", primary.name()),
                csv: "unchecked".into(),
                glyph: Glyph::Ring,
                tone: Tone::Muted,
                points: pts(false, 0),
            });
            sets
        },
        marks: Vec::new(),
        animation: None,
    };
    FigureStudy {
        caption: caption.into(),
        about_md,
        record,
        figure: FigureData::single(Part::Plane(plane)),
    }
}

/// One filter's runs: name, the (ω̂, ζ̂) of every run and the expected-likelihood minimum.
pub type RunSet = (String, Vec<(f64, f64)>, (f64, f64));

/// Scatter of the runs' (ω̂, ζ̂) with the expected-likelihood minimum and the truth.
pub fn bias_study(
    caption: &str,
    about_md: String,
    runs: &[RunSet],
    truth: (f64, f64),
    record: Value,
) -> FigureStudy<Value> {
    let mut sets = Vec::new();
    let mut marks: Vec<Mark> = Vec::new();
    for (k, (name, pts, el)) in runs.iter().enumerate() {
        sets.push(PointSet {
            name: format!("runs, {name}"),
            csv: format!("runs_{k}"),
            glyph: Glyph::Dot,
            tone: Tone::Series(k),
            points: pts
                .iter()
                .map(|&(w, z)| PlanePoint {
                    x: w,
                    y: z,
                    hover: format!("{name}: ω = {} rad/s, ζ = {}", short(w, 6), short(z, 4)),
                })
                .collect(),
        });
        // Sets with the same minimum (the same likelihood on records of another length)
        // share one mark.
        if let Some(k) = runs[..k].iter().position(|r| r.2 == *el) {
            let first = &runs[k].0;
            if let Some(m) = marks.iter_mut().find(|m| m.label == format!("I* min ({first})")) {
                m.hover = format!("{}; also {name}", m.hover);
            }
            continue;
        }
        marks.push(Mark {
            x: el.0,
            y: el.1,
            label: format!("I* min ({name})"),
            hover: format!(
                "expected-likelihood minimum, {name}: ω = {} rad/s, ζ = {}",
                short(el.0, 7),
                short(el.1, 5)
            ),
        });
    }
    marks.push(Mark {
        x: truth.0,
        y: truth.1,
        label: "truth".into(),
        hover: format!("truth: ω = {} rad/s, ζ = {}", short(truth.0, 7), short(truth.1, 5)),
    });
    let plane = PlanePanel {
        name: "estimates".into(),
        title: "Identified (ω, ζ) of every run, the expected-likelihood minima and the truth".into(),
        x: Quantity::new("ω", "rad/s", "omega_rad_per_s"),
        y: Quantity::new("ζ", "", "zeta"),
        equal_aspect: false,
        window_hint: None,
        curves: Vec::new(),
        sets,
        marks,
        animation: None,
    };
    FigureStudy {
        caption: caption.into(),
        about_md,
        record,
        figure: FigureData::single(Part::Plane(plane)),
    }
}

// ---------------------------------------------------------------------------------------
// Recipes of the catalogue items.

use crate::ident::NoiseSetup;
use crate::ident::exact::FreeKind;
use crate::ident::tables::exact_mode_errors;
use crate::likelihood::KalmanSetup;
use crate::likelihood::expected::KalmanLikelihood;
use crate::likelihood::sweep::refine;
use crate::mle::MleError;
use crate::mle::criterion::Filter;
use crate::mle::predict::{information_spread, predict_record};
use crate::mle::procedure::{IdentifyOptions, Method, identify, monte_carlo};
use crate::section3::TestSignal;

/// The baseline roll axis of Figs 4-4..4-6: modes 9, 10, 11, 16, 22, 26, 29, torque x →
/// rotation x at node 44 (SISO, ILAS).
pub fn roll_axis(baseline: &ModalModel) -> ModalModel {
    let ids = baseline.group("roll").map(|g| g.modes.clone()).unwrap_or_default();
    baseline.with_modes(&ids).siso(0, 0)
}

/// The first `n` modes of the advanced concept in frequency order (the report's add one
/// mode at a time, Fig. 6-3) with the given output kind.
pub fn advanced_first(advanced: &ModalModel, n: usize, kind: OutputKind) -> ModalModel {
    advanced.with_modes(&advanced.lowest_mode_ids(n)).with_output_kind(kind)
}

/// The design of the 10-mode Monte Carlo: Test Signal 2, rate sensors, Table 3-2
/// intensities, no process noise (the exact analysis predicts the measurement-noise
/// error), 200 Hz, 300 s.
pub fn advanced_design() -> Design {
    Design {
        w0: 0.0,
        ..Design::report(TestSignal::Ts2, OutputKind::Rate)
    }
}

/// The predicted 1σ of each parameter of `mc` by the exact analysis (Table 6-4's method
/// with the Section 5 substitutions for TS2/rate), $T_{ID}$ = the record length.
pub fn predicted_sigmas(truth: &ModalModel, design: &Design, mc: &MonteCarlo) -> Result<Vec<f64>, MleError> {
    let setup = NoiseSetup {
        t_id_s: design.duration_s,
        u0: design.u0,
        r0: design.r0,
        w0: design.w0,
        test_signal: design.test_signal,
        output: design.output,
    };
    let pred = exact_mode_errors(truth, &setup)?;
    Ok(mc
        .stats
        .iter()
        .map(|s| {
            pred.get(&s.id.mode)
                .and_then(|v| v.iter().find(|x| x.0 == s.id.kind))
                .map_or(f64::NAN, |x| x.2)
        })
        .collect())
}

/// The finite-record prediction ([`predict_record`]) of each parameter of `mc`.
pub fn record_sigmas(truth: &ModalModel, design: &Design, mc: &MonteCarlo) -> Result<Vec<f64>, MleError> {
    let pr = predict_record(truth, design)?;
    Ok(by_id(mc, &pr.layout.ids, &pr.sigma_r))
}

/// Test signals drawn for [`information_spread`] (its seeds start at the Monte Carlo's
/// first seed + [`SPREAD_SEED_OFFSET`], apart from the Monte Carlo's own records).
pub const SPREAD_RECORDS: usize = 50;
/// See [`SPREAD_RECORDS`].
pub const SPREAD_SEED_OFFSET: u64 = 1_000_000;

/// The record-to-record prediction ([`information_spread`]) of each parameter of `mc`.
pub fn spread_sigmas(truth: &ModalModel, design: &Design, mc: &MonteCarlo, seed0: u64) -> Result<Vec<f64>, MleError> {
    let sp = information_spread(truth, design, SPREAD_RECORDS, seed0 + SPREAD_SEED_OFFSET)?;
    Ok(by_id(mc, &sp.layout.ids, &sp.sigma))
}

/// `values` (one per parameter of `ids`) in the order of `mc.stats` (NaN where absent).
fn by_id(mc: &MonteCarlo, ids: &[crate::ident::exact::ParamId], values: &[f64]) -> Vec<f64> {
    mc.stats
        .iter()
        .map(|s| ids.iter().position(|i| *i == s.id).map_or(f64::NAN, |p| values[p]))
        .collect()
}

/// Of the checked parameters: how many have `ratio` within [0.8, 1.25], and the others
/// as "parameter (ratio)".
fn tally(cmp: &[Comparison], ratio: impl Fn(&Comparison) -> f64) -> (usize, Vec<String>) {
    let checked = cmp.iter().filter(|c| c.checked);
    let (inside, outside): (Vec<&Comparison>, Vec<&Comparison>) =
        checked.partition(|c| (0.8..=1.25).contains(&ratio(c)));
    (
        inside.len(),
        outside
            .iter()
            .map(|c| format!("{} ({})", c.parameter, short(ratio(c), 3)))
            .collect(),
    )
}

fn listed(v: &[String]) -> String {
    if v.is_empty() { "none".into() } else { v.join(", ") }
}

/// `ident-monte-carlo`: `seeds` experiments on the first 10 advanced modes (TS2, rate,
/// 300 s), each identified from the truth's values; empirical vs predicted accuracy.
pub fn monte_carlo_advanced(
    advanced: &ModalModel,
    seeds: usize,
    seed0: u64,
    progress: &(dyn Fn() + Sync),
) -> Result<(FigureStudy<Value>, Vec<Comparison>), MleError> {
    // Once per process: the catalogue item and its acceptance test share the run.
    crate::memo::once(format!("monte_carlo_advanced {seeds} {seed0} {advanced:?}"), || {
        monte_carlo_advanced_run(advanced, seeds, seed0, progress)
    })
}

fn monte_carlo_advanced_run(
    advanced: &ModalModel,
    seeds: usize,
    seed0: u64,
    progress: &(dyn Fn() + Sync),
) -> Result<(FigureStudy<Value>, Vec<Comparison>), MleError> {
    let truth = advanced_first(advanced, 10, OutputKind::Rate);
    let design = advanced_design();
    let opts = IdentifyOptions {
        r0: Some(design.r0),
        ..IdentifyOptions::output_error()
    };
    let mc = monte_carlo(&truth, &design, &truth, &opts, seeds, seed0, progress)?;
    let pred = predicted_sigmas(&truth, &design, &mc)?;
    let rec = record_sigmas(&truth, &design, &mc)?;
    let spread = spread_sigmas(&truth, &design, &mc, seed0)?;
    let cmp = compare(&mc, &pred, &rec, &spread);
    let n_checked = cmp.iter().filter(|c| c.checked).count();
    let (inside, exceptions) = tally(&cmp, |c| c.ratio);
    let (inside_fisher, exceptions_fisher) = tally(&cmp, |c| c.ratio_fisher);
    let (inside_record, exceptions_record) = tally(&cmp, |c| c.ratio_record);
    let (inside_spread, exceptions_spread) = tally(&cmp, |c| c.ratio_spread);
    let about = format!(
        "Monte-Carlo check of the exact identifiability analysis (ACOSS-16 Table 6-4's method, Test Signal 2 and rate measurements by the Section 5 substitutions, T_ID = {} s): {} seeded experiments on the first 10 modes of the advanced concept (3×3, non-ILAS, {} parameters), each identified by output-error MLE (two-step procedure) from the truth's values. {} of {n_checked} parameters with a predicted relative error below 10 % have an empirical standard deviation within [0.8, 1.25] of the prediction; outside: {}. The exact analysis reflects Test Signal 2 and the rate sensors mode by mode at ω_i (U₂ω_i², R₂/ω_i²) and assumes a stationary record. Extended to the sampled finite record from rest (the expected Fisher information of the {} s experiment: TS2 shaping, sampling, rate sensors, every mode pair and the start-up transient exact) it predicts {} of {n_checked}; outside: {}. What remains is the record-to-record variation of the information: modes 9 and 10 have 1/ζω = 100 s, a third of the record, so one record's information about their frequency varies by a factor 0.6–2.5 in σ, and the spread is E[F⁻¹] > E[F]⁻¹, F one record's Fisher information. Drawing {SPREAD_RECORDS} other test signals and averaging each record's F⁻¹ at the truth (no identification) predicts {} of {n_checked}; outside: {}. The runs' own (N H)⁻¹ at their estimates (root mean square): {} of {n_checked}; outside: {}. The dotted lines are the 95 % sampling band of a standard deviation from {} runs (±1.96/√(2(n−1))), so about 5 % of the points fall outside it by chance.",
        design.duration_s,
        mc.converged,
        mc.ids.len(),
        inside,
        listed(&exceptions),
        design.duration_s,
        inside_record,
        listed(&exceptions_record),
        inside_spread,
        listed(&exceptions_spread),
        inside_fisher,
        listed(&exceptions_fisher),
        mc.converged,
    );
    let record = json!({
        "truth": truth.modes.iter().map(|m| m.id).collect::<Vec<_>>(), "design": design, "seeds": seeds, "first_seed": seed0,
        "converged": mc.converged, "checked": n_checked, "inside_0_8_1_25": inside, "exceptions": exceptions,
        "inside_0_8_1_25_record": inside_record, "exceptions_record": exceptions_record,
        "inside_0_8_1_25_spread": inside_spread, "exceptions_spread": exceptions_spread,
        "spread_records": SPREAD_RECORDS, "spread_first_seed": seed0 + SPREAD_SEED_OFFSET,
        "inside_0_8_1_25_fisher": inside_fisher, "exceptions_fisher": exceptions_fisher,
        "comparison": cmp, "failed_runs": failed_runs(&mc),
    });
    Ok((
        monte_carlo_study(
            "Identification Monte Carlo: empirical vs predicted accuracy, advanced concept (10 modes, TS2, rate)",
            about,
            Primary::Exact,
            &cmp,
            mc.converged,
            record,
        ),
        cmp,
    ))
}

fn failed_runs(mc: &MonteCarlo) -> Vec<Value> {
    mc.runs
        .iter()
        .filter_map(|r| r.estimate.as_ref().err().map(|e| json!({"seed": r.seed, "error": e})))
        .collect()
}

/// Inertia of the synthetic rigid-body rotations of [`advanced_with_rigid`] (kg·m²).
pub const RIGID_INERTIA_KG_M2: f64 = 4.0e6;
/// Distance of node 11 from the centre of mass along z in [`advanced_with_rigid`] (m).
pub const RIGID_ARM_M: f64 = 10.0;

/// The first 10 advanced modes with two rigid-body rotations added (ids 1 and 2, about x
/// and y). The report's 84-mode model has six rigid-body modes of which two are
/// controllable by the node-44 torques and observable at node 11 (Section 6, "Elimination
/// of Uncontrollable or Unobservable Rigid-Body Modes"); their coefficients are not
/// public, so these are synthetic, on the flexible modes' scale: mass-normalised
/// rotations with inertia [`RIGID_INERTIA_KG_M2`] about x and y ($b = e_a/\sqrt I$) and
/// node 11 at [`RIGID_ARM_M`] from the centre of mass on the z axis ($c = (e_a\times r)/\sqrt I$,
/// $r = (0, 0, -h)$; the z rotation is then unobservable, as the report says of one
/// rotation).
pub fn advanced_with_rigid(advanced: &ModalModel) -> ModalModel {
    let mut m = advanced_first(advanced, 10, OutputKind::Rate);
    let s = 1.0 / RIGID_INERTIA_KG_M2.sqrt();
    let h = RIGID_ARM_M;
    for (id, b, c, label) in [
        (
            1,
            [s, 0.0, 0.0],
            [0.0, h * s, 0.0],
            "rigid-body rotation about x (synthetic)",
        ),
        (
            2,
            [0.0, s, 0.0],
            [-h * s, 0.0, 0.0],
            "rigid-body rotation about y (synthetic)",
        ),
    ] {
        let mut mode = m.modes[0].clone();
        mode.id = id;
        mode.omega_rad_per_s = 0.0;
        mode.zeta = 0.0;
        mode.b = b.to_vec();
        mode.c = c.to_vec();
        mode.label = Some(label.into());
        mode.isolator = false;
        mode.source = None;
        mode.note = Some(format!(
            "synthetic: I = {RIGID_INERTIA_KG_M2:e} kg·m², node 11 at {h} m from the centre of mass"
        ));
        mode.printed_b_mag = None;
        mode.printed_c_mag = None;
        m.modes.insert(0, mode);
    }
    m
}

/// `ident-monte-carlo-rigid`: the design of [`monte_carlo_advanced`] on
/// [`advanced_with_rigid`] (12 modes, two of them rigid-body), identified with the
/// rigid-body b and c free and their ω = ζ = 0 held; checked against the finite-record
/// analysis (the stationary exact analysis does not exist for rigid-body modes).
pub fn monte_carlo_rigid(
    advanced: &ModalModel,
    seeds: usize,
    seed0: u64,
    progress: &(dyn Fn() + Sync),
) -> Result<(FigureStudy<Value>, Vec<Comparison>), MleError> {
    // Once per process: the catalogue item and its acceptance test share the run.
    crate::memo::once(format!("monte_carlo_rigid {seeds} {seed0} {advanced:?}"), || {
        monte_carlo_rigid_run(advanced, seeds, seed0, progress)
    })
}

fn monte_carlo_rigid_run(
    advanced: &ModalModel,
    seeds: usize,
    seed0: u64,
    progress: &(dyn Fn() + Sync),
) -> Result<(FigureStudy<Value>, Vec<Comparison>), MleError> {
    let truth = advanced_with_rigid(advanced);
    let design = advanced_design();
    let opts = IdentifyOptions {
        r0: Some(design.r0),
        ..IdentifyOptions::output_error()
    };
    let mc = monte_carlo(&truth, &design, &truth, &opts, seeds, seed0, progress)?;
    let rec = record_sigmas(&truth, &design, &mc)?;
    let spread = spread_sigmas(&truth, &design, &mc, seed0)?;
    let cmp = compare(&mc, &rec, &rec, &spread);
    let n_checked = cmp.iter().filter(|c| c.checked).count();
    let rigid: Vec<&Comparison> = cmp
        .iter()
        .zip(&mc.stats)
        .filter(|(_, s)| s.id.mode <= 2)
        .map(|(c, _)| c)
        .collect();
    let (inside, exceptions) = tally(&cmp, |c| c.ratio);
    let (inside_fisher, exceptions_fisher) = tally(&cmp, |c| c.ratio_fisher);
    let (inside_spread, exceptions_spread) = tally(&cmp, |c| c.ratio_spread);
    let rigid_text: Vec<String> = rigid
        .iter()
        .map(|c| format!("{} {} / {}", c.parameter, short(c.ratio, 3), short(c.ratio_spread, 3)))
        .collect();
    let about = format!(
        "Monte-Carlo check of the exact identifiability analysis extended to rigid-body modes (ACOSS-16 Recommendations: \"the capability to identify rigid-body modes … should be added to the exact identifiability analysis software\"). Truth and identification model: the first 10 advanced modes and two synthetic rigid-body rotations (modes 1 and 2, about x and y; I = {} kg·m², node 11 at {} m from the centre of mass; the report's values are not public), Test Signal 2, rate measurements, {} s, {} seeded experiments, each identified by output-error MLE with the rigid-body b and c free and their ω = ζ = 0 held ({} parameters). The two rigid bodies share the root s = 0, so only the sum of c b^T is identifiable: the 2×2 block of their b at the pivot inputs is held (8 of their 12 coefficients free). The stationary exact analysis has no answer here (a rigid body's residual covariance grows without bound, Section 5); the prediction is the expected Fisher information of the sampled finite record from rest. {} of {n_checked} parameters with a predicted relative error below 10 % have an empirical standard deviation within [0.8, 1.25] of it; outside: {}. With the record-to-record variation of the information ({SPREAD_RECORDS} other test signals, each record's F⁻¹ at the truth averaged): {} of {n_checked}; outside: {}. Rigid-body coefficients, empirical over the finite-record / record-to-record prediction: {}. Against the runs' own (N H)⁻¹: {} of {n_checked}; outside: {}. Under TS2 a rigid body's rate is the white test sample itself, so its information grows like T; with position sensors or TS1 it grows like T² … T⁴ (checked in analyses/tests/mle.rs). Dotted lines: the 95 % sampling band of a standard deviation from {} runs.",
        short(RIGID_INERTIA_KG_M2, 3),
        RIGID_ARM_M,
        design.duration_s,
        mc.converged,
        mc.ids.len(),
        inside,
        listed(&exceptions),
        inside_spread,
        listed(&exceptions_spread),
        listed(&rigid_text),
        inside_fisher,
        listed(&exceptions_fisher),
        mc.converged,
    );
    let record = json!({
        "truth": truth.modes.iter().map(|m| json!({"id": m.id, "omega_rad_per_s": m.omega_rad_per_s, "zeta": m.zeta, "b": m.b, "c": m.c})).collect::<Vec<_>>(),
        "rigid_inertia_kg_m2": RIGID_INERTIA_KG_M2, "rigid_arm_m": RIGID_ARM_M,
        "design": design, "seeds": seeds, "first_seed": seed0,
        "converged": mc.converged, "checked": n_checked, "inside_0_8_1_25": inside, "exceptions": exceptions,
        "inside_0_8_1_25_spread": inside_spread, "exceptions_spread": exceptions_spread,
        "spread_records": SPREAD_RECORDS, "spread_first_seed": seed0 + SPREAD_SEED_OFFSET,
        "inside_0_8_1_25_fisher": inside_fisher, "exceptions_fisher": exceptions_fisher,
        "comparison": cmp, "failed_runs": failed_runs(&mc),
    });
    Ok((
        monte_carlo_study(
            "Identification Monte Carlo with rigid-body modes: empirical vs finite-record prediction (12 modes, TS2, rate)",
            about,
            Primary::Record,
            &cmp,
            mc.converged,
            record,
        ),
        cmp,
    ))
}

/// Run sets of [`monte_carlo_roll`] (without the filter, with it from rest, the
/// steady-state filter on 300 s and on [`ROLL_LONG_S`] records).
pub const ROLL_RUN_SETS: usize = 4;

/// One filter's roll-axis Monte Carlo.
#[derive(Debug, Clone, serde::Serialize)]
pub struct RollCheck {
    /// `no filter` / `Kalman filter` and the record length.
    pub filter: String,
    /// Record length (s).
    pub duration_s: f64,
    /// Expected-likelihood minimum (ω, ζ).
    pub el_minimum: (f64, f64),
    /// Monte-Carlo mean (ω, ζ).
    pub mean: (f64, f64),
    /// Standard errors of the means.
    pub se: (f64, f64),
    /// (mean − minimum)/se.
    pub deviation_in_se: (f64, f64),
    /// Runs whose ζ̂ reached the stability boundary (ζ̂ < 1e-6).
    pub at_boundary: usize,
    /// Converged runs.
    pub runs: usize,
    /// (ω̂, ζ̂) per run.
    pub estimates: Vec<(f64, f64)>,
}

/// The longer roll-axis record of [`monte_carlo_roll`] (s).
pub const ROLL_LONG_S: f64 = 1200.0;

/// `ident-monte-carlo-roll`: the baseline roll axis (7-mode truth), a 1-mode model at
/// mode 9 (ω, ζ identified, b at the truth's), 200 Hz, W = 0.01 U₁, U₁ = 4e-2,
/// R₁ = 1e-14, 300 s, without the filter, with the filter from rest (the exact one for a
/// record from rest) and with the steady-state filter from the first sample, and with the
/// steady-state filter on [`ROLL_LONG_S`]; the Monte-Carlo means against the
/// expected-likelihood minima of Figs 4-5 and 4-6.
pub fn monte_carlo_roll(
    baseline: &ModalModel,
    seeds: usize,
    seed0: u64,
    progress: &(dyn Fn() + Sync),
) -> Result<(FigureStudy<Value>, Vec<RollCheck>), MleError> {
    // Once per process: the catalogue item and its acceptance test share the run.
    crate::memo::once(format!("monte_carlo_roll {seeds} {seed0} {baseline:?}"), || {
        monte_carlo_roll_run(baseline, seeds, seed0, progress)
    })
}

fn monte_carlo_roll_run(
    baseline: &ModalModel,
    seeds: usize,
    seed0: u64,
    progress: &(dyn Fn() + Sync),
) -> Result<(FigureStudy<Value>, Vec<RollCheck>), MleError> {
    let truth = roll_axis(baseline);
    let start = truth.with_modes(&[9]);
    let (w_t, z_t) = (start.modes[0].omega_rad_per_s, start.modes[0].zeta);
    let design = Design::report(TestSignal::Ts1, OutputKind::Position);
    let mut checks = Vec::new();
    // (filter: None, Some(from rest)), record length.
    let sets: [(Option<bool>, f64); ROLL_RUN_SETS] = [
        (None, design.duration_s),
        (Some(true), design.duration_s),
        (Some(false), design.duration_s),
        (Some(false), ROLL_LONG_S),
    ];
    for (filt, seconds) in sets {
        let design = Design {
            duration_s: seconds,
            ..design.clone()
        };
        let mut setup = KalmanSetup::report();
        if filt.is_none() {
            setup.w0_filter = 0.0;
        }
        let lik = KalmanLikelihood::new(&truth, &setup).map_err(|e| MleError::InvalidModel(e.to_string()))?;
        let m = refine(&lik, &start, &truth, 9, w_t, z_t).map_err(|e| MleError::InvalidModel(e.to_string()))?;
        let opts = IdentifyOptions {
            filter: match filt {
                Some(from_rest) => Filter::Kalman {
                    w0: setup.w0_filter,
                    from_rest,
                },
                None => Filter::None,
            },
            r0: Some(design.r0),
            free: Some(vec![FreeKind::Omega2, FreeKind::TwoZetaOmega]),
            ..IdentifyOptions::output_error()
        };
        let mc = monte_carlo(&truth, &design, &start, &opts, seeds, seed0, progress)?;
        let est: Vec<(f64, f64)> = mc
            .runs
            .iter()
            .filter_map(|r| r.estimate.as_ref().ok())
            .map(|a| (a[0].sqrt(), a[1] / (2.0 * a[0].sqrt())))
            .collect();
        let stat = |v: Vec<f64>| {
            let n = v.len() as f64;
            let mean = v.iter().sum::<f64>() / n;
            let sd = (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
            (mean, sd / n.sqrt())
        };
        let (mw, sw) = stat(est.iter().map(|x| x.0).collect());
        let (mz, sz) = stat(est.iter().map(|x| x.1).collect());
        checks.push(RollCheck {
            filter: format!(
                "{}, {seconds} s",
                match filt {
                    Some(true) => "Kalman filter from rest",
                    Some(false) => "steady-state Kalman filter",
                    None => "no filter",
                }
            ),
            duration_s: seconds,
            el_minimum: (m.omega_rad_per_s, m.zeta),
            mean: (mw, mz),
            se: (sw, sz),
            deviation_in_se: ((mw - m.omega_rad_per_s) / sw, (mz - m.zeta) / sz),
            at_boundary: est.iter().filter(|x| x.1 < 1e-6).count(),
            runs: est.len(),
            estimates: est,
        });
    }
    let lines: Vec<String> = checks
        .iter()
        .map(|c| {
            format!(
                "{}: I* minimum ω = {} rad/s, ζ = {}; Monte-Carlo mean ω = {} ± {}, ζ = {} ± {} (standard errors), i.e. {} and {} SE from the minimum; {} of {} runs end on the stability boundary ζ → 0",
                c.filter,
                short(c.el_minimum.0, 7),
                short(c.el_minimum.1, 5),
                short(c.mean.0, 7),
                short(c.se.0, 2),
                short(c.mean.1, 5),
                short(c.se.1, 2),
                short(c.deviation_in_se.0, 2),
                short(c.deviation_in_se.1, 2),
                c.at_boundary,
                c.runs
            )
        })
        .collect();
    let about = format!(
        "Monte-Carlo check of the expected-likelihood biases (ACOSS-16 Figs 4-5, 4-6, Section 4): the baseline roll axis (7 modes) at 200 Hz, W = 0.01 U₁, U₁ = 4e-2, R₁ = 1e-14, 300 s, a one-mode model at mode 9 (ω, ζ identified; b at the truth's, as in the sweeps), {seeds} seeds each. {}. The records start at rest, and the filter is the exact one for them: time-varying from the known rest state (P0 = 0) until it is the steady-state filter. Its covariance takes the whole 300 s to grow (the mode's 1/(ζω) is 100 s and the process noise weak), so the steady-state filter run from the first sample, shown for comparison, misweights the start of the record and its mean ζ falls short of the I* minimum. On {ROLL_LONG_S} s records the start matters less and the steady-state filter's mean is within the standard errors. Some runs' record minimum lies beyond the stability boundary, and their damping is held there (ζ = 1e-9) while their frequency is still estimated; at {ROLL_LONG_S} s no run reaches the boundary. The spread of the runs is far wider than the curvature of I* predicts (the residual of a one-mode model holds the six unmodelled modes' response, which is coloured, not white), so the test is on the means.",
        lines.join(". ")
    );
    let runs: Vec<RunSet> = checks
        .iter()
        .map(|c| (c.filter.clone(), c.estimates.clone(), c.el_minimum))
        .collect();
    let record = json!({"design": design, "seeds": seeds, "first_seed": seed0, "checks": checks.iter().map(|c| json!({
        "filter": c.filter, "duration_s": c.duration_s, "el_minimum": c.el_minimum, "mean": c.mean, "se": c.se, "deviation_in_se": c.deviation_in_se,
        "at_boundary": c.at_boundary, "runs": c.runs})).collect::<Vec<_>>()});
    Ok((
        bias_study(
            "Identification Monte Carlo: biases against the expected-likelihood minima, roll axis",
            about,
            &runs,
            (w_t, z_t),
            record,
        ),
        checks,
    ))
}

/// What [`add_one_mode`] compares.
#[derive(Debug, Clone)]
pub struct AddOneModeCheck {
    /// Add one mode at a time (close modes together).
    pub add: Identification,
    /// All modes at once.
    pub all: Identification,
    /// |add − all| / σ_all per parameter.
    pub diffs: Vec<f64>,
    /// The same, strictly one mode at a time.
    pub strict_diffs: Vec<f64>,
}

/// `ident-add-one-mode` (ACOSS-16 Fig. 6-3): modes added one at a time from low to high
/// frequency up to 10 (close modes together, [`crate::mle::procedure::add_groups`]), I per
/// model order, on a record of the first 10 advanced modes (Test Signal 1, position
/// sensors — Table 6-4's inputs — 300 s, seed 1), the estimates compared with all 10 modes
/// at once, and strictly one at a time for comparison. (With TS2 and rate sensors the higher modes
/// dominate the record and a mode estimated before them absorbs their response: the
/// procedure then ends at I = 1357 against −34 for all at once.)
pub fn add_one_mode(advanced: &ModalModel) -> Result<(FigureStudy<Value>, AddOneModeCheck), MleError> {
    let design = Design::report(TestSignal::Ts1, OutputKind::Position);
    let start = advanced_first(advanced, 10, OutputKind::Position);
    let base = IdentifyOptions {
        r0: Some(design.r0),
        ..IdentifyOptions::output_error()
    };
    let add_opts = IdentifyOptions {
        method: Method::AddOneMode,
        ..base.clone()
    };
    let exp10 = crate::mle::experiment::simulate(&start, &design)?;
    let add = identify(&exp10, &start, &add_opts)?;
    let all = identify(&exp10, &start, &base)?;
    let strict = identify(
        &exp10,
        &start,
        &IdentifyOptions {
            add_together: 0.0,
            ..add_opts.clone()
        },
    )?;
    let diff_of = |x: &Identification| -> Vec<f64> {
        (0..x.estimate.len())
            .map(|p| (x.estimate[p] - all.estimate[p]).abs() / all.sigma[p])
            .collect()
    };
    let diffs = diff_of(&add);
    let strict_diffs = diff_of(&strict);
    let worst = diffs.iter().cloned().fold(0.0, f64::max);
    let within = diffs.iter().filter(|d| **d <= 1.0).count();
    let strict_worst = strict_diffs.iter().cloned().fold(0.0, f64::max);
    let strict_within = strict_diffs.iter().filter(|d| **d <= 1.0).count();
    let mut strict_modes: Vec<u32> = strict_diffs
        .iter()
        .zip(&strict.ids)
        .filter(|(d, _)| **d > 1.0)
        .map(|(_, id)| id.mode)
        .collect();
    strict_modes.dedup();
    let settings = json!({"filter": "no filter (output error)", "method": "add-one-mode", "design": design});
    let mut st = identification_study(
        &add,
        &start,
        Some(&start),
        &exp10,
        "simulated record of the first 10 advanced modes (seed 1)",
        settings,
    );
    st.caption = "Add one mode at a time: I per identification-model order (Fig. 6-3)".into();
    st.about_md = format!(
        "ACOSS-16 Section 6, \"Add One Mode at a Time\" and Fig. 6-3: Test Signal 1, position sensors, Table 3-2 intensities, no process noise, 300 s, seed 1; the first 10 modes of the advanced concept added from low to high frequency, only the new modes' parameters estimated at each step (started at the truth's values). Modes closer than 10 times the bound of (5-40), |Δω|/ω < 10·2ζ (here 10 %), are added together — the report's \"in some cases it is expected that maybe two or three modes would have to be added at one time\": {}. I per order: {} (the report's curve levels off because its isolator modes are missing; here the record has exactly the 10 modes, so I falls to the noise level at order 10). Against all 10 modes at once from the same record: {} of {} parameters agree within one standard deviation of the all-at-once estimate, the largest difference is {} σ (I {} against {}). Strictly one mode at a time (`--add-together 0`): {} of {} within one σ, the largest difference {} σ, in modes {} (mode 9 is estimated while its neighbour 5 % away is still missing). {}",
        add.stages
            .iter()
            .map(|s| s.label.clone())
            .collect::<Vec<_>>()
            .join("; "),
        add.stages
            .iter()
            .map(|s| format!("{} at order {}", short(s.value, 7), s.model_modes))
            .collect::<Vec<_>>()
            .join(", "),
        within,
        diffs.len(),
        short(worst, 3),
        short(add.value, 8),
        short(all.value, 8),
        strict_within,
        strict_diffs.len(),
        short(strict_worst, 3),
        listed(&strict_modes.iter().map(|m| m.to_string()).collect::<Vec<_>>()),
        st.about_md
    );
    st.record["ten_mode_truth"] = json!({"add_one_mode_value": add.value, "all_at_once_value": all.value,
        "difference_in_sigma": diffs, "within_one_sigma": within, "stages": add.stages,
        "add_together": add_opts.add_together,
        "strictly_one_at_a_time": {"difference_in_sigma": strict_diffs, "within_one_sigma": strict_within,
            "value": strict.value, "stages": strict.stages}});
    Ok((
        st,
        AddOneModeCheck {
            add,
            all,
            diffs,
            strict_diffs,
        },
    ))
}
