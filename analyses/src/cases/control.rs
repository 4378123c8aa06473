//! # LQG from the identified model and the time-to-damp test
//!
//! **Purpose.** Seed `002`, "CONTROL DESIGN PROCESS" and "CLOSED-LOOP PERFORMANCE": a
//! linear-quadratic-Gaussian compensator designed from the identified model only (8 modes;
//! 2 jets and 5 torque wheels; 24 targets on 2 heads, 5 rate gyros, 3 accelerometers),
//! regulator weights "the identity matrix divided by the frequency squared" on the modal
//! displacements and the identity on the controls, a steady-state minimum-variance
//! estimator; then the paper's test: the tip thruster at the first resonance for 60 s,
//! free decay with the loop open or closed, tip displacement compared.
//!
//! **Design** (discrete, at the simulator's 40 Hz): the identified modes in the modal
//! coordinates of [`super::sid`] (mass-normalised by collocated pairs), exact ZOH; DLQR with
//! $Q = \rho\,\mathrm{diag}(1/\omega_i^2, 0)$ per mode and $R = I$; DARE Kalman filter with
//! process noise $W_d = w I$ through the actuators and $R_d = \mathrm{diag}(\sigma_s^2 +
//! \text{lsb}_s^2/12)$. The loop uses the predicted estimate,
//! $u_k = -K_c\hat x_{k|k-1}$, clipped at the actuator limits; accelerometer feed-through
//! $Du_k$ is removed from the innovation.
//!
//! **Time to damp.** The envelope of the noise-free tip displacement (peaks of $|y|$) after
//! the forcing; the time to fall below `threshold_fraction` of its value at the end of the
//! forcing, and the equivalent damping ratio $\zeta_{eq} = -\text{slope}(\ln\text{envelope})/\omega_1$.

use super::CasesError;
use super::sim::{CasesPlant, SensorModel};
use crate::linalg::riccati::Condition;
use crate::lti::lqg::{dlqr, kalman_steady};
use faer::Mat;

/// Design and test settings.
#[derive(Debug, Clone, PartialEq)]
pub struct LqgSettings {
    /// Regulator weight scale $\rho$ on $\mathrm{diag}(1/\omega_i^2)$.
    pub rho: f64,
    /// Process-noise intensity $w$ of the estimator design.
    pub process_noise: f64,
    /// Excitation actuator index (paper: tip thruster).
    pub excite_actuator: usize,
    /// Excitation frequency (Hz; paper: first resonance).
    pub excite_freq_hz: f64,
    /// Forcing time (s; paper: 60).
    pub forcing_s: f64,
    /// Total simulated time (s).
    pub total_s: f64,
    /// Output channel measured for time-to-damp (tip displacement).
    pub tip_sensor: usize,
    /// Time-to-damp threshold as a fraction of the envelope at the end of the forcing.
    pub threshold_fraction: f64,
    /// Noise seed of the closed-loop run.
    pub seed: u64,
}

/// The compensator.
#[derive(Debug, Clone)]
pub struct LqgCompensator {
    /// Discrete model $A$ (16 × 16 for 8 modes).
    pub a: Mat<f64>,
    /// $B$.
    pub b: Mat<f64>,
    /// $C$.
    pub c: Mat<f64>,
    /// Feed-through $D$.
    pub d: Mat<f64>,
    /// Regulator gain $K_c$.
    pub kc: Mat<f64>,
    /// Filter gain $K_f$ (measurement update).
    pub kf: Mat<f64>,
    /// Regulator Riccati relative residual.
    pub regulator_residual: f64,
    /// Filter Riccati relative residual.
    pub filter_residual: f64,
    /// Damping ratios of the regulator poles $A - BK_c$ (per identified mode, from the
    /// discrete eigenvalues).
    pub regulator_zeta: Vec<f64>,
    /// Spectral radius of the estimator error dynamics.
    pub estimator_radius: f64,
}

