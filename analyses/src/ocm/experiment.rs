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

/// A dense matrix copied row-major, for the inner loop of [`one_run`].
struct Rows {
    a: Vec<f64>,
    cols: usize,
}

impl Rows {
    fn of(m: &Mat<f64>) -> Self {
        Rows {
            a: (0..m.nrows())
                .flat_map(|i| (0..m.ncols()).map(move |j| m[(i, j)]))
                .collect(),
            cols: m.ncols(),
        }
    }

    #[inline(always)]
    fn row(&self, i: usize) -> &[f64] {
        &self.a[i * self.cols..(i + 1) * self.cols]
    }
}

/// $\sum_j r_j x_j$ in index order (the order of the sums this module always used, so the
/// experiment's numbers do not depend on how the loop is written).
#[inline(always)]
fn dot(r: &[f64], x: &[f64]) -> f64 {
    r.iter().zip(x).map(|(a, b)| a * b).sum::<f64>()
}

/// The matrices [`one_run`] multiplies by at every step, row-major.
struct StepMatrices {
    e_tau: Rows,
    lambda: Rows,
    pred_last: Rows,
    gam: Rows,
    phi: Rows,
    c_obs: Rows,
    c_err: Rows,
    c_cmd: Rows,
    b_e: Rows,
    k_f: Rows,
    phi_f: Rows,
    gam_f: Rows,
    noise: Rows,
}

impl StepMatrices {
    fn new(task: &Task, sol: &Solution, disc: &Disc) -> Self {
        StepMatrices {
            e_tau: Rows::of(&disc.e_tau),
            lambda: Rows::of(&sol.lambda),
            pred_last: Rows::of(&disc.pred_last),
            gam: Rows::of(&disc.gam),
            phi: Rows::of(&disc.phi),
            c_obs: Rows::of(&task.c_obs),
            c_err: Rows::of(&task.c_err),
            c_cmd: Rows::of(&task.c_cmd),
            b_e: Rows::of(&sol.b_e),
            k_f: Rows::of(&sol.k_f),
            phi_f: Rows::of(&disc.phi_f),
            gam_f: Rows::of(&disc.gam_f),
            noise: Rows::of(&disc.noise),
        }
    }
}

/// Normal deviates one step of [`one_run`] draws: `n + n_y` rounded up to whole pairs.
fn pairs_per_step(task: &Task) -> usize {
    (task.n() + task.n_y()).div_ceil(2)
}

/// Words of the ChaCha stream one [`one_run`] consumes: two `f64` per normal pair, two
/// 32-bit words per `f64`.
fn words_per_run(task: &Task, st: &Settings) -> u128 {
    let steps = (st.warmup_s / st.dt_s).round() as u128 + (st.record_s / st.dt_s).round() as u128;
    steps * pairs_per_step(task) as u128 * 4
}

