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

/// The checks of [`predict`] and [`predict_record`]: valid numbers, position or rate
/// sensors (their sensitivity states carry no direct feedthrough), measurement noise R > 0.
fn check_design(design: &Design, what: &str) -> Result<(), MleError> {
    design.validate()?;
    if design.output == OutputKind::Acceleration {
        return Err(MleError::InvalidModel(format!(
            "{what} is implemented for position and rate sensors"
        )));
    }
    if design.r0 <= 0.0 {
        return Err(MleError::option(
            "r0",
            design.r0,
            "the prediction needs measurement noise R > 0",
        ));
    }
    Ok(())
}

/// The prediction for identifying every parameter of `model` (the truth, also the
/// identification model) from the experiment `design`.
pub fn predict(model: &ModalModel, design: &Design) -> Result<Prediction, MleError> {
    check_design(design, "the sampled prediction")?;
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

/// The expected Fisher information of a finite record that starts at rest: the exact
/// analysis for rigid-body modes and start-up transients.
///
/// # Purpose
/// The stationary analyses (Section 5's $[\nabla^2I^*]^{-1}/T_{ID}$ and [`predict`]) need
/// every mode asymptotically stable: "the residual covariance … grows without bound"
/// otherwise, which "precludes the identification of rigid-body input and output influence
/// vectors" (Section 5, after (5-26)). ACOSS-16's recommendation: "the capability to
/// identify rigid-body modes … should be added to the exact identifiability analysis".
/// This function gives, for the sampled output-error experiment of
/// [`super::experiment::simulate`] ($N$ samples from rest, TS1 or the differenced TS2,
/// position or rate sensors, measurement noise $R_d = (R/T)I$),
/// $$\mathcal I_N = \sum_{k=0}^{N-1}E\big[\psi_k^TR_d^{-1}\psi_k\big],$$
/// $\psi_k = \partial\hat y_k/\partial\alpha$, whose inverse is the Cramér–Rao bound of the
/// estimate. It holds for rigid-body modes (whose $b$, $c$ information grows like $N^3$ or
/// faster with position sensors) and includes the start-up transient of lightly damped
/// modes that the stationary analysis leaves out.
///
/// # Method
/// Every $\psi_k$ is linear in the state $X_k$ of the per-mode sensitivity filters of
/// [`super::criterion`] driven by one input with unit modal force (the inputs are
/// independent and alike, so one covariance serves all): per mode the response $z$ and,
/// when $\omega^2$ or $2\zeta\omega$ is free, $\partial z/\partial a_0$, $\partial z/\partial a_1$
/// (the exactly sampled $6\times6$ system), and for TS2 the previous white sample.
/// $X_{k+1} = FX_k + Gv_k$, $E[v_k^2] = U/T$, $X_0 = 0$. The sum of the covariances
/// $S_N = \sum_{k<N}P_k$ comes from the segment composition
/// $$\Phi_{a+b} = \Phi_a\Phi_b,\quad P_{a+b} = \Phi_aP_b\Phi_a^T + P_a,\quad
///   S_{a+b} = S_a + \Phi_aS_b\Phi_a^T + b\,P_a$$
/// by binary powers of the one-step segment $(F,\ GG^TU/T,\ 0)$: $O(n_x^3\log N)$,
/// every term positive semidefinite (no cancellation, also for the polynomial growth of
/// rigid-body modes). Then $[\mathcal I_N]_{pq} = \sum_l\sum_{t,s}
/// (o_t^TR_d^{-1}o_s)\,[S_N]_{r_tr_s}$ over the terms $o\,X^{(l)}_r$ of $\psi_p$, $\psi_q$.
///
/// # Limits
/// Measurement noise only (process noise: [`predict`], stationary models). The bound is
/// the unconditional Cramér–Rao bound; the estimate's spread equals it when the record's
/// own information is close to its expectation (ergodic signals: flexible modes over
/// many time constants, a rigid body's rate under TS2). A rigid body seen at position
/// level, or at rate level under TS1, has a random-walk sensitivity whose information
/// varies from record to record by O(1): the spread is then larger than this bound
/// (E[F⁻¹] > E[F]⁻¹, checked by the Monte Carlo in `analyses/tests/mle_acceptance.rs`).
pub fn predict_record(model: &ModalModel, design: &Design) -> Result<RecordPrediction, MleError> {
    check_design(design, "the finite-record prediction")?;
    let lay = Layout::new(model, None, None)?;
    let v = lay.values(&lay.start());
    let t = design.sample_time_s;
    let (ni, no, np) = (lay.n_in, lay.n_out, lay.n_params());
    let nm = v.len();
    // State layout: per mode z (2), then ξ0 (2) and ξ1 (2) when the frequency parameters
    // are free; TS2's previous sample last.
    let mut need = vec![[false; 2]; nm];
    for s in &lay.slots {
        match *s {
            Slot::A0(k) => need[k][0] = true,
            Slot::A1(k) => need[k][1] = true,
            _ => {}
        }
    }
    let mut iz = vec![0; nm];
    let mut ixi = vec![[usize::MAX; 2]; nm];
    let mut nx = 0;
    for k in 0..nm {
        iz[k] = nx;
        nx += 2;
        for j in 0..2 {
            if need[k][j] {
                ixi[k][j] = nx;
                nx += 2;
            }
        }
    }
    let ts2 = design.test_signal == TestSignal::Ts2;
    let is = nx;
    if ts2 {
        nx += 1;
    }
    let mut f = Mat::<f64>::zeros(nx, nx);
    let mut g = Mat::<f64>::zeros(nx, 1);
    for (k, m) in v.iter().enumerate() {
        let s = sample_with_sensitivities(m.a0, m.a1, t)?;
        let put = |f: &mut Mat<f64>, r0: usize, c0: usize, a: &[[f64; 2]; 2]| {
            for i in 0..2 {
                for j in 0..2 {
                    f[(r0 + i, c0 + j)] = a[i][j];
                }
            }
        };
        put(&mut f, iz[k], iz[k], &s.a);
        let mut bcol = vec![(iz[k], s.b)];
        for j in 0..2 {
            if need[k][j] {
                put(&mut f, ixi[k][j], ixi[k][j], &s.a);
                put(&mut f, ixi[k][j], iz[k], &s.da[j]);
                bcol.push((ixi[k][j], s.db[j]));
            }
        }
        // Input u = v (TS1) or (v - s)/T (TS2).
        for (r, b) in bcol {
            for i in 0..2 {
                if ts2 {
                    g[(r + i, 0)] = b[i] / t;
                    f[(r + i, is)] = -b[i] / t;
                } else {
                    g[(r + i, 0)] = b[i];
                }
            }
        }
    }
    if ts2 {
        g[(is, 0)] = 1.0;
    }
    let n = design.n_samples();
    let q = &g * g.transpose() * (design.u0 / t);
    let sn = covariance_sum(&f, &q, n);
    // ψ_p for input l: terms (output vector, state index).
    let h = usize::from(design.output == OutputKind::Rate);
    let unit = |j: usize| (0..no).map(|m| if m == j { 1.0 } else { 0.0 }).collect::<Vec<f64>>();
    let scaled = |x: &[f64], a: f64| x.iter().map(|y| y * a).collect::<Vec<f64>>();
    let ilas = lay.structure == Structure::Ilas;
    let terms = |p: usize, l: usize| -> Vec<(Vec<f64>, usize)> {
        match lay.slots[p] {
            Slot::A0(k) | Slot::A1(k) => {
                let j = usize::from(matches!(lay.slots[p], Slot::A1(_)));
                vec![(scaled(&v[k].c, v[k].b[l]), ixi[k][j] + h)]
            }
            Slot::B(k, lb) => {
                let mut out = Vec::new();
                if l == lb {
                    out.push((v[k].c.clone(), iz[k] + h));
                }
                if ilas {
                    out.push((scaled(&unit(lb), v[k].b[l]), iz[k] + h));
                }
                out
            }
            Slot::C(k, j) => vec![(scaled(&unit(j), v[k].b[l]), iz[k] + h)],
        }
    };
    let rinv = t / design.r0;
    let mut info = Mat::<f64>::zeros(np, np);
    for l in 0..ni {
        let tl: Vec<Vec<(Vec<f64>, usize)>> = (0..np).map(|p| terms(p, l)).collect();
        for p in 0..np {
            for qq in p..np {
                let mut acc = 0.0;
                for (op, rp) in &tl[p] {
                    for (oq, rq) in &tl[qq] {
                        let w: f64 = op.iter().zip(oq).map(|(a, b)| a * b).sum::<f64>() * rinv;
                        acc += w * sn[(*rp, *rq)];
                    }
                }
                info[(p, qq)] += acc;
                if qq != p {
                    info[(qq, p)] += acc;
                }
            }
        }
    }
    let (cov, _) = spd_inverse(&info)?;
    Ok(RecordPrediction {
        sigma_r: (0..np).map(|p| cov[(p, p)].sqrt()).collect(),
        information: info,
        layout: lay,
    })
}

/// The result of [`predict_record`].
#[derive(Debug, Clone)]
pub struct RecordPrediction {
    /// The parameters (the layout of `model` with every parameter free).
    pub layout: Layout,
    /// $\sqrt{[\mathcal I_N^{-1}]_{pp}}$.
    pub sigma_r: Vec<f64>,
    /// $\mathcal I_N$, the expected Fisher information of the record.
    pub information: Mat<f64>,
}

/// $\sum_{k=0}^{n-1}P_k$ for $P_0 = 0$, $P_{k+1} = FP_kF^T + Q$ (segment composition by
/// binary powers; see [`predict_record`]).
pub fn covariance_sum(f: &Mat<f64>, q: &Mat<f64>, n: usize) -> Mat<f64> {
    let nx = f.nrows();
    // A segment of m steps: (Φ_m, P_m, S_m, m).
    type Segment = (Mat<f64>, Mat<f64>, Mat<f64>, usize);
    let combine = |a: &Segment, b: &Segment| -> Segment {
        let (pa, pb) = (&a.0, &b.0);
        let p = pa * &b.1 * pa.transpose() + &a.1;
        let s = &a.2 + pa * &b.2 * pa.transpose() + &a.1 * (b.3 as f64);
        let sym = |m: Mat<f64>| Mat::<f64>::from_fn(nx, nx, |i, j| 0.5 * (m[(i, j)] + m[(j, i)]));
        (pa * pb, sym(p), sym(s), a.3 + b.3)
    };
    let mut acc: Segment = (Mat::identity(nx, nx), Mat::zeros(nx, nx), Mat::zeros(nx, nx), 0);
    let mut pow: Segment = (f.clone(), q.clone(), Mat::zeros(nx, nx), 1);
    let mut m = n;
    while m > 0 {
        if m & 1 == 1 {
            acc = combine(&acc, &pow);
        }
        m >>= 1;
        if m > 0 {
            pow = combine(&pow, &pow);
        }
    }
    acc.2
}

/// The predicted spread of the estimates including the record-to-record variation of
/// the information: $\sigma_p = \sqrt{E_u\big[[\mathcal I(u)^{-1}]_{pp}\big]}$ over test-signal
/// records $u$ (the law of total variance for an efficient estimator:
/// $\operatorname{var}\hat\alpha = E[\operatorname{var}(\hat\alpha\mid u)] = E[\mathcal I(u)^{-1}]$).
///
/// # Purpose
/// [`predict_record`] gives $E[\mathcal I(u)]^{-1}$, the Cramér–Rao bound of the expected
/// information. When a parameter's sensitivity is a narrow-band signal whose correlation
/// time is a good part of the record (the frequency and damping of a mode with
/// $1/\zeta\omega$ = 100 s in a 300 s record, and parameters correlated with them), the
/// information of one record varies by O(1) from record to record and
/// $E[\mathcal I^{-1}] > E[\mathcal I]^{-1}$ (Jensen). This function estimates the
/// left side by drawing `records` test signals (seeds `seed0 ..`) and evaluating each
/// record's Gauss–Newton information at the true parameters — no identification, one pass
/// of the sensitivity filters per record.
///
/// # Result
/// `sigma`: the root mean square of the records' $\sqrt{[\mathcal I(u)^{-1}]_{pp}}$;
/// `mean_information`: the mean of $\mathcal I(u)$ (equals [`predict_record`]'s
/// information to sampling error — checked in `analyses/tests/mle.rs`).
pub fn information_spread(
    model: &ModalModel,
    design: &Design,
    records: usize,
    seed0: u64,
) -> Result<InformationSpread, MleError> {
    use super::criterion::{DataCriterion, Filter};
    use super::experiment::simulate;
    use rayon::prelude::*;
    design.validate()?;
    if design.r0 <= 0.0 {
        return Err(MleError::option(
            "r0",
            design.r0,
            "the prediction needs measurement noise R > 0",
        ));
    }
    if records < 2 {
        return Err(MleError::option("records", records as f64, "needs at least 2 records"));
    }
    let lay = Layout::new(model, None, None)?;
    let np = lay.n_params();
    let n = design.n_samples() as f64;
    let quiet = Design {
        r0: 0.0,
        w0: 0.0,
        quantization: 0.0,
        ..design.clone()
    };
    let per: Vec<(Vec<f64>, Mat<f64>)> = (0..records as u64)
        .into_par_iter()
        .map(|k| -> Result<(Vec<f64>, Mat<f64>), MleError> {
            let exp = simulate(
                model,
                &Design {
                    seed: seed0 + k,
                    ..quiet.clone()
                },
            )?;
            let c = DataCriterion::new(
                lay.clone(),
                &exp,
                vec![design.r0 / design.sample_time_s; lay.n_out],
                Filter::None,
            )?;
            let h = c.evaluate_full(&lay.start())?.ev.hessian.expect("requested") * n;
            let (cov, _) = spd_inverse(&h)?;
            Ok(((0..np).map(|p| cov[(p, p)]).collect(), h))
        })
        .collect::<Result<_, _>>()?;
    let m = records as f64;
    let sigma = (0..np)
        .map(|p| (per.iter().map(|x| x.0[p]).sum::<f64>() / m).sqrt())
        .collect();
    let mut mean = Mat::<f64>::zeros(np, np);
    for (_, h) in &per {
        mean += h * (1.0 / m);
    }
    Ok(InformationSpread {
        layout: lay,
        sigma,
        mean_information: mean,
        diagonals: per.iter().map(|(_, h)| (0..np).map(|p| h[(p, p)]).collect()).collect(),
        records,
    })
}

/// The result of [`information_spread`].
#[derive(Debug, Clone)]
pub struct InformationSpread {
    /// The parameters (the layout of `model` with every parameter free).
    pub layout: Layout,
    /// $\sqrt{E_u[[\mathcal I(u)^{-1}]_{pp}]}$.
    pub sigma: Vec<f64>,
    /// $E_u[\mathcal I(u)]$ over the drawn records.
    pub mean_information: Mat<f64>,
    /// Each record's diagonal of $\mathcal I(u)$ (records × parameters).
    pub diagonals: Vec<Vec<f64>>,
    /// Records drawn.
    pub records: usize,
}
