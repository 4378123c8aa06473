//! Studies of the user's own data that the documents have no figure for: the pole–zero
//! map of a plant with an optional controller (`acoss pzmap`) and ERA on measured free
//! decays (`acoss era`). The catalogue's figures of these kinds (Figs 6-12..6-15,
//! cases-era) are presets of the Section 6 and CASES studies; these take any model and any
//! record.

use super::control::{s_plane_panel, set, window};
use super::{FigureStudy, SourcedModel};
use crate::cases::CasesError;
use crate::cases::era::{EraOptions, EraResult, era};
use crate::control::ControlError;
use crate::control::nyquist::closed_loop_eigen;
use crate::control::transfer::{ModalPlant, Transfer};
use crate::fmt::short;
use crate::linalg::c64;
use crate::lti::ss::StateSpace;
use crate::lti::zeros::{invariant_zeros, poles};
use crate::plot::{
    Curve, FigureData, Glyph, Guide, LinePanel, LinePlot, Part, PlanePanel, PlanePoint, PointSet, Quantity, Scale,
    Timeline, Tone,
};
use crate::records::Record;
use serde_json::{Value, json};

/// A controller for [`pz_map`]: its matrices ($u = -Ky$) and where it came from.
#[derive(Debug, Clone)]
pub struct NamedController<'a> {
    /// The compensator, negative-feedback convention.
    pub ss: &'a StateSpace,
    /// File name (for the text).
    pub source: &'a str,
}

fn pz_json(v: &[c64]) -> Vec<Value> {
    v.iter().map(|z| json!([z.re, z.im])).collect()
}

