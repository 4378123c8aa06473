//! Monte-Carlo check of $I^*$: simulate the sampled truth (4-1) with white test signal,
//! process and measurement noise, run the identification model's steady-state Kalman filter
//! (4-7)′ and average the conditional negative log likelihood (4-6b)
//! $L_k = \tfrac12\log\det S + \tfrac12 r_k^TS^{-1}r_k$.
//!
//! The residuals of a mismatched model are correlated in time, so the standard error of the
//! mean is estimated by batch means (50 batches). Random numbers come from a seeded
//! ChaCha8 generator (Box–Muller normals): the same seed gives the same data.

use super::discrete::DiscreteModal;
use super::{KalmanSetup, LikelihoodError};
use crate::linalg::riccati::Condition;
use crate::lti::lqg::kalman_steady;
use crate::model::ModalModel;
use crate::random::normal_pair;
use faer::Mat;
use faer::linalg::solvers::Solve;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// Sample mean of $L_k$ over `n` samples after `burn_in`, and its standard error.
pub fn mean_nll(
    truth: &ModalModel,
    model: &ModalModel,
    setup: &KalmanSetup,
    n: usize,
    burn_in: usize,
    seed: u64,
) -> Result<(f64, f64), LikelihoodError> {
    setup.validate()?;
    let t = setup.sample_time_s;
    let dt = DiscreteModal::new(truth, t, setup.discretization)?;
    let dm = DiscreteModal::new(model, t, setup.discretization)?;
    let (at, bt, ct) = (dt.a(), dt.b(), dt.c());
    let (a, b, c) = (dm.a(), dm.b(), dm.c());
    let (ni, no) = (dt.n_in, dt.n_out);
    let (ud, wd, rd) = (setup.u0 / t, setup.w0_truth / t, setup.r0 / t);
    let rdm = Mat::<f64>::identity(no, no) * rd;
    let (l, s) = if setup.w0_filter > 0.0 {
        let wdf = Mat::<f64>::identity(ni, ni) * (setup.w0_filter / t);
        let kf = kalman_steady(&a, &b, &c, &wdf, &rdm, Condition::Skip)?;
        (kf.predictor_gain, kf.s)
    } else {
        (Mat::zeros(dm.n_states(), no), rdm)
    };
    let llt = s.llt(faer::Side::Lower).map_err(|_| {
        LikelihoodError::Linalg(crate::linalg::LinalgError::Singular {
            what: "residual covariance S",
            detail: String::new(),
        })
    })?;
    let log_det: f64 = (0..no).map(|i| 2.0 * llt.L()[(i, i)].ln()).sum();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut normal = move || normal_pair(&mut rng).0;
    let (nt, nm) = (dt.n_states(), dm.n_states());
    let mut xt = vec![0.0; nt];
    let mut xh = vec![0.0; nm];
    let mut u = vec![0.0; ni];
    let mut w = vec![0.0; ni];
    let mut y = vec![0.0; no];
    let mut r = Mat::<f64>::zeros(no, 1);
    let batches = 50;
    let per = n / batches;
    let mut batch_means = Vec::with_capacity(batches);
    let mut acc = 0.0;
    let mut count = 0;
    let total = burn_in + per * batches;
    let mut xt2 = vec![0.0; nt];
    let mut xh2 = vec![0.0; nm];
    for k in 0..total {
        for j in 0..ni {
            u[j] = normal() * ud.sqrt();
            w[j] = normal() * wd.sqrt();
        }
        for i in 0..no {
            let mut v = normal() * rd.sqrt();
            for j in 0..nt {
                v += ct[(i, j)] * xt[j];
            }
            y[i] = v;
        }
        for i in 0..no {
            let mut yh = 0.0;
            for j in 0..nm {
                yh += c[(i, j)] * xh[j];
            }
            r[(i, 0)] = y[i] - yh;
        }
        if k >= burn_in {
            let z = llt.solve(&r);
            let q: f64 = (0..no).map(|i| r[(i, 0)] * z[(i, 0)]).sum();
            acc += 0.5 * log_det + 0.5 * q;
            count += 1;
            if count == per {
                batch_means.push(acc / per as f64);
                acc = 0.0;
                count = 0;
            }
        }
        for i in 0..nt {
            let mut v = 0.0;
            for j in 0..nt {
                v += at[(i, j)] * xt[j];
            }
            for j in 0..ni {
                v += bt[(i, j)] * (u[j] + w[j]);
            }
            xt2[i] = v;
        }
        for i in 0..nm {
            let mut v = 0.0;
            for j in 0..nm {
                v += a[(i, j)] * xh[j];
            }
            for j in 0..ni {
                v += b[(i, j)] * u[j];
            }
            for j in 0..no {
                v += l[(i, j)] * r[(j, 0)];
            }
            xh2[i] = v;
        }
        std::mem::swap(&mut xt, &mut xt2);
        std::mem::swap(&mut xh, &mut xh2);
    }
    let bm = batch_means.len() as f64;
    let mean = batch_means.iter().sum::<f64>() / bm;
    let var = batch_means.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (bm - 1.0);
    Ok((mean, (var / bm).sqrt()))
}