/// Designs the LQG compensator on the identified plant.
pub fn design(identified: &CasesPlant, sm: &SensorModel, s: &LqgSettings) -> Result<LqgCompensator, CasesError> {
    if !(s.rho.is_finite() && s.rho > 0.0) {
        return Err(CasesError::InvalidParameter {
            field: "lqr-weight".into(),
            value: s.rho.to_string(),
            reason: "must be finite and > 0".into(),
        });
    }
    if !(s.process_noise.is_finite() && s.process_noise > 0.0) {
        return Err(CasesError::InvalidParameter {
            field: "process-noise".into(),
            value: s.process_noise.to_string(),
            reason: "must be finite and > 0".into(),
        });
    }
    let disc = identified.discrete()?;
    let n = disc.n_states();
    let m = disc.n_inputs;
    let p = disc.cx.nrows();
    let (a, b) = disc.dense_ab();
    let c = disc.cx.clone();
    let d = disc.d.clone();
    let q = Mat::from_fn(n, n, |i, j| {
        if i == j && i % 2 == 0 {
            let w = identified.omega_rad_per_s[i / 2];
            s.rho / (w * w)
        } else {
            0.0
        }
    });
    let r = Mat::<f64>::identity(m, m);
    let reg = dlqr(&a, &b, &q, &r, None, Condition::Skip)?;
    let wd = Mat::from_fn(m, m, |i, j| if i == j { s.process_noise } else { 0.0 });
    let rd = Mat::from_fn(p, p, |i, j| {
        if i == j {
            (sm.sigma[i].powi(2) + sm.lsb[i].powi(2) / 12.0).max(1e-300)
        } else {
            0.0
        }
    });
    let kal = kalman_steady(&a, &b, &c, &wd, &rd, Condition::Skip)?;
    let ev = crate::lti::zeros::poles(&reg.closed_loop)?;
    let mut regulator_zeta: Vec<f64> = ev
        .iter()
        .filter(|z| z.im > 0.0)
        .map(|z| super::era::eig_to_mode(*z, identified.dt_s).2)
        .collect();
    regulator_zeta.sort_by(f64::total_cmp);
    let est = crate::lti::zeros::poles(&kal.closed_loop)?;
    Ok(LqgCompensator {
        a,
        b,
        c,
        d,
        kc: reg.k,
        kf: kal.k,
        regulator_residual: reg.diagnostics.rel_residual,
        filter_residual: kal.diagnostics.rel_residual,
        regulator_zeta,
        estimator_radius: est.iter().map(|z| z.norm()).fold(0.0, f64::max),
    })
}

/// One run of the time-to-damp test.
#[derive(Debug, Clone)]
pub struct DampRun {
    /// Sample times (s), decimated for plotting.
    pub t_s: Vec<f64>,
    /// Noise-free tip displacement (m), decimated.
    pub tip_m: Vec<f64>,
    /// Envelope peaks (time, |y|).
    pub envelope: Vec<(f64, f64)>,
    /// Time from the end of the forcing until the envelope stays below the threshold (s);
    /// `None` if it does not within the run.
    pub time_to_damp_s: Option<f64>,
    /// Equivalent damping ratio from the envelope decay.
    pub zeta_equivalent: f64,
    /// Largest |command| / limit per actuator after the forcing.
    pub max_command_ratio: Vec<f64>,
    /// Fraction of the control samples with at least one actuator at its limit.
    pub saturated_fraction: f64,
    /// Commands (decimated) per actuator.
    pub u: Vec<Vec<f64>>,
}

/// Result of the test.
#[derive(Debug, Clone)]
pub struct DampTest {
    /// Open loop.
    pub open: DampRun,
    /// Closed loop.
    pub closed: DampRun,
    /// Envelope at the end of the forcing (m).
    pub envelope_at_release_m: f64,
    /// Threshold (m).
    pub threshold_m: f64,
}