/// Poles and transmission zeros of the plant (the modal realisation (4-3) of `sm`), and
/// with a controller $K$ ($u = -Ky$) its poles and zeros and the closed-loop poles
/// $\lambda\begin{bmatrix}A - BD_KC & -BC_K\\ B_KC & A_K\end{bmatrix}$ (for $D = 0$).
///
/// Zeros are the finite invariant zeros $\det\begin{bmatrix}sI-A & B\\ -C & D\end{bmatrix}
/// = 0$ ([`invariant_zeros`]); the record lists every one, the view shows those within
/// three times the largest plant pole magnitude.
pub fn pz_map(sm: &SourcedModel, controller: Option<NamedController<'_>>) -> Result<FigureStudy<Value>, ControlError> {
    let m = &sm.model;
    let plant = ModalPlant::new(m);
    let p_poles = plant.poles().to_vec();
    let ss = StateSpace::from_modal(m);
    let zeros = invariant_zeros(&ss.a, &ss.b, &ss.c, &ss.d).map_err(ControlError::from)?;
    let mut sets = vec![
        set(
            "plant poles",
            "plant_poles",
            &p_poles,
            Glyph::Cross,
            Tone::Series(0),
            "p",
            Some(m),
        ),
        set(
            "plant zeros",
            "plant_zeros",
            &zeros.finite,
            Glyph::Ring,
            Tone::Series(0),
            "z",
            None,
        ),
    ];
    let mut framing = vec![p_poles.clone(), zeros.finite.clone()];
    let mut record = json!({
        "inputs": {"model": {"name": m.name, "source": sm.source, "n_modes": m.n_modes(), "n_inputs": m.n_inputs(), "n_outputs": m.n_outputs()}},
        "plant": {"poles": pz_json(&p_poles), "zeros": pz_json(&zeros.finite), "normal_rank": zeros.normal_rank,
                   "infinite_zero_orders": zeros.infinite_orders,
                   "max_pole_real_part": p_poles.iter().map(|z| z.re).fold(f64::NEG_INFINITY, f64::max),
                   "rhp_zeros": zeros.finite.iter().filter(|z| z.re > 0.0).count()},
    });
    let mut text = format!(
        "Poles and transmission zeros of `{}` ({}; {} modes, {} outputs × {} inputs, {} states): {} poles (max Re = {}), {} finite zeros ({} in the right half-plane), normal rank {}.",
        m.name,
        sm.source,
        m.n_modes(),
        m.n_outputs(),
        m.n_inputs(),
        ss.n_states(),
        p_poles.len(),
        short(p_poles.iter().map(|z| z.re).fold(f64::NEG_INFINITY, f64::max), 4),
        zeros.finite.len(),
        zeros.finite.iter().filter(|z| z.re > 0.0).count(),
        zeros.normal_rank
    );
    if let Some(k) = controller {
        if k.ss.n_inputs() != m.n_outputs() || k.ss.n_outputs() != m.n_inputs() {
            return Err(ControlError::InvalidModel(format!(
                "{}: the controller has {} inputs and {} outputs; u = −Ky with this plant needs {} inputs (the plant's outputs) and {} outputs (its inputs)",
                k.source,
                k.ss.n_inputs(),
                k.ss.n_outputs(),
                m.n_outputs(),
                m.n_inputs()
            )));
        }
        let kp = if k.ss.n_states() > 0 {
            poles(&k.ss.a).map_err(ControlError::from)?
        } else {
            Vec::new()
        };
        let kz = invariant_zeros(&k.ss.a, &k.ss.b, &k.ss.c, &k.ss.d).map_err(ControlError::from)?;
        let cl = closed_loop_eigen(&ss, k.ss)?;
        sets.push(set(
            "controller poles",
            "controller_poles",
            &kp,
            Glyph::Cross,
            Tone::Series(1),
            "p_K",
            None,
        ));
        sets.push(set(
            "controller zeros",
            "controller_zeros",
            &kz.finite,
            Glyph::Ring,
            Tone::Series(1),
            "z_K",
            None,
        ));
        sets.push(set(
            "closed-loop poles",
            "closed_loop_poles",
            &cl.eigenvalues,
            Glyph::Cross,
            Tone::Alert,
            "λ",
            None,
        ));
        framing.push(cl.eigenvalues.clone());
        record["controller"] = json!({"source": k.source, "n_states": k.ss.n_states(), "poles": pz_json(&kp), "zeros": pz_json(&kz.finite)});
        record["closed_loop"] = json!({"poles": pz_json(&cl.eigenvalues), "max_real_part": cl.max_real_part, "unstable": cl.unstable, "marginal": cl.marginal, "stable": cl.stable});
        text.push_str(&format!(
            "\n\n**Controller** `{}` ({} states, u = −Ky): {} poles, {} finite zeros. **Closed loop** ({} states): max Re λ = {}, {} unstable, {} on the imaginary axis: **{}**.",
            k.source,
            k.ss.n_states(),
            kp.len(),
            kz.finite.len(),
            cl.n_states,
            short(cl.max_real_part, 4),
            cl.unstable,
            cl.marginal,
            if cl.stable { "stable" } else { "not asymptotically stable" }
        ));
    }
    let r_max = 3.0 * p_poles.iter().map(|z| z.norm()).fold(0.0, f64::max).max(1e-9);
    let refs: Vec<&[c64]> = framing.iter().map(|v| v.as_slice()).collect();
    let (xr, yr) = window(&refs, r_max);
    let outside: usize = sets
        .iter()
        .flat_map(|s| s.points.iter())
        .filter(|p| p.x < xr.0 || p.x > xr.1 || p.y < yr.0 || p.y > yr.1)
        .count();
    text.push_str(&format!(
        "\n\nView: Re s {} .. {}, Im s {} .. {} rad/s (equal scales); {outside} points lie outside and are in the CSV and the JSON. Hover a pole or zero for its value, natural frequency and damping (and mode number for plant poles).\n",
        short(xr.0, 3),
        short(xr.1, 3),
        short(yr.0, 3),
        short(yr.1, 3)
    ));
    let caption = if record.get("controller").is_some() {
        "Poles and Zeros of the Plant, the Controller and the Closed Loop"
    } else {
        "Poles and Transmission Zeros of the Plant"
    };
    Ok(FigureStudy {
        caption: caption.into(),
        about_md: text,
        record,
        figure: FigureData::single(Part::Plane(s_plane_panel(caption, sets, (xr, yr), None))),
    })
}

