//! The predicted accuracy of output-error identification on a sampled experiment, with
//! process noise: the exact analysis extended (ACOSS-16 Recommendations, "Identification":
//! "stochastic errors due to process noise … test-signal shaping").
//!
//! # Purpose
//! The exact analysis of Section 5 ([`crate::ident::exact`]) gives $[\nabla^2I^*]^{-1}/T_{ID}$,
//! the error due to measurement noise, for the continuous model, and reflects Test Signal
//! 2 and rate sensors mode by mode (the Section 5 substitutions). This module computes,
//! for the *sampled* experiment of [`super::experiment`] (ZOH modes, TS1 or the
//! differenced TS2, position or rate sensors), the Fisher information per sample
//! $$H_{pq} = \frac1{2\pi}\int_{-\pi}^{\pi}\operatorname{tr}\big(R_d^{-1}\Psi_q(\theta)U_d(\theta)\Psi_p(\theta)^H\big)\,d\theta$$
//! and the score variance due to the process noise $w$ (through the actuators, shaped like
//! the test signal), which the output-error estimator leaves in its residual:
//! $$M_{pq} = \frac1{2\pi}\int_{-\pi}^{\pi}\operatorname{tr}\big(R_d^{-1}S_e(\theta)R_d^{-1}\Psi_q(\theta)U_d(\theta)\Psi_p(\theta)^H\big)\,d\theta,
//!   \quad S_e = G\,W_d\,G^H,$$
//! so that $\operatorname{cov}\hat\alpha = H^{-1}(H + M)H^{-1}/N$ (the sandwich of an
//! estimator whose weighting ignores the coloured part of its residual). $\Psi_p$ is
//! $\partial G/\partial\alpha_p$ of the sampled model, from the exact $\partial A$, $\partial B$ of
//! [`super::criterion::sample_with_sensitivities`].
//!
//! # Quadrature
//! The integrands are rational in $e^{j\theta}$ with peaks $\zeta_i\omega_iT$ wide at
//! $\omega_iT$. Trapezoidal rule on a merged grid: 4001 uniform points on $[0, \pi]$ and,
//! around every mode, points at $\pm$ 0.05 … 2000 half-widths (geometric), so that each
//! peak carries ~200 points. Checked against the Monte Carlo's own Hessians
//! (`analyses/tests/mle_acceptance.rs`).

use super::MleError;
use super::criterion::sample_with_sensitivities;
use super::experiment::Design;
use super::layout::{Layout, Slot};
use crate::ident::Structure;
use crate::ident::exact::spd_inverse;
use crate::model::{ModalModel, OutputKind};
use crate::section3::TestSignal;
use faer::{Mat, c64};

/// Predicted standard deviations of the layout's parameters.
#[derive(Debug, Clone)]
pub struct Prediction {
    /// The parameters (the layout of `model` with every parameter free).
    pub layout: Layout,
    /// Measurement noise only: $\sqrt{[H^{-1}]_{pp}/N}$.
    pub sigma_r: Vec<f64>,
    /// Measurement and process noise: $\sqrt{[H^{-1}(H+M)H^{-1}]_{pp}/N}$.
    pub sigma_rw: Vec<f64>,
    /// Number of quadrature points.
    pub points: usize,
}

fn inv2(m: [[c64; 2]; 2]) -> [[c64; 2]; 2] {
    let det = m[0][0] * m[1][1] - m[0][1] * m[1][0];
    let d = det.inv();
    [[m[1][1] * d, -m[0][1] * d], [-m[1][0] * d, m[0][0] * d]]
}

/// The grid on $[0, \pi]$.
fn grid(model: &ModalModel, t: f64) -> Vec<f64> {
    let pi = std::f64::consts::PI;
    let mut g: Vec<f64> = (0..=4000).map(|i| pi * i as f64 / 4000.0).collect();
    let offsets: Vec<f64> = (0..=120)
        .map(|k| 0.05 * (2000.0f64 / 0.05).powf(k as f64 / 120.0))
        .collect();
    for m in &model.modes {
        let (c, h) = (m.omega_rad_per_s * t, (m.zeta * m.omega_rad_per_s * t).max(1e-12));
        g.push(c);
        for o in &offsets {
            g.push(c + o * h);
            g.push(c - o * h);
        }
    }
    g.retain(|x| (0.0..=pi).contains(x));
    g.sort_by(f64::total_cmp);
    g.dedup_by(|a, b| (*a - *b).abs() <= 1e-15);
    g
}

