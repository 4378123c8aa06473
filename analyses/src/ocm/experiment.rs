//! A seeded experiment to identify from: the operator of [`super::model`] simulated in the
//! loop, runs of `record_s` seconds repeated `runs` times, as in the paper's pursuit
//! experiment (100 s runs; seed 001, "Pursuit Tracking Analysis").
//!
//! # Method
//! * Truth: $\chi_{k+1} = \Phi\chi_k + \Gamma u_{c,k} + n_k$ with the exact discretisation
//!   ($\Phi = e^{A\Delta t}$, zero-order hold of $u_c$) and $n_k \sim N(0, Q_d)$, $Q_d$ by
//!   Van Loan from the command and motor-noise intensities.
//! * Operator: observations $y_k = \bar C\chi_{k-d} + v_k$, $v_k \sim N(0, V_y/\Delta t)$,
//!   $d = \tau/\Delta t$ (τ is rounded to the step, and the rounded value reported); the
//!   delayed filter $\dot p = Ap + Bu_c(t-\tau) + K_f(y - Cp)$ discretised with its inputs
//!   held over a step; the predictor
//!   $\hat\chi_k = e^{A\tau}p_k + \sum_{j=1}^{d}e^{A(j-1)\Delta t}\Gamma u_{c,k-j}$ (the sum
//!   advanced recursively, O(n²) per step);
//!   $u_{c,k} = -\Lambda\hat\chi_k$.
//! * Covariance runs: the command is the filtered white noise of the task; after a
//!   warm-up, $E\{\chi\chi^\mathsf{T}\}$ is the mean of $\chi\chi^\mathsf{T}$ over the record.
//! * Frequency runs: the command is a sum of ten sines at the input frequencies with
//!   amplitudes shaped like the command filter's spectrum (band power
//!   $\frac1\pi S(\omega_i)\Delta\omega_i$, scaled to $E\{\theta_c^2\} = 1$) and seeded
//!   random phases; $Y_{p,\mathrm{eff}}(\omega_i) = \Phi_{\theta_c\delta_p}/\Phi_{\theta_c\varepsilon}$
//!   with the cross-spectra summed over the runs (σ by the jackknife over runs), and the
//!   remnant from the two-sided periodogram $|U_p(\omega)|^2/T$ averaged over the four
//!   nearest bins without input (their frequencies are recorded, and the matching cost
//!   averages the model's remnant over the same bins).
//! * Over the runs: the mean, and σ of the mean (standard deviation over runs / √N), which
//!   is what the matching costs divide by.

use super::ident::{CovarianceData, FrequencyData};
use super::model::{OcmError, Solution, Task};
use crate::linalg::c64;
use crate::linalg::expm::expm;
use crate::lti::discretize::{van_loan, zoh};
use crate::random::normal_pair;
use faer::Mat;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

/// Experiment settings.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Settings {
    /// Simulation step (s).
    pub dt_s: f64,
    /// Length of each record (s).
    pub record_s: f64,
    /// Warm-up discarded before each record (s).
    pub warmup_s: f64,
    /// Number of runs.
    pub runs: usize,
    /// Seed.
    pub seed: u64,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            dt_s: 0.002,
            record_s: 100.0,
            warmup_s: 20.0,
            runs: 10,
            seed: 1,
        }
    }
}

/// What the experiment measured.
#[derive(Debug, Clone, Serialize)]
pub struct Measured {
    /// The settings.
    pub settings: Settings,
    /// The delay actually simulated (τ rounded to the step), s.
    pub tau_simulated_s: f64,
    /// Covariance: mean over runs and σ of the mean.
    pub cov: CovarianceData,
    /// Describing function and remnant: mean over runs and σ of the mean.
    pub freq: FrequencyData,
    /// Sum-of-sines amplitudes (deg).
    pub amplitudes: Vec<f64>,
}

fn chol_like(q: &Mat<f64>) -> Result<Mat<f64>, OcmError> {
    let n = q.nrows();
    let e = q
        .self_adjoint_eigen(faer::Side::Lower)
        .map_err(|_| OcmError::NoConvergence {
            what: "eigen-decomposition of the discrete noise covariance",
            iterations: 0,
            last_change: f64::NAN,
        })?;
    let u = e.U();
    let s = e.S();
    Ok(Mat::from_fn(n, n, |i, j| u[(i, j)] * s[j].max(0.0).sqrt()))
}

enum Command<'a> {
    Random,
    Sines {
        omega: &'a [f64],
        amp: &'a [f64],
        phase: Vec<f64>,
    },
}