/// Settings of [`era_records`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EraSettings {
    /// Realisation order (even); `None`: the numerical rank of the Hankel matrix (the
    /// largest gap in its singular values), at most `max_order`.
    pub order: Option<usize>,
    /// Largest order tried (stabilisation diagram and automatic order).
    pub max_order: usize,
}

impl Default for EraSettings {
    fn default() -> Self {
        EraSettings {
            order: None,
            max_order: 40,
        }
    }
}

/// One identified mode of [`era_records`].
#[derive(Debug, Clone, serde::Serialize)]
pub struct EraModeOut {
    /// Natural frequency (rad/s).
    pub omega_rad_per_s: f64,
    /// Frequency (Hz).
    pub freq_hz: f64,
    /// Damping ratio.
    pub zeta: f64,
    /// Continuous eigenvalue (Re, Im) in 1/s.
    pub s: (f64, f64),
    /// Output EMAC (0..1): temporal consistency.
    pub emac: f64,
    /// Modal phase collinearity (0..1): 1 for a real (normal) mode.
    pub mpc: f64,
    /// Modal singular value (contribution to the weighted Hankel matrix).
    pub msv: f64,
    /// Mode shape at the channels (real part after rotation to the largest component).
    pub shape: Vec<f64>,
}

fn check_records(records: &[Record]) -> Result<(usize, f64), CasesError> {
    let Some(first) = records.first() else {
        return Err(CasesError::InvalidParameter {
            field: "records".into(),
            value: "none".into(),
            reason: "ERA needs at least one record".into(),
        });
    };
    for r in &records[1..] {
        let names = |r: &Record| r.channels.iter().map(|c| c.name.clone()).collect::<Vec<_>>();
        if names(r) != names(first) {
            return Err(CasesError::InvalidParameter {
                field: format!("{}: channels", r.source),
                value: names(r).join(", "),
                reason: format!(
                    "every record needs the channels of {} ({})",
                    first.source,
                    names(first).join(", ")
                ),
            });
        }
        if (r.dt_s - first.dt_s).abs() > 1e-9 * first.dt_s {
            return Err(CasesError::InvalidParameter {
                field: format!("{}: sample time", r.source),
                value: format!("{} s", r.dt_s),
                reason: format!(
                    "every record needs the sample time of {} ({} s)",
                    first.source, first.dt_s
                ),
            });
        }
    }
    let n = records.iter().map(|r| r.n_samples()).min().unwrap_or(0);
    if n < 8 {
        return Err(CasesError::InvalidParameter {
            field: format!("{}: samples", first.source),
            value: n.to_string(),
            reason: "ERA needs at least 8 samples per record".into(),
        });
    }
    Ok((n, first.dt_s))
}

/// The Hankel sizes for `n` samples of `p` outputs and `r` records: about 200 rows
/// ($p\alpha$) and 400 columns ($r\beta$), within the samples.
fn hankel_size(n: usize, p: usize, r: usize) -> (usize, usize) {
    let alpha = 200usize.div_ceil(p).clamp(2, (n / 3).max(2));
    let beta = 400usize.div_ceil(r).max(alpha).min(n - alpha).max(1);
    (alpha, beta)
}

/// The response of the identified modes: $\hat y_k = \sum_i 2\,\mathrm{Re}(\phi_i a_{ij}
/// z_i^k)$ for record $j$ (real poles once).
fn reconstruct(res: &EraResult, j: usize, n: usize, p: usize) -> Vec<f64> {
    let mut y = vec![0.0; n * p];
    for m in &res.modes {
        let factor = if m.z.im > 0.0 { 2.0 } else { 1.0 };
        let mut zk = c64::new(1.0, 0.0);
        for k in 0..n {
            for (i, phi) in m.shape.iter().enumerate() {
                y[k * p + i] += factor * (phi * m.amplitude[j] * zk).re;
            }
            zk *= m.z;
        }
    }
    y
}