/// Runs the time-to-damp test on the truth with and without the compensator.
pub fn time_to_damp(
    truth: &CasesPlant,
    sm: &SensorModel,
    comp: &LqgCompensator,
    s: &LqgSettings,
) -> Result<DampTest, CasesError> {
    let disc = truth.discrete()?;
    let dt = truth.dt_s;
    let n_force = (s.forcing_s / dt).round() as usize;
    let n_total = (s.total_s / dt).round() as usize;
    if n_total <= n_force + 10 {
        return Err(CasesError::InvalidParameter {
            field: "total time".into(),
            value: s.total_s.to_string(),
            reason: "must exceed the forcing time".into(),
        });
    }
    let limits: Vec<f64> = truth.actuators.iter().map(|a| a.limit).collect();
    let w_exc = 2.0 * std::f64::consts::PI * s.excite_freq_hz;
    let run = |closed: bool| -> DampRun {
        let p = disc.cx.nrows();
        let m = disc.n_inputs;
        let nc = comp.a.nrows();
        let mut x = vec![0.0; disc.n_states()];
        let mut xh = Mat::<f64>::zeros(nc, 1);
        let mut y = vec![0.0; p];
        let mut tip = Vec::with_capacity(n_total);
        let mut us: Vec<Vec<f64>> = vec![Vec::with_capacity(n_total); m];
        let mut max_ratio = vec![0.0f64; m];
        let mut sat = 0usize;
        let mut noise_buf = vec![0.0; p];
        for k in 0..n_total {
            let mut u = vec![0.0; m];
            if k < n_force {
                u[s.excite_actuator] = limits[s.excite_actuator] * (w_exc * k as f64 * dt).sin();
            } else if closed {
                let uc = &comp.kc * &xh;
                let mut any = false;
                for a in 0..m {
                    let v = -uc[(a, 0)];
                    max_ratio[a] = max_ratio[a].max(v.abs() / limits[a]);
                    if v.abs() >= limits[a] {
                        any = true;
                    }
                    u[a] = v.clamp(-limits[a], limits[a]);
                }
                if any {
                    sat += 1;
                }
            }
            disc.output(&x, &u, &mut y);
            tip.push(y[s.tip_sensor]);
            for a in 0..m {
                us[a].push(u[a]);
            }
            // Measurement with noise and quantisation; estimator update.
            noise_buf.copy_from_slice(&y);
            sm.measure(&mut noise_buf, s.seed.wrapping_mul(7_919).wrapping_add(k as u64));
            let uu = Mat::from_fn(m, 1, |i, _| u[i]);
            let innov = Mat::from_fn(p, 1, |i, _| noise_buf[i]) - &comp.c * &xh - &comp.d * &uu;
            let xf = &xh + &comp.kf * innov;
            xh = &comp.a * xf + &comp.b * &uu;
            disc.step(&mut x, &u);
        }
        let step = (n_total / 4000).max(1);
        let idx: Vec<usize> = (0..n_total).step_by(step).collect();
        // Envelope: local maxima of |y| after the forcing.
        let mut envelope = Vec::new();
        for k in n_force.max(1)..n_total - 1 {
            let (a, b, c) = (tip[k - 1].abs(), tip[k].abs(), tip[k + 1].abs());
            if b >= a && b > c {
                envelope.push((k as f64 * dt, b));
            }
        }
        DampRun {
            t_s: idx.iter().map(|&k| k as f64 * dt).collect(),
            tip_m: idx.iter().map(|&k| tip[k]).collect(),
            envelope,
            time_to_damp_s: None,
            zeta_equivalent: f64::NAN,
            max_command_ratio: max_ratio,
            saturated_fraction: sat as f64 / (n_total - n_force) as f64,
            u: us.iter().map(|v| idx.iter().map(|&k| v[k]).collect()).collect(),
        }
    };
    let mut open = run(false);
    let mut closed = run(true);
    let e0 = open.envelope.first().map(|e| e.1).unwrap_or(0.0);
    let threshold = s.threshold_fraction * e0;
    let t_release = n_force as f64 * dt;
    for r in [&mut open, &mut closed] {
        r.time_to_damp_s = r.envelope.iter().rposition(|e| e.1 > threshold).and_then(|i| {
            if i + 1 < r.envelope.len() {
                Some(r.envelope[i + 1].0 - t_release)
            } else {
                None
            }
        });
        // Least-squares slope of ln(envelope) over the envelope above the threshold / 10.
        let pts: Vec<(f64, f64)> = r
            .envelope
            .iter()
            .filter(|e| e.1 > 0.1 * threshold)
            .map(|e| (e.0, e.1.ln()))
            .collect();
        if pts.len() >= 3 {
            let n = pts.len() as f64;
            let (mt, my) = (
                pts.iter().map(|p| p.0).sum::<f64>() / n,
                pts.iter().map(|p| p.1).sum::<f64>() / n,
            );
            let sxy: f64 = pts.iter().map(|p| (p.0 - mt) * (p.1 - my)).sum();
            let sxx: f64 = pts.iter().map(|p| (p.0 - mt).powi(2)).sum();
            r.zeta_equivalent = -(sxy / sxx) / w_exc;
        }
    }
    Ok(DampTest {
        open,
        closed,
        envelope_at_release_m: e0,
        threshold_m: threshold,
    })
}