/// Per run: the cross-spectra (Φ_cu, Φ_cε) at the input bins and the remnant estimates.
type RunSpectra = (Vec<(c64, c64)>, Vec<f64>);

struct Run {
    second_moment: Mat<f64>,
    cross: Vec<(c64, c64)>,
    remnant: Vec<f64>,
}

/// The remnant bins of each input frequency: the [`REMNANT_BINS`] nearest bins of a
/// `record_s` record that carry no input.
pub fn remnant_bins(omegas: &[f64], record_s: f64) -> Vec<Vec<f64>> {
    let d_om = 2.0 * std::f64::consts::PI / record_s;
    let inputs: Vec<i64> = omegas.iter().map(|w| (w / d_om).round() as i64).collect();
    inputs
        .iter()
        .map(|&k| {
            let mut out = Vec::new();
            let mut off = 1;
            while out.len() < REMNANT_BINS {
                for cand in [k - off, k + off] {
                    if out.len() < REMNANT_BINS && cand > 0 && !inputs.contains(&cand) {
                        out.push(cand as f64 * d_om);
                    }
                }
                off += 1;
            }
            out
        })
        .collect()
}

/// Number of bins next to each input frequency (the nearest that carry no input)
/// averaged for the remnant.
const REMNANT_BINS: usize = 4;

