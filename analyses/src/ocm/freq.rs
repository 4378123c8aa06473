//! Frequency responses of the OCM loop: the operator's transfer matrix $H(s)$ of (3), the
//! identifiable transfer matrices $T_{uc}$, $T_{\varepsilon c}$ of (5)–(7), the effective
//! describing function $Y_{p,\mathrm{eff}} = T_{uc}/T_{\varepsilon c}$ and the remnant (8).
//!
//! # Equations
//! With the delayed filter and predictor of [`super::model`] ($A$, $B$ the estimator's
//! model, $K_f$ the filter gain, Λ the commanded-control gain):
//! $$M_u(s) = e^{A\tau}e^{-s\tau}(sI - A + K_fC)^{-1}B + (sI - A)^{-1}(I - e^{A\tau}e^{-s\tau})B,$$
//! $$H(s) = -[I + \Lambda M_u(s)]^{-1}\Lambda e^{A\tau}e^{-s\tau}(sI - A + K_fC)^{-1}K_f$$
//! maps the (undelayed) observations plus their noise to $u_c$; the neuromotor lag gives
//! $U_p = T_n^{-1}(s)[H(Y_p + N_y) + N_u]$, $T_n^{-1}(s) = (T_ns + I)^{-1}$ (3). Closing the
//! loop through the plant, $Y_p = \bar C_c Y_c + G_y(s)U_p$:
//! $U_p = F^{-1}T_n^{-1}[H\bar C_cY_c + HN_y + N_u]$, $F = I - T_n^{-1}HG_y$, which is (5)
//! with $T_{uy} = F^{-1}T_n^{-1}H$, $T_{uu} = F^{-1}T_n^{-1}$; (6) follows from the error
//! rows. The remnant of control $i$ is (8),
//! $\Phi_{rr}^i = \sum_j|T_{u_iy_j}|^2V_{y,j} + \sum_k|T_{u_iu_k}|^2V_{m,k}$ (two-sided).
//!
//! The same matrices give the response of every state of χ to the command noise and to
//! each noise, so $E\{\chi\chi^\mathsf{T}\} = \frac1{2\pi}\int(\dots)d\omega$ checks the
//! time-domain covariance (a test does this).

use super::model::{Solution, Task};
use crate::linalg::c64;
use faer::Mat;
use faer::linalg::solvers::Solve;

fn cplx(a: &Mat<f64>) -> Mat<c64> {
    Mat::from_fn(a.nrows(), a.ncols(), |i, j| c64::new(a[(i, j)], 0.0))
}

fn si_minus(a: &Mat<f64>, s: c64) -> Mat<c64> {
    let n = a.nrows();
    Mat::from_fn(n, n, |i, j| {
        let v = c64::new(-a[(i, j)], 0.0);
        if i == j { v + s } else { v }
    })
}

fn solve(a: &Mat<c64>, b: &Mat<c64>) -> Mat<c64> {
    a.partial_piv_lu().solve(b)
}

fn cols(a: &Mat<f64>, from: usize, to: usize) -> Mat<f64> {
    Mat::from_fn(a.nrows(), to - from, |i, j| a[(i, from + j)])
}

/// The loop's responses at one complex frequency $s$.
#[derive(Debug, Clone)]
pub struct LoopResponse {
    /// $H(s)$ ($m\times n_y$): observations (with their noise) to commanded control.
    pub h: Mat<c64>,
    /// χ per command noise $W$ ($n\times n_w$).
    pub chi_w: Mat<c64>,
    /// χ per observation noise ($n\times n_y$).
    pub chi_ny: Mat<c64>,
    /// χ per motor noise ($n\times m$).
    pub chi_nm: Mat<c64>,
    /// $T_{uy}$ ($m\times n_y$).
    pub t_uy: Mat<c64>,
    /// $T_{uu}$ ($m\times m$).
    pub t_uu: Mat<c64>,
}