/// The prediction for identifying every parameter of `model` (the truth, also the
/// identification model) from the experiment `design`.
pub fn predict(model: &ModalModel, design: &Design) -> Result<Prediction, MleError> {
    design.validate()?;
    if design.output == OutputKind::Acceleration {
        return Err(MleError::InvalidModel(
            "the sampled prediction is implemented for position and rate sensors".into(),
        ));
    }
    if design.r0 <= 0.0 {
        return Err(MleError::option(
            "r0",
            design.r0,
            "the prediction needs measurement noise R > 0",
        ));
    }
    let lay = Layout::new(model, None, None)?;
    let v = lay.values(&lay.start());
    let t = design.sample_time_s;
    let (ni, no, np) = (lay.n_in, lay.n_out, lay.n_params());
    let sm = v
        .iter()
        .map(|m| sample_with_sensitivities(m.a0, m.a1, t))
        .collect::<Result<Vec<_>, _>>()?;
    let hrow: [f64; 2] = match design.output {
        OutputKind::Position => [1.0, 0.0],
        _ => [0.0, 1.0],
    };
    let ilas = lay.structure == Structure::Ilas;
    let th = grid(model, t);
    let (ud, wd, rd) = (design.u0 / t, design.w0 / t, design.r0 / t);
    let mut h = Mat::<f64>::zeros(np, np);
    let mut mw = Mat::<f64>::zeros(np, np);
    let mut prev: Option<(f64, Mat<f64>, Mat<f64>)> = None;
    let zero = c64::new(0.0, 0.0);
    for &theta in &th {
        let z = c64::cis(theta);
        let shape = match design.test_signal {
            TestSignal::Ts1 => 1.0,
            TestSignal::Ts2 => (c64::new(1.0, 0.0) - z.inv()).norm_sqr() / (t * t),
        };
        // Per mode: g (modal force → sensed value) and its a0, a1 derivatives.
        let mut g = Vec::with_capacity(v.len());
        let mut dg = Vec::with_capacity(v.len());
        for s in &sm {
            let r = inv2([
                [z - s.a[0][0], c64::new(-s.a[0][1], 0.0)],
                [c64::new(-s.a[1][0], 0.0), z - s.a[1][1]],
            ]);
            let rv = |x: [c64; 2]| [r[0][0] * x[0] + r[0][1] * x[1], r[1][0] * x[0] + r[1][1] * x[1]];
            let rb = rv([c64::new(s.b[0], 0.0), c64::new(s.b[1], 0.0)]);
            let hv = |x: [c64; 2]| x[0] * hrow[0] + x[1] * hrow[1];
            g.push(hv(rb));
            let d = |j: usize| {
                let da = s.da[j];
                let dab = [da[0][0] * rb[0] + da[0][1] * rb[1], da[1][0] * rb[0] + da[1][1] * rb[1]];
                let x = rv([c64::new(s.db[j][0], 0.0) + dab[0], c64::new(s.db[j][1], 0.0) + dab[1]]);
                hv(x)
            };
            dg.push([d(0), d(1)]);
        }
        // G and the Ψ_p (column-major n_o × n_i).
        let mut gm = vec![zero; no * ni];
        for (k, m) in v.iter().enumerate() {
            for l in 0..ni {
                for j in 0..no {
                    gm[l * no + j] += g[k] * (m.c[j] * m.b[l]);
                }
            }
        }
        let psi: Vec<Vec<c64>> = lay
            .slots
            .iter()
            .map(|s| {
                let mut p = vec![zero; no * ni];
                match *s {
                    Slot::A0(k) | Slot::A1(k) => {
                        let jj = usize::from(matches!(s, Slot::A1(_)));
                        for l in 0..ni {
                            for j in 0..no {
                                p[l * no + j] = dg[k][jj] * (v[k].c[j] * v[k].b[l]);
                            }
                        }
                    }
                    Slot::B(k, l) => {
                        for j in 0..no {
                            p[l * no + j] += g[k] * v[k].c[j];
                        }
                        if ilas {
                            for ll in 0..ni {
                                p[ll * no + l] += g[k] * v[k].b[ll];
                            }
                        }
                    }
                    Slot::C(k, j) => {
                        for l in 0..ni {
                            p[l * no + j] += g[k] * v[k].b[l];
                        }
                    }
                }
                p
            })
            .collect();
        // S_e = G W Gᴴ (no × no), then F_pq and M_pq at this θ.
        let mut se = vec![zero; no * no];
        for a in 0..no {
            for b in 0..no {
                let mut acc = zero;
                for l in 0..ni {
                    acc += gm[l * no + a] * gm[l * no + b].conj();
                }
                se[a * no + b] = acc * (wd * shape);
            }
        }
        let f_here = Mat::<f64>::from_fn(np, np, |p, q| {
            let acc: c64 = psi[q].iter().zip(&psi[p]).map(|(a, b)| *a * b.conj()).sum();
            acc.re * ud * shape / rd
        });
        // tr(S_e Ψ_q Ψ_pᴴ) = Σ_{a,b} S_e[a,b] Σ_l Ψ_q[b,l] conj(Ψ_p[a,l]).
        let m_here = Mat::<f64>::from_fn(np, np, |p, q| {
            let mut acc = zero;
            for a in 0..no {
                for b in 0..no {
                    let mut x = zero;
                    for l in 0..ni {
                        x += psi[q][l * no + b] * psi[p][l * no + a].conj();
                    }
                    acc += se[a * no + b] * x;
                }
            }
            acc.re * ud * shape / (rd * rd)
        });
        if let Some((t0, f0, m0)) = &prev {
            let w = (theta - t0) * 0.5 / std::f64::consts::PI; // 2·∫₀^π / 2π, trapezoid halves
            h += (f0 + &f_here) * w;
            mw += (m0 + &m_here) * w;
        }
        prev = Some((theta, f_here, m_here));
    }
    let n = design.n_samples() as f64;
    let (hinv, _) = spd_inverse(&h)?;
    let cov_rw = &hinv * (&h + &mw) * &hinv;
    Ok(Prediction {
        sigma_r: (0..np).map(|p| (hinv[(p, p)] / n).sqrt()).collect(),
        sigma_rw: (0..np).map(|p| (cov_rw[(p, p)] / n).sqrt()).collect(),
        layout: lay,
        points: th.len(),
    })
}