#[allow(clippy::too_many_arguments)]
fn one_run(
    task: &Task,
    sol: &Solution,
    st: &Settings,
    d: usize,
    disc: &Disc,
    cmd: &Command<'_>,
    rng: &mut ChaCha8Rng,
    omegas: &[f64],
) -> Run {
    let n = task.n();
    let ny = task.n_y();
    let m = task.m();
    let nc = task.n_c();
    let u0 = task.u0();
    let dt = st.dt_s;
    let warm = (st.warmup_s / dt).round() as usize;
    let rec = (st.record_s / dt).round() as usize;
    let mut chi = vec![0.0; n];
    let mut p = vec![0.0; n];
    let hist_len = d + 1;
    let mut chi_hist = vec![vec![0.0; n]; hist_len];
    let mut uc_hist = vec![vec![0.0; m]; hist_len];
    let mut acc = Mat::<f64>::zeros(n, n);
    // Fourier sums at the input bins and their neighbours.
    let d_om = 2.0 * std::f64::consts::PI / st.record_s;
    let mut bins: Vec<f64> = Vec::new();
    for (w, rb) in omegas.iter().zip(remnant_bins(omegas, st.record_s)) {
        bins.push((w / d_om).round() * d_om);
        bins.extend(rb);
    }
    let nb = bins.len();
    let mut f_u = vec![c64::new(0.0, 0.0); nb];
    let mut f_e = vec![c64::new(0.0, 0.0); nb];
    let mut f_c = vec![c64::new(0.0, 0.0); nb];
    let rot: Vec<c64> = bins.iter().map(|w| c64::new(0.0, -w * dt).exp()).collect();
    let mut ph = vec![c64::new(1.0, 0.0); nb];
    let vy_sd: Vec<f64> = sol.v_y.iter().map(|v| (v / dt).sqrt()).collect();
    let mut z = vec![0.0; n];
    let mut zp = vec![0.0; n];
    let mut zp_next = vec![0.0; n];
    let mut normals = Vec::with_capacity(n + ny);
    for k in 0..(warm + rec) {
        let t = k as f64 * dt;
        if let Command::Sines { omega, amp, phase } = cmd {
            let (mut th, mut thd) = (0.0, 0.0);
            for i in 0..omega.len() {
                let (s, c) = (omega[i] * t + phase[i]).sin_cos();
                th += amp[i] * s;
                thd += amp[i] * omega[i] * c;
            }
            chi[0] = th;
            if nc > 1 {
                chi[1] = thd;
            }
        }
        // History: slot k mod (d+1).
        let slot = k % hist_len;
        chi_hist[slot].copy_from_slice(&chi);
        // Predictor and commanded control.
        let mut xh = vec![0.0; n];
        for i in 0..n {
            xh[i] = (0..n).map(|j| disc.e_tau[(i, j)] * p[j]).sum::<f64>() + zp[i];
        }
        let uc: Vec<f64> = (0..m)
            .map(|c| -(0..n).map(|j| sol.lambda[(c, j)] * xh[j]).sum::<f64>())
            .collect();
        uc_hist[slot].copy_from_slice(&uc);
        // Predictor sum z_k = Σ_{j=1}^{d} e^{A(j−1)Δt}Γu_{c,k−j}, advanced recursively:
        // z_{k+1} = Γu_{c,k} + Φ(z_k − e^{A(d−1)Δt}Γu_{c,k−d}).
        if d > 0 {
            let old: Vec<f64> = if k >= d {
                uc_hist[(k - d) % hist_len].clone()
            } else {
                vec![0.0; m]
            };
            let w: Vec<f64> = (0..n)
                .map(|i| zp[i] - (0..m).map(|c| disc.pred_last[(i, c)] * old[c]).sum::<f64>())
                .collect();
            for (i, zn) in zp_next.iter_mut().enumerate() {
                *zn = (0..m).map(|c| disc.gam[(i, c)] * uc[c]).sum::<f64>()
                    + (0..n).map(|j| disc.phi[(i, j)] * w[j]).sum::<f64>();
            }
        }
        // Delayed observation.
        let delayed = if k >= d {
            &chi_hist[(k - d) % hist_len]
        } else {
            &chi_hist[slot]
        };
        normals.clear();
        while normals.len() < n + ny {
            let (a, b) = normal_pair(rng);
            normals.push(a);
            normals.push(b);
        }
        let y: Vec<f64> = (0..ny)
            .map(|i| {
                if k >= d {
                    (0..n).map(|j| task.c_obs[(i, j)] * delayed[j]).sum::<f64>() + vy_sd[i] * normals[n + i]
                } else {
                    0.0
                }
            })
            .collect();
        // Record.
        if k >= warm {
            for j in 0..n {
                for i in 0..n {
                    acc[(i, j)] += chi[i] * chi[j];
                }
            }
            let e: f64 = (0..n).map(|j| task.c_err[(0, j)] * chi[j]).sum();
            let u = chi[u0];
            let c: f64 = (0..n).map(|j| task.c_cmd[(0, j)] * chi[j]).sum();
            for b in 0..nb {
                f_u[b] += ph[b] * (u * dt);
                f_e[b] += ph[b] * (e * dt);
                f_c[b] += ph[b] * (c * dt);
                ph[b] *= rot[b];
            }
        }
        // Filter: p ← Φ_f p + Γ_f (B u_c(k−d) + K_f y).
        let uc_d = if k >= d {
            uc_hist[(k - d) % hist_len].clone()
        } else {
            vec![0.0; m]
        };
        for (i, zi) in z.iter_mut().enumerate() {
            *zi = (0..m).map(|c| sol.b_e[(i, c)] * uc_d[c]).sum::<f64>()
                + (0..ny).map(|c| sol.k_f[(i, c)] * y[c]).sum::<f64>();
        }
        let pn: Vec<f64> = (0..n)
            .map(|i| {
                (0..n)
                    .map(|j| disc.phi_f[(i, j)] * p[j] + disc.gam_f[(i, j)] * z[j])
                    .sum()
            })
            .collect();
        p = pn;
        std::mem::swap(&mut zp, &mut zp_next);
        // Truth.
        let mut next: Vec<f64> = (0..n)
            .map(|i| {
                (0..n).map(|j| disc.phi[(i, j)] * chi[j]).sum::<f64>()
                    + (0..m).map(|c| disc.gam[(i, c)] * uc[c]).sum::<f64>()
                    + (0..n).map(|j| disc.noise[(i, j)] * normals[j]).sum::<f64>()
            })
            .collect();
        if matches!(cmd, Command::Sines { .. }) {
            next[..nc].fill(0.0);
        }
        chi = next;
    }
    let second_moment = acc * (1.0 / rec as f64);
    let per = 1 + REMNANT_BINS;
    // Cross-spectra with the command at the input bins: Φ_cu, Φ_cε (×T).
    let cross = (0..omegas.len())
        .map(|i| (f_c[i * per].conj() * f_u[i * per], f_c[i * per].conj() * f_e[i * per]))
        .collect();
    let remnant = (0..omegas.len())
        .map(|i| (1..per).map(|b| f_u[i * per + b].norm_sqr() / st.record_s).sum::<f64>() / (per - 1) as f64)
        .collect();
    Run {
        second_moment,
        cross,
        remnant,
    }
}

struct Disc {
    phi: Mat<f64>,
    gam: Mat<f64>,
    noise: Mat<f64>,
    phi_f: Mat<f64>,
    gam_f: Mat<f64>,
    e_tau: Mat<f64>,
    pred_last: Mat<f64>,
}