/// The responses at $s$.
pub fn loop_response(task: &Task, sol: &Solution, s: c64) -> LoopResponse {
    let (nc, np, m, n) = (task.n_c(), task.n_p(), task.m(), task.n());
    let u0 = task.u0();
    let a = &sol.a_e;
    let ne = a.nrows();
    let delay = (-s * c64::new(sol.tau_s, 0.0)).exp();
    let ea = cplx(&sol.e_a_tau);
    let eb = cplx(&sol.b_e);
    let lam = cplx(&sol.lambda);
    let kf = cplx(&sol.k_f);
    let c = cplx(&sol.c_est);
    // (sI − A + K_f C)
    let filt = &si_minus(a, s) + &kf * &c;
    let f_b = solve(&filt, &eb);
    let f_k = solve(&filt, &kf);
    let ident = Mat::<c64>::identity(ne, ne);
    let ea_d = Mat::from_fn(ne, ne, |i, j| ea[(i, j)] * delay);
    let pred = solve(&si_minus(a, s), &(&(&ident - &ea_d) * &eb));
    let mu = &(&ea_d * &f_b) + &pred;
    let im = Mat::<c64>::identity(m, m);
    let lhs = &im + &lam * &mu;
    let rhs = -(&(&lam * &ea_d) * &f_k);
    // H maps the operator's observation (with its noise) to u_c; the signal reaches that
    // observation through the Padé all-pass P(s) when the delay is approximated (the
    // exact delay is inside H already).
    let h_noise = solve(&lhs, &rhs);
    let h = match sol.delay {
        super::model::DelayModel::Exact => h_noise.clone(),
        super::model::DelayModel::Pade1 => {
            let tau = sol_tau_pade(task, sol);
            let pz = (c64::new(1.0, 0.0) - s * (tau / 2.0)) / (c64::new(1.0, 0.0) + s * (tau / 2.0));
            Mat::from_fn(h_noise.nrows(), h_noise.ncols(), |i, j| h_noise[(i, j)] * pz)
        }
    };
    // Neuromotor lag (T_n s + I)^{-1}.
    let tn = cplx(&sol.t_n);
    let nn_mat = Mat::from_fn(m, m, |i, j| {
        tn[(i, j)] * s + if i == j { c64::new(1.0, 0.0) } else { c64::new(0.0, 0.0) }
    });
    let nn = solve(&nn_mat, &im);
    // Plant response to u_p: χ_x = (sI − A_p)^{-1} B_p U_p.
    let px = solve(&si_minus(&task.a_p, s), &cplx(&task.b_p));
    let cx = cplx(&cols(&task.c_obs, nc, nc + np));
    let cu = cplx(&cols(&task.c_obs, u0, n));
    let gy = &(&cx * &px) + &cu;
    let f = &im - &(&(&nn * &h) * &gy);
    let fnn = solve(&f, &nn);
    let t_uc_y = &fnn * &h;
    let t_uy = &fnn * &h_noise;
    let t_uu = fnn;
    // Command response.
    let pc = solve(&si_minus(&task.a_c, s), &cplx(&task.d_c));
    let cc = cplx(&cols(&task.c_obs, 0, nc));
    let u_w = &(&t_uc_y * &cc) * &pc;
    let stack = |chi_c: Option<&Mat<c64>>, u: &Mat<c64>| {
        let k = u.ncols();
        let xp = &px * u;
        Mat::from_fn(n, k, |i, j| {
            if i < nc {
                chi_c.map_or(c64::new(0.0, 0.0), |c| c[(i, j)])
            } else if i < u0 {
                xp[(i - nc, j)]
            } else {
                u[(i - u0, j)]
            }
        })
    };
    let chi_w = stack(Some(&pc), &u_w);
    let chi_ny = stack(None, &t_uy);
    let chi_nm = stack(None, &t_uu);
    LoopResponse {
        h,
        chi_w,
        chi_ny,
        chi_nm,
        t_uy,
        t_uu,
    }
}

/// τ of a Padé solution: the ξ rows of the estimator's model are −2/τ on the diagonal.
fn sol_tau_pade(task: &Task, sol: &Solution) -> f64 {
    let n = task.n();
    -2.0 / sol.a_e[(n, n)]
}

/// Describing function and remnant at one frequency (SISO tasks: one command, one
/// control; otherwise the first command and control).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DfPoint {
    /// ω (rad/s).
    pub omega: f64,
    /// $T_{uc}(j\omega)$.
    pub t_uc: c64,
    /// $T_{\varepsilon c}(j\omega)$.
    pub t_ec: c64,
    /// $Y_{p,\mathrm{eff}} = T_{uc}/T_{\varepsilon c}$.
    pub y_eff: c64,
    /// Remnant spectrum (8) of the first control, two-sided (control unit²/(rad/s)).
    pub remnant: f64,
}