/// ERA (Juang & Pappa; [`era`]) on the user's free-decay or impulse-response records:
/// one record per input (or per test), all with the same channels and sample time.
/// Channels are weighted by 1/RMS so that sensors in different units count alike.
pub fn era_records(records: &[Record], s: &EraSettings) -> Result<FigureStudy<Value>, CasesError> {
    let (n, dt) = check_records(records)?;
    let p = records[0].channels.len();
    let r = records.len();
    let mut ms = vec![0.0; p];
    for rec in records {
        for k in 0..n {
            for (i, acc) in ms.iter_mut().enumerate() {
                *acc += rec.data[k * p + i].powi(2);
            }
        }
    }
    let weights: Vec<f64> = ms
        .iter()
        .enumerate()
        .map(|(i, v)| {
            let rms = (v / (n * r) as f64).sqrt();
            if rms > 0.0 {
                Ok(1.0 / rms)
            } else {
                Err(CasesError::InvalidParameter {
                    field: format!("channel {}", records[0].channels[i].name),
                    value: "0".into(),
                    reason: "the channel is zero in every record".into(),
                })
            }
        })
        .collect::<Result<_, _>>()?;
    let (alpha, beta) = hankel_size(n, p, r);
    let rank_max = (p * alpha).min(r * beta);
    let max_order = s.max_order.clamp(2, rank_max);
    let decays: Vec<&[f64]> = records.iter().map(|rec| &rec.data[..n * p]).collect();
    let first = era(
        &decays,
        p,
        dt,
        &weights,
        &EraOptions {
            block_rows: alpha,
            block_cols: beta,
            order: 2.min(rank_max),
            max_stab_order: max_order,
        },
    )?;
    // Singular values below 1e-13 σ₁ are rounding: no realisation beyond that rank.
    let s0 = first.singular_values[0];
    let rank = first.singular_values.iter().filter(|v| **v > 1e-13 * s0).count().max(1);
    let order = match s.order {
        Some(o) if o <= rank_max && o > rank && o % 2 == 0 => {
            return Err(CasesError::InvalidParameter {
                field: "order".into(),
                value: o.to_string(),
                reason: format!(
                    "the records' Hankel matrix has numerical rank {rank} (singular values above 1e-13 σ₁): a realisation of higher order is rounding noise"
                ),
            });
        }
        Some(o) => {
            if o == 0 || o % 2 == 1 || o > rank_max {
                return Err(CasesError::InvalidParameter {
                    field: "order".into(),
                    value: o.to_string(),
                    reason: format!(
                        "must be even and in 2..={} (the Hankel matrix is {}×{})",
                        rank_max - rank_max % 2,
                        p * alpha,
                        r * beta
                    ),
                });
            }
            o
        }
        None => (first.gap_order + first.gap_order % 2)
            .min(rank - rank % 2)
            .clamp(2, max_order - max_order % 2),
    };
    let res = era(
        &decays,
        p,
        dt,
        &weights,
        &EraOptions {
            block_rows: alpha,
            block_cols: beta,
            order,
            max_stab_order: 0,
        },
    )?;
    let nyquist_hz = 0.5 / dt;
    let modes: Vec<EraModeOut> = res
        .modes
        .iter()
        .filter(|m| m.z.im > 0.0)
        .map(|m| {
            let big = m
                .shape
                .iter()
                .copied()
                .max_by(|a, b| a.norm().total_cmp(&b.norm()))
                .unwrap_or(c64::new(1.0, 0.0));
            let rot = if big.norm() > 0.0 {
                big.conj() / big.norm()
            } else {
                c64::new(1.0, 0.0)
            };
            EraModeOut {
                omega_rad_per_s: m.s.norm(),
                freq_hz: m.freq_hz,
                zeta: m.zeta,
                s: (m.s.re, m.s.im),
                emac: m.emac,
                mpc: m.mpc,
                msv: m.msv,
                shape: m.shape.iter().map(|v| (v * rot).re).collect(),
            }
        })
        .collect();
    // Fit of the identified modes to every record.
    let mut fit = Vec::new();
    for (j, rec) in records.iter().enumerate() {
        let yh = reconstruct(&res, j, n, p);
        let (mut e2, mut y2) = (0.0, 0.0);
        for k in 0..n * p {
            let w = weights[k % p];
            e2 += ((rec.data[k] - yh[k]) * w).powi(2);
            y2 += (rec.data[k] * w).powi(2);
        }
        fit.push((rec.source.clone(), (e2 / y2).sqrt(), yh));
    }
    // Singular values.
    let nsv = res.singular_values.len().min(2 * max_order).max(2);
    let mut svp = LinePanel::new(
        "sv",
        format!("Hankel singular values σᵢ/σ₁ (order used: {order})"),
        Quantity::new("log₁₀ σᵢ/σ₁", "", "log10_sv"),
    );
    svp.y_step_hint = Some(1.0);
    svp.curves = vec![Curve::series(
        0,
        "σᵢ/σ₁",
        "log10_sv",
        (0..nsv)
            .map(|i| (res.singular_values[i] / s0).max(1e-16).log10())
            .collect(),
    )];
    svp.x_guides = vec![Guide {
        at: order as f64,
        label: format!("order {order}"),
    }];
    let sv_part = Part::Lines(LinePlot {
        x: Quantity::new("index", "", "index"),
        x_scale: Scale::Linear,
        x_range_hint: Some((0.0, nsv as f64 + 1.0)),
        xs: (1..=nsv).map(|i| i as f64).collect(),
        panels: vec![svp],
        timeline: Timeline::None,
    });
    // Stabilisation diagram (frequency in Hz, log axis by log₁₀ f as in cases-era).
    let (mut stable, mut other) = (Vec::new(), Vec::new());
    for sp in &first.stabilization {
        if sp.freq_hz <= 0.0 || !sp.freq_hz.is_finite() {
            continue;
        }
        let pt = PlanePoint {
            x: sp.freq_hz.log10(),
            y: sp.order as f64,
            hover: format!(
                "order {}: f = {} Hz, ζ = {}{}",
                sp.order,
                short(sp.freq_hz, 5),
                short(sp.zeta, 3),
                if sp.stable { " (stable)" } else { "" }
            ),
        };
        if sp.stable { stable.push(pt) } else { other.push(pt) }
    }
    let idp: Vec<PlanePoint> = modes
        .iter()
        .map(|m| PlanePoint {
            x: m.freq_hz.log10(),
            y: order as f64,
            hover: format!(
                "identified: f = {} Hz (ω = {} rad/s), ζ = {}, EMAC = {}, MPC = {}",
                short(m.freq_hz, 6),
                short(m.omega_rad_per_s, 6),
                short(m.zeta, 4),
                short(m.emac, 3),
                short(m.mpc, 3)
            ),
        })
        .collect();
    let f_lo = modes
        .iter()
        .map(|m| m.freq_hz)
        .fold(nyquist_hz, f64::min)
        .max(1e-6 * nyquist_hz);
    let stab = PlanePanel {
        name: "stab".into(),
        title: "stabilisation diagram (dots: Δf < 1 %, Δζ < 5 % from the order below)".into(),
        x: Quantity::new("log₁₀ frequency (f in Hz)", "", "log10_f"),
        y: Quantity::new("model order", "", "order"),
        equal_aspect: false,
        window_hint: Some((
            ((0.5 * f_lo).log10(), nyquist_hz.log10() + 0.05),
            (0.0, max_order as f64 + 2.0),
        )),
        curves: vec![],
        sets: vec![
            PointSet {
                name: "stable".into(),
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
                points: other,
            },
            PointSet {
                name: format!("identified at order {order}"),
                csv: "identified".into(),
                glyph: Glyph::Ring,
                tone: Tone::Alert,
                points: idp,
            },
        ],
        marks: vec![],
        animation: None,
    };
    // The first record against the identified modes, at most 6 channels.
    let rec0 = &records[0];
    let shown = p.min(6);
    let panels: Vec<LinePanel> = (0..shown)
        .map(|i| {
            let ch = &rec0.channels[i];
            let mut pnl = LinePanel::new(
                format!("ch{}", i + 1),
                format!("{}: record and ERA model", ch.name),
                Quantity::new(ch.name.clone(), ch.unit.clone(), format!("ch{}", i + 1)),
            );
            pnl.curves = vec![
                Curve::series(
                    0,
                    "record",
                    format!("ch{}_record", i + 1),
                    (0..n).map(|k| rec0.data[k * p + i]).collect(),
                ),
                Curve::reference(
                    0,
                    "ERA model",
                    format!("ch{}_era", i + 1),
                    (0..n).map(|k| fit[0].2[k * p + i]).collect(),
                ),
            ];
            pnl
        })
        .collect();
    let time_part = Part::Lines(LinePlot {
        x: Quantity::new("time", "s", "t_s"),
        x_scale: Scale::Linear,
        x_range_hint: Some((rec0.t0_s, rec0.t0_s + (n - 1) as f64 * dt)),
        xs: (0..n).map(|k| rec0.t0_s + k as f64 * dt).collect(),
        panels,
        timeline: Timeline::Seconds,
    });
    let mut about = format!(
        "ERA (Juang & Pappa 1985, as in the CASES workflow) on {r} record(s) of {p} channel(s), {n} samples at dt = {} s (Nyquist {} Hz): Hankel matrix {}×{} (α = {alpha}, β = {beta}), order **{order}**{}.\n\n| mode | f (Hz) | ω (rad/s) | ζ | EMAC | MPC |\n|---|---|---|---|---|---|\n",
        short(dt, 6),
        short(nyquist_hz, 5),
        p * alpha,
        r * beta,
        if s.order.is_some() {
            " (given)"
        } else {
            " (from the largest singular-value gap)"
        }
    );
    for (k, m) in modes.iter().enumerate() {
        about.push_str(&format!(
            "| {} | {} | {} | {} | {} | {} |\n",
            k + 1,
            short(m.freq_hz, 6),
            short(m.omega_rad_per_s, 6),
            short(m.zeta, 4),
            short(m.emac, 3),
            short(m.mpc, 3)
        ));
    }
    about.push_str(&format!(
        "\nFit (weighted relative residual of the identified modes' response): {}. The time panels show the first record ({}) and the response of the identified modes.\n",
        fit.iter()
            .map(|(src, e, _)| format!("{src} {}", short(*e, 3)))
            .collect::<Vec<_>>()
            .join(", "),
        rec0.source
    ));
    Ok(FigureStudy {
        caption: format!("ERA: {} modes from {r} record(s)", modes.len()),
        about_md: about,
        record: json!({
            "inputs": {"records": records.iter().map(|r| json!({"source": r.source, "samples": r.n_samples(), "dt_s": r.dt_s, "channels": r.channels})).collect::<Vec<_>>(),
                       "order": s.order, "max_order": max_order, "block_rows": alpha, "block_cols": beta, "weights": weights},
            "headline": {"order": order, "n_modes": modes.len(), "gap_order": first.gap_order,
                         "fit_rel_residual": fit.iter().map(|(src, e, _)| json!({"record": src, "value": e})).collect::<Vec<_>>()},
            "modes": modes,
            "singular_values": res.singular_values.iter().take(nsv).collect::<Vec<_>>(),
        }),
        figure: FigureData {
            parts: vec![sv_part, Part::Plane(stab), time_part],
        },
    })
}