fn discretise(task: &Task, sol: &Solution, dt: f64, d: usize, with_command_noise: bool) -> Result<Disc, OcmError> {
    let n = task.n();
    let m = task.m();
    let nc = task.n_c();
    let u0 = task.u0();
    let la = |what: &'static str| move |source| OcmError::Linalg { what, source };
    let (phi, gam) = zoh(&sol.a_e, &sol.b_e, dt).map_err(la("discretisation"))?;
    let wc = &task.d_c * &task.w_c * task.d_c.transpose();
    let gu = Mat::from_fn(m, m, |i, j| sol.b_e[(u0 + i, j)]);
    let vm = Mat::from_fn(m, m, |i, j| if i == j { sol.v_m[i] } else { 0.0 });
    let wm = &gu * &vm * gu.transpose();
    let w = Mat::from_fn(n, n, |i, j| {
        if i < nc && j < nc {
            if with_command_noise { wc[(i, j)] } else { 0.0 }
        } else if i >= u0 && j >= u0 {
            wm[(i - u0, j - u0)]
        } else {
            0.0
        }
    });
    let qd = van_loan(&sol.a_e, &w, dt).map_err(la("discrete noise covariance"))?;
    let noise = chol_like(&qd)?;
    let af = &sol.a_e - &sol.k_f * &task.c_obs;
    // The filter's inputs (B u_c + K_f y) held over a step: Γ_f = ∫₀^Δt e^{(A−K_fC)s} ds.
    let (phi_f, gam_f) = zoh(&af, &Mat::<f64>::identity(n, n), dt).map_err(la("discretisation of the filter"))?;
    let tau = d as f64 * dt;
    let e_tau = expm(&(&sol.a_e * tau)).map_err(la("e^{Aτ}"))?;
    // e^{A(d−1)Δt}Γ, the oldest term of the predictor sum.
    let pred_last = if d > 0 {
        let e = expm(&(&sol.a_e * ((d - 1) as f64 * dt))).map_err(la("e^{A(d-1)Δt}"))?;
        &e * &gam
    } else {
        Mat::<f64>::zeros(n, m)
    };
    Ok(Disc {
        phi,
        gam,
        noise,
        phi_f,
        gam_f,
        e_tau,
        pred_last,
    })
}

/// Sum-of-sines amplitudes for the input frequencies (see the module documentation).
pub fn sine_amplitudes(task: &Task, omegas: &[f64]) -> Vec<f64> {
    let k = omegas.len();
    let s = |w: f64| {
        // Two-sided spectrum of the first command output.
        let pc = {
            let nc = task.n_c();
            let a = Mat::from_fn(nc, nc, |i, j| {
                c64::new(-task.a_c[(i, j)], 0.0) + if i == j { c64::new(0.0, w) } else { c64::new(0.0, 0.0) }
            });
            let d = Mat::from_fn(nc, task.d_c.ncols(), |i, j| c64::new(task.d_c[(i, j)], 0.0));
            use faer::linalg::solvers::Solve;
            a.partial_piv_lu().solve(&d)
        };
        let mut tot = 0.0;
        for a in 0..task.d_c.ncols() {
            for b in 0..task.d_c.ncols() {
                let h = (0..task.n_c())
                    .map(|i| task.c_cmd[(0, i)] * pc[(i, a)])
                    .fold(c64::new(0.0, 0.0), |x, y| x + y);
                let g = (0..task.n_c())
                    .map(|i| task.c_cmd[(0, i)] * pc[(i, b)])
                    .fold(c64::new(0.0, 0.0), |x, y| x + y);
                tot += (h * g.conj()).re * task.w_c[(a, b)];
            }
        }
        tot
    };
    let edges: Vec<f64> = (0..=k)
        .map(|i| {
            if i == 0 {
                omegas[0] * (omegas[0] / omegas[1]).sqrt()
            } else if i == k {
                omegas[k - 1] * (omegas[k - 1] / omegas[k - 2]).sqrt()
            } else {
                (omegas[i - 1] * omegas[i]).sqrt()
            }
        })
        .collect();
    let power: Vec<f64> = (0..k)
        .map(|i| s(omegas[i]) * (edges[i + 1] - edges[i]) / std::f64::consts::PI)
        .collect();
    let total: f64 = power.iter().sum();
    power.iter().map(|p| (2.0 * p / total).sqrt()).collect()
}

fn mean_sd(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    let var = if v.len() > 1 {
        v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0)
    } else {
        0.0
    };
    (m, (var / n).sqrt())
}