impl DfPoint {
    /// |Y_eff| in dB.
    pub fn gain_db(&self) -> f64 {
        20.0 * self.y_eff.norm().log10()
    }
    /// arg Y_eff in degrees (principal value).
    pub fn phase_deg(&self) -> f64 {
        self.y_eff.arg().to_degrees()
    }
    /// |Y_eff|.
    pub fn gain(&self) -> f64 {
        self.y_eff.norm()
    }
}

/// $Y_{p,\mathrm{eff}}$ and the remnant at each ω (rad/s, > 0).
pub fn describing_function(task: &Task, sol: &Solution, omegas: &[f64]) -> Vec<DfPoint> {
    omegas
        .iter()
        .map(|&w| {
            let r = loop_response(task, sol, c64::new(0.0, w));
            let cmd = &cplx(&task.c_cmd) * &r.chi_w;
            let err = &cplx(&task.c_err) * &r.chi_w;
            let u = Mat::from_fn(1, r.chi_w.ncols(), |_, j| r.chi_w[(task.u0(), j)]);
            // Scalar ratios through the first command noise.
            let t_uc = u[(0, 0)] / cmd[(0, 0)];
            let t_ec = err[(0, 0)] / cmd[(0, 0)];
            let mut remnant = 0.0;
            for j in 0..task.n_y() {
                remnant += r.t_uy[(0, j)].norm_sqr() * sol.v_y[j];
            }
            for k in 0..task.m() {
                remnant += r.t_uu[(0, k)].norm_sqr() * sol.v_m[k];
            }
            DfPoint {
                omega: w,
                t_uc,
                t_ec,
                y_eff: t_uc / t_ec,
                remnant,
            }
        })
        .collect()
}

/// $E\{\chi\chi^\mathsf{T}\}$ from the spectra, $\frac1\pi\int_0^\infty \mathrm{Re}\,S(\omega)\,d\omega$,
/// by Gauss–Legendre on $\omega = \tan\theta$ in `panels` panels (a check of the
/// time-domain solution, not a production path).
pub fn covariance_from_spectra(task: &Task, sol: &Solution, panels: usize) -> Mat<f64> {
    let n = task.n();
    // 8-point Gauss–Legendre.
    const X: [f64; 8] = [
        -0.960_289_856_497_536_3,
        -0.796_666_477_413_626_7,
        -0.525_532_409_916_329,
        -0.183_434_642_495_649_8,
        0.183_434_642_495_649_8,
        0.525_532_409_916_329,
        0.796_666_477_413_626_7,
        0.960_289_856_497_536_3,
    ];
    const W: [f64; 8] = [
        0.101_228_536_290_376_26,
        0.222_381_034_453_374_48,
        0.313_706_645_877_887_3,
        0.362_683_783_378_362,
        0.362_683_783_378_362,
        0.313_706_645_877_887_3,
        0.222_381_034_453_374_48,
        0.101_228_536_290_376_26,
    ];
    let mut acc = Mat::<f64>::zeros(n, n);
    let half_pi = std::f64::consts::FRAC_PI_2;
    let h = half_pi / panels as f64;
    let wc = cplx(&task.w_c);
    let vy = Mat::from_fn(task.n_y(), task.n_y(), |i, j| {
        c64::new(if i == j { sol.v_y[i] } else { 0.0 }, 0.0)
    });
    let vm = Mat::from_fn(task.m(), task.m(), |i, j| {
        c64::new(if i == j { sol.v_m[i] } else { 0.0 }, 0.0)
    });
    for k in 0..panels {
        let a = k as f64 * h;
        for (x, w) in X.iter().zip(W) {
            let th = a + 0.5 * h * (x + 1.0);
            let om = th.tan();
            let jac = 1.0 / th.cos().powi(2);
            let r = loop_response(task, sol, c64::new(0.0, om));
            let s = &(&(&r.chi_w * &wc) * r.chi_w.adjoint())
                + &(&(&(&r.chi_ny * &vy) * r.chi_ny.adjoint()) + &(&(&r.chi_nm * &vm) * r.chi_nm.adjoint()));
            let f = 0.5 * h * w * jac / std::f64::consts::PI;
            for j in 0..n {
                for i in 0..n {
                    acc[(i, j)] += f * s[(i, j)].re;
                }
            }
        }
    }
    acc
}