#[allow(clippy::too_many_arguments)]
fn one_run(
    task: &Task,
    sol: &Solution,
    st: &Settings,
    d: usize,
    mx: &StepMatrices,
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
    let mut next = vec![0.0; n];
    let mut p = vec![0.0; n];
    let mut pn = vec![0.0; n];
    let hist_len = d + 1;
    // Ring buffers of χ and u_c over the delay, slot k mod (d+1).
    let mut chi_hist = vec![0.0; n * hist_len];
    let mut uc_hist = vec![0.0; m * hist_len];
    let zeros_m = vec![0.0; m];
    let mut acc = vec![0.0; n * n];
    // Fourier sums at the input bins and their neighbours.
    let d_om = 2.0 * std::f64::consts::PI / st.record_s;
    let mut bins: Vec<f64> = Vec::new();
    for (w, rb) in omegas.iter().zip(remnant_bins(omegas, st.record_s)) {
        bins.push((w / d_om).round() * d_om);
        bins.extend(rb);
    }
    let nb = bins.len();
    // Fourier sums and their phasors as separate real and imaginary parts (the loop over
    // the bins then vectorises; the complex products are the same operations).
    let rot: Vec<c64> = bins.iter().map(|w| c64::new(0.0, -w * dt).exp()).collect();
    let (rot_re, rot_im): (Vec<f64>, Vec<f64>) = rot.iter().map(|z| (z.re, z.im)).unzip();
    let (mut ph_re, mut ph_im) = (vec![1.0; nb], vec![0.0; nb]);
    let (mut fu_re, mut fu_im) = (vec![0.0; nb], vec![0.0; nb]);
    let (mut fe_re, mut fe_im) = (vec![0.0; nb], vec![0.0; nb]);
    let (mut fc_re, mut fc_im) = (vec![0.0; nb], vec![0.0; nb]);
    let vy_sd: Vec<f64> = sol.v_y.iter().map(|v| (v / dt).sqrt()).collect();
    let mut z = vec![0.0; n];
    let mut zp = vec![0.0; n];
    let mut zp_next = vec![0.0; n];
    let mut xh = vec![0.0; n];
    let mut uc = vec![0.0; m];
    let mut w = vec![0.0; n];
    let mut y = vec![0.0; ny];
    let pairs = pairs_per_step(task);
    let mut normals = vec![0.0; 2 * pairs];
    // The sum of sines from unit phasors e^{j(ω_i t + φ_i)}, advanced by e^{jω_iΔt} each
    // step and set again from sin/cos every RESYNC steps (the rotation's rounding then
    // stays below 1e-13): two trigonometric calls per sine and step were most of a
    // sum-of-sines run.
    const RESYNC: usize = 256;
    let sines = match cmd {
        Command::Sines { omega, amp, phase } => Some((*omega, *amp, phase.as_slice())),
        Command::Random => None,
    };
    let k_sines = sines.map_or(0, |s| s.0.len());
    let step_rot: Vec<c64> = sines.map_or(Vec::new(), |(omega, _, _)| {
        omega.iter().map(|w| c64::new(0.0, w * dt).exp()).collect()
    });
    let mut phasor = vec![c64::new(1.0, 0.0); k_sines];
    // Each run needs one kind of statistic: the random-command run its second moment, the
    // sum-of-sines run its Fourier sums.
    let (want_moment, want_fourier) = (sines.is_none(), sines.is_some());
    for k in 0..(warm + rec) {
        let t = k as f64 * dt;
        if let Some((omega, amp, phase)) = sines {
            let (mut th, mut thd) = (0.0, 0.0);
            for i in 0..k_sines {
                if k % RESYNC == 0 {
                    let (s, c) = (omega[i] * t + phase[i]).sin_cos();
                    phasor[i] = c64::new(c, s);
                } else {
                    phasor[i] *= step_rot[i];
                }
                let (s, c) = (phasor[i].im, phasor[i].re);
                th += amp[i] * s;
                thd += amp[i] * omega[i] * c;
            }
            chi[0] = th;
            if nc > 1 {
                chi[1] = thd;
            }
        }
        let slot = k % hist_len;
        chi_hist[slot * n..(slot + 1) * n].copy_from_slice(&chi);
        // Predictor and commanded control.
        for i in 0..n {
            xh[i] = dot(mx.e_tau.row(i), &p) + zp[i];
        }
        for (c, u) in uc.iter_mut().enumerate() {
            *u = -dot(mx.lambda.row(c), &xh);
        }
        uc_hist[slot * m..(slot + 1) * m].copy_from_slice(&uc);
        let lag = (k >= d).then(|| (k - d) % hist_len);
        let uc_d: &[f64] = lag.map_or(&zeros_m, |s| &uc_hist[s * m..(s + 1) * m]);
        // Predictor sum z_k = Σ_{j=1}^{d} e^{A(j−1)Δt}Γu_{c,k−j}, advanced recursively:
        // z_{k+1} = Γu_{c,k} + Φ(z_k − e^{A(d−1)Δt}Γu_{c,k−d}).
        if d > 0 {
            for i in 0..n {
                w[i] = zp[i] - dot(mx.pred_last.row(i), uc_d);
            }
            for (i, zn) in zp_next.iter_mut().enumerate() {
                *zn = dot(mx.gam.row(i), &uc) + dot(mx.phi.row(i), &w);
            }
        }
        // Delayed observation.
        for pr in 0..pairs {
            let (a, b) = normal_pair(rng);
            normals[2 * pr] = a;
            normals[2 * pr + 1] = b;
        }
        for i in 0..ny {
            y[i] = match lag {
                Some(s) => dot(mx.c_obs.row(i), &chi_hist[s * n..(s + 1) * n]) + vy_sd[i] * normals[n + i],
                None => 0.0,
            };
        }
        // Record.
        if k >= warm && want_moment {
            for j in 0..n {
                for i in 0..n {
                    acc[i * n + j] += chi[i] * chi[j];
                }
            }
        }
        if k >= warm && want_fourier {
            let e = dot(mx.c_err.row(0), &chi);
            let u = chi[u0];
            let c = dot(mx.c_cmd.row(0), &chi);
            let (xu, xe, xc) = (u * dt, e * dt, c * dt);
            for b in 0..nb {
                let (pr, pi) = (ph_re[b], ph_im[b]);
                fu_re[b] += pr * xu;
                fu_im[b] += pi * xu;
                fe_re[b] += pr * xe;
                fe_im[b] += pi * xe;
                fc_re[b] += pr * xc;
                fc_im[b] += pi * xc;
                // (pr + i pi)(rr + i ri), as the complex product computes it.
                let (rr, ri) = (rot_re[b], rot_im[b]);
                ph_re[b] = pr * rr - pi * ri;
                ph_im[b] = pr * ri + pi * rr;
            }
        }
        // Filter: p ← Φ_f p + Γ_f (B u_c(k−d) + K_f y).
        for (i, zi) in z.iter_mut().enumerate() {
            *zi = dot(mx.b_e.row(i), uc_d) + dot(mx.k_f.row(i), &y);
        }
        for (i, x) in pn.iter_mut().enumerate() {
            let (rf, rg) = (mx.phi_f.row(i), mx.gam_f.row(i));
            *x = (0..n).map(|j| rf[j] * p[j] + rg[j] * z[j]).sum();
        }
        std::mem::swap(&mut p, &mut pn);
        std::mem::swap(&mut zp, &mut zp_next);
        // Truth.
        for (i, x) in next.iter_mut().enumerate() {
            *x = dot(mx.phi.row(i), &chi) + dot(mx.gam.row(i), &uc) + dot(mx.noise.row(i), &normals[..n]);
        }
        if matches!(cmd, Command::Sines { .. }) {
            next[..nc].fill(0.0);
        }
        std::mem::swap(&mut chi, &mut next);
    }
    let second_moment = Mat::from_fn(n, n, |i, j| acc[i * n + j]) * (1.0 / rec as f64);
    let zip = |re: &[f64], im: &[f64]| -> Vec<c64> { re.iter().zip(im).map(|(a, b)| c64::new(*a, *b)).collect() };
    let (f_u, f_e, f_c) = (zip(&fu_re, &fu_im), zip(&fe_re, &fe_im), zip(&fc_re, &fc_im));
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

/// Everything [`run`] reads, as bits: two calls with equal keys compute the same
/// experiment.
fn key(task: &Task, sol: &Solution, st: &Settings, omegas: &[f64]) -> Vec<u64> {
    let mut k: Vec<u64> = Vec::new();
    let mut mat = |m: &Mat<f64>| {
        k.push(m.nrows() as u64);
        k.push(m.ncols() as u64);
        for j in 0..m.ncols() {
            for i in 0..m.nrows() {
                k.push(m[(i, j)].to_bits());
            }
        }
    };
    for m in [
        &task.a_c,
        &task.d_c,
        &task.w_c,
        &task.a_p,
        &task.b_p,
        &task.c_obs,
        &task.c_cmd,
        &task.c_err,
        &sol.a_e,
        &sol.b_e,
        &sol.k_f,
        &sol.lambda,
    ] {
        mat(m);
    }
    k.extend(sol.v_y.iter().chain(&sol.v_m).map(|x| x.to_bits()));
    k.push(u64::MAX);
    k.extend([sol.tau_s, st.dt_s, st.record_s, st.warmup_s].map(f64::to_bits));
    k.extend([
        st.runs as u64,
        st.seed,
        matches!(sol.delay, super::model::DelayModel::Exact) as u64,
    ]);
    k.extend(omegas.iter().map(|w| w.to_bits()));
    k
}

type Shared = std::sync::Arc<std::sync::OnceLock<Result<Measured, OcmError>>>;

/// Experiments computed in this process, most recent last (at most [`MEMO_SIZE`]).
static MEMO: std::sync::Mutex<Vec<(Vec<u64>, Shared)>> = std::sync::Mutex::new(Vec::new());
const MEMO_SIZE: usize = 16;

/// Runs the experiment for the operator `sol` on `task` at input frequencies `omegas`.
///
/// The experiment is a deterministic function of its inputs, and several catalogue items
/// identify from the same one (OCM Tables 1 and 2, the describing-function figures, the
/// round trip and seed 1 of the Monte Carlo all use the printed frequency-match operator
/// with the default design): an experiment already computed in this process is returned
/// again instead of simulated twice.
pub fn run(task: &Task, sol: &Solution, st: &Settings, omegas: &[f64]) -> Result<Measured, OcmError> {
    let k = key(task, sol, st, omegas);
    let cell: Shared = {
        let mut memo = MEMO.lock().unwrap_or_else(|p| p.into_inner());
        match memo.iter().position(|(x, _)| *x == k) {
            Some(i) => {
                let e = memo.remove(i);
                let c = e.1.clone();
                memo.push(e);
                c
            }
            None => {
                if memo.len() >= MEMO_SIZE {
                    memo.remove(0);
                }
                let c = Shared::default();
                memo.push((k, c.clone()));
                c
            }
        }
    };
    cell.get_or_init(|| simulate(task, sol, st, omegas)).clone()
}

/// [`run`] without the memo.
fn simulate(task: &Task, sol: &Solution, st: &Settings, omegas: &[f64]) -> Result<Measured, OcmError> {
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
    let (mx_r, mx_s) = (
        StepMatrices::new(task, sol, &disc_r),
        StepMatrices::new(task, sol, &disc_s),
    );
    // One seeded stream for the whole experiment, consumed run by run: the random-command
    // run, the sum-of-sines phases, the sum-of-sines run. Every run consumes a fixed
    // number of words, so each pair of runs starts at a known position of the stream and
    // the pairs run in parallel with the numbers of a sequential run.
    let run_words = words_per_run(task, st);
    let pair_words = 2 * run_words + 2 * omegas.len() as u128;
    let pairs: Vec<(Mat<f64>, RunSpectra)> = {
        use rayon::prelude::*;
        (0..st.runs)
            .into_par_iter()
            .map(|r| {
                let mut rng = ChaCha8Rng::seed_from_u64(st.seed);
                rng.set_word_pos(r as u128 * pair_words);
                let cov = one_run(task, sol, st, d, &mx_r, &Command::Random, &mut rng, omegas);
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
                let sines = one_run(task, sol, st, d, &mx_s, &cmd, &mut rng, omegas);
                debug_assert_eq!(rng.get_word_pos(), (r as u128 + 1) * pair_words);
                (cov.second_moment, (sines.cross, sines.remnant))
            })
            .collect()
    };
    let (covs, dfs): (Vec<Mat<f64>>, Vec<RunSpectra>) = pairs.into_iter().unzip();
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ocm::model::{Conventions, Params, solve};

    fn operator() -> Params {
        Params {
            tau_s: 0.13,
            tau_n_s: vec![0.09],
            q: vec![2380.0, 377.0, 0.0, 0.0],
            obs_noise_db: vec![-11.0, -10.0, -7.0, -10.0],
            motor_noise_db: vec![-18.0],
        }
    }
    use crate::ocm::tasks::{Plant, input_frequencies, pursuit};

    fn short_settings() -> Settings {
        Settings {
            dt_s: 0.005,
            record_s: 10.0,
            warmup_s: 1.0,
            runs: 3,
            seed: 7,
        }
    }

    /// The runs in parallel equal the runs in sequence on one stream (bit for bit): each run
    /// consumes exactly [`words_per_run`] words.
    #[test]
    fn parallel_runs_equal_one_sequential_stream() {
        let task = pursuit(Plant::Integrator, 1.0);
        let sol = solve(&task, &operator(), &Conventions::default()).unwrap();
        let st = short_settings();
        let om = input_frequencies(st.record_s);
        let d = (sol.tau_s / st.dt_s).round() as usize;
        let ex = simulate(&task, &sol, &st, &om).unwrap();
        let (dr, ds) = (
            discretise(&task, &sol, st.dt_s, d, true).unwrap(),
            discretise(&task, &sol, st.dt_s, d, false).unwrap(),
        );
        let (mr, ms) = (StepMatrices::new(&task, &sol, &dr), StepMatrices::new(&task, &sol, &ds));
        let amp = sine_amplitudes(&task, &om);
        let mut rng = ChaCha8Rng::seed_from_u64(st.seed);
        let mut covs = Vec::new();
        for _ in 0..st.runs {
            let before = rng.get_word_pos();
            covs.push(one_run(&task, &sol, &st, d, &mr, &Command::Random, &mut rng, &om).second_moment);
            assert_eq!(rng.get_word_pos() - before, words_per_run(&task, &st));
            let phase: Vec<f64> = (0..om.len())
                .map(|_| {
                    use rand::RngExt;
                    rng.random::<f64>() * 2.0 * std::f64::consts::PI
                })
                .collect();
            let cmd = Command::Sines {
                omega: &om,
                amp: &amp,
                phase,
            };
            one_run(&task, &sol, &st, d, &ms, &cmd, &mut rng, &om);
        }
        let n = task.n();
        for i in 0..n {
            for j in 0..n {
                let v: Vec<f64> = covs.iter().map(|c| c[(i, j)]).collect();
                let (m, sd) = mean_sd(&v);
                assert_eq!(m.to_bits(), ex.cov.mean[i][j].to_bits(), "mean[{i}][{j}]");
                assert_eq!(sd.to_bits(), ex.cov.sigma[i][j].to_bits(), "sigma[{i}][{j}]");
            }
        }
    }

    /// The memo returns the experiment of equal inputs and computes a new one for any change.
    #[test]
    fn the_memo_keys_on_every_input() {
        let task = pursuit(Plant::Integrator, 1.0);
        let sol = solve(&task, &operator(), &Conventions::default()).unwrap();
        let st = short_settings();
        let om = input_frequencies(st.record_s);
        let a = run(&task, &sol, &st, &om).unwrap();
        let b = run(&task, &sol, &st, &om).unwrap();
        assert_eq!(a.cov.mean, b.cov.mean);
        let c = run(&task, &sol, &Settings { seed: 8, ..st }, &om).unwrap();
        assert_ne!(a.cov.mean, c.cov.mean);
        assert_ne!(
            key(&task, &sol, &st, &om),
            key(&task, &sol, &Settings { runs: 4, ..st }, &om)
        );
    }
}