/// Runs the experiment for the operator `sol` on `task` at input frequencies `omegas`.
pub fn run(task: &Task, sol: &Solution, st: &Settings, omegas: &[f64]) -> Result<Measured, OcmError> {
    if !(st.dt_s > 0.0 && st.dt_s <= 0.05 && st.record_s >= 10.0 && st.runs >= 2 && st.warmup_s >= 0.0) {
        return Err(OcmError::Domain {
            field: "experiment".into(),
            value: format!("{st:?}"),
            why: "needs 0 < dt ≤ 0.05 s, records ≥ 10 s, at least 2 runs".into(),
        });
    }
    if sol.delay != super::model::DelayModel::Exact {
        return Err(OcmError::Domain {
            field: "conventions.delay".into(),
            value: "pade1".into(),
            why: "the experiment simulates the operator with the exact delay; use the exact-delay formulation".into(),
        });
    }
    let d = (sol.tau_s / st.dt_s).round() as usize;
    let n = task.n();
    let disc_r = discretise(task, sol, st.dt_s, d, true)?;
    let disc_s = discretise(task, sol, st.dt_s, d, false)?;
    let amp = sine_amplitudes(task, omegas);
    let mut rng = ChaCha8Rng::seed_from_u64(st.seed);
    let mut covs = Vec::new();
    let mut dfs: Vec<RunSpectra> = Vec::new();
    for _ in 0..st.runs {
        let r = one_run(task, sol, st, d, &disc_r, &Command::Random, &mut rng, omegas);
        covs.push(r.second_moment);
        let phase: Vec<f64> = (0..omegas.len())
            .map(|_| {
                use rand::RngExt;
                rng.random::<f64>() * 2.0 * std::f64::consts::PI
            })
            .collect();
        let cmd = Command::Sines {
            omega: omegas,
            amp: &amp,
            phase,
        };
        let r = one_run(task, sol, st, d, &disc_s, &cmd, &mut rng, omegas);
        dfs.push((r.cross, r.remnant));
    }
    let mut mean = vec![vec![0.0; n]; n];
    let mut sigma = vec![vec![0.0; n]; n];
    for i in 0..n {
        for j in 0..n {
            let v: Vec<f64> = covs.iter().map(|c| c[(i, j)]).collect();
            (mean[i][j], sigma[i][j]) = mean_sd(&v);
        }
    }
    let k = omegas.len();
    let mut gain = Vec::new();
    let mut gain_sigma = Vec::new();
    let mut phase_deg = Vec::new();
    let mut phase_sigma = Vec::new();
    let mut remnant = Vec::new();
    let mut remnant_sigma = Vec::new();
    let remnant_omega = remnant_bins(omegas, st.record_s);
    for i in 0..k {
        // Y_eff = Σ_r Φ_cu / Σ_r Φ_cε over the runs (the remnant averages out of the
        // cross-spectra); σ of |Y| and arg Y by the jackknife over runs.
        let ratio = |skip: Option<usize>| {
            let (mut a, mut b) = (c64::new(0.0, 0.0), c64::new(0.0, 0.0));
            for (r, d) in dfs.iter().enumerate() {
                if Some(r) != skip {
                    a += d.0[i].0;
                    b += d.0[i].1;
                }
            }
            a / b
        };
        let y = ratio(None);
        let nr = dfs.len() as f64;
        let loo: Vec<c64> = (0..dfs.len()).map(|r| ratio(Some(r))).collect();
        let jk = |f: &dyn Fn(c64) -> f64| {
            let v: Vec<f64> = loo.iter().map(|z| f(*z)).collect();
            let m = v.iter().sum::<f64>() / nr;
            ((nr - 1.0) / nr * v.iter().map(|x| (x - m).powi(2)).sum::<f64>()).sqrt()
        };
        gain.push(y.norm());
        gain_sigma.push(jk(&|z| z.norm()));
        phase_deg.push(y.arg().to_degrees());
        phase_sigma.push(jk(&|z| {
            let d = (z / y).arg();
            d.to_degrees()
        }));
        let rm: Vec<f64> = dfs.iter().map(|r| r.1[i]).collect();
        let (a, b) = mean_sd(&rm);
        remnant.push(a);
        remnant_sigma.push(b);
    }
    Ok(Measured {
        settings: *st,
        tau_simulated_s: d as f64 * st.dt_s,
        cov: CovarianceData { mean, sigma },
        freq: FrequencyData {
            omega: omegas.to_vec(),
            gain,
            gain_sigma,
            phase_deg,
            phase_sigma,
            remnant,
            remnant_sigma,
            remnant_omega,
        },
        amplitudes: amp,
    })
}
