//! The identification experiment: a truth model driven by a test signal, with actuator
//! error, process noise, measurement noise, sampling and quantisation — the
//! "identification simulation" of ACOSS-16's first recommendation.
//!
//! # Model
//! Each truth mode is sampled exactly (zero-order hold of the commanded input, (4-5) with
//! the exact exponential):
//! $$q_{i,k+1} = A_iq_{i,k} + B_i\,b_i^T(u_k + w_k),\qquad
//! y_k = \sum_i c_i\,h_i(q_{i,k}, b_i^T(u_k + w_k)) + v_k,$$
//! $h_i$ the position $q_i$, the rate $\dot q_i$ or the acceleration
//! $-\omega_i^2q_i - 2\zeta_i\omega_i\dot q_i + b_i^T(u_k + w_k)$ at the sample instant.
//! The structure is at rest at $t = 0$ (so is the identification model: a noise-free
//! record is matched exactly).
//!
//! # Signals (Section 3, Table 3-2)
//! * Test Signal 1: white at the torque level, $E[u_ku_k^T] = (U/T)I$ — the sampled form
//!   of band-limited white noise of intensity $U$ up to the Nyquist frequency.
//! * Test Signal 2: its time derivative (the shaping filter $(1 - z^{-1})/T$ of white
//!   noise of intensity $U_2$): the PSD grows as $U_2\omega^2$ (3-31b).
//! * Process noise $w$ (actuator error) at the actuators, shaped like the test signal
//!   with intensity $W$ (the report's $W = (0.1)^2U$: 10 % rms actuator error).
//! * Measurement noise $v$: white, $E[v_kv_k^T] = (R/T)I$, $R$ at the sensor's level
//!   ($R_1$ position, $R_2$ rate, $R_3$ acceleration).
//! * Quantisation: each output sample rounded to a multiple of the step.
//!
//! The record holds the *commanded* test signal $u$ (what the identifier knows) and the
//! measured outputs $y$. Random numbers come from one seeded ChaCha8 stream.

use super::MleError;
use crate::lti::discretize::mode_zoh;
use crate::model::{ModalModel, OutputKind};
use crate::random::normal_pair;
use crate::section3::{Intensities, TestSignal};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

/// Largest number of samples of one experiment (the record is held in memory).
pub const MAX_SAMPLES: usize = 20_000_000;

/// The design of an identification experiment.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Design {
    /// Test signal at the actuators.
    pub test_signal: TestSignal,
    /// What the sensors measure.
    pub output: OutputKind,
    /// Sample interval $T$ (s).
    pub sample_time_s: f64,
    /// Record length (s); $N = $ round(duration / T) samples.
    pub duration_s: f64,
    /// Test-signal intensity $U$ (at the test signal's level).
    pub u0: f64,
    /// Process-noise (actuator-error) intensity $W$, shaped like the test signal.
    pub w0: f64,
    /// Measurement-noise intensity $R$ (at the sensor's level).
    pub r0: f64,
    /// Quantisation step of the outputs (0: none).
    pub quantization: f64,
    /// Seed of the random stream.
    pub seed: u64,
}

impl Design {
    /// The report's experiment: Table 3-2 intensities for the test signal and sensor,
    /// $W = 0.01\,U$ (10 % actuator error), 200 Hz, 300 s, no quantisation, seed 1.
    pub fn report(test_signal: TestSignal, output: OutputKind) -> Self {
        let int = Intensities::table_3_2();
        let u0 = int.u(test_signal);
        Design {
            test_signal,
            output,
            sample_time_s: 1.0 / 200.0,
            duration_s: 300.0,
            u0,
            w0: 0.01 * u0,
            r0: int.r(output),
            quantization: 0.0,
            seed: 1,
        }
    }

    /// Number of samples.
    pub fn n_samples(&self) -> usize {
        (self.duration_s / self.sample_time_s).round() as usize
    }

    /// Checks every number.
    pub fn validate(&self) -> Result<(), MleError> {
        let check = |field: &'static str, v: f64, zero_ok: bool| {
            if v.is_finite() && (v > 0.0 || (zero_ok && v == 0.0)) {
                Ok(())
            } else {
                Err(MleError::option(
                    field,
                    v,
                    if zero_ok {
                        "must be finite and ≥ 0"
                    } else {
                        "must be finite and > 0"
                    },
                ))
            }
        };
        check("sample_time_s", self.sample_time_s, false)?;
        check("duration_s", self.duration_s, false)?;
        check("u0", self.u0, false)?;
        check("w0", self.w0, true)?;
        check("r0", self.r0, true)?;
        check("quantization", self.quantization, true)?;
        let n = self.duration_s / self.sample_time_s;
        if !(2.0..=MAX_SAMPLES as f64).contains(&n.round()) {
            return Err(MleError::option(
                "duration_s",
                self.duration_s,
                &format!(
                    "gives {} samples at T = {} s; an experiment has 2 to {MAX_SAMPLES}",
                    n.round(),
                    self.sample_time_s
                ),
            ));
        }
        Ok(())
    }
}

/// A sampled experiment: commanded inputs and measured outputs, row-major.
#[derive(Debug, Clone, PartialEq)]
pub struct Experiment {
    /// Sample interval (s).
    pub sample_time_s: f64,
    /// Inputs.
    pub n_in: usize,
    /// Outputs.
    pub n_out: usize,
    /// $u_k$: `u[k * n_in + l]`.
    pub u: Vec<f64>,
    /// $y_k$: `y[k * n_out + j]`.
    pub y: Vec<f64>,
    /// What the outputs measure.
    pub output: OutputKind,
}

impl Experiment {
    /// Number of samples.
    pub fn n_samples(&self) -> usize {
        self.u.len() / self.n_in.max(1)
    }
}

/// Normal deviates from one seeded stream, both halves of each Box–Muller pair used.
pub struct Normals {
    rng: ChaCha8Rng,
    spare: Option<f64>,
}

impl Normals {
    /// A stream seeded with `seed`.
    pub fn new(seed: u64) -> Self {
        Normals {
            rng: ChaCha8Rng::seed_from_u64(seed),
            spare: None,
        }
    }
    /// The next standard normal deviate.
    pub fn draw(&mut self) -> f64 {
        if let Some(x) = self.spare.take() {
            return x;
        }
        let (a, b) = normal_pair(&mut self.rng);
        self.spare = Some(b);
        a
    }
}

/// The value $h_i$ a sensor of `kind` reads from mode state $q$ with modal force $d$.
pub fn sensed(kind: OutputKind, a0: f64, a1: f64, q: [f64; 2], d: f64) -> f64 {
    match kind {
        OutputKind::Position => q[0],
        OutputKind::Rate => q[1],
        OutputKind::Acceleration => -a0 * q[0] - a1 * q[1] + d,
    }
}

/// Runs the experiment on `truth` (its output kind is replaced by the design's).
pub fn simulate(truth: &ModalModel, design: &Design) -> Result<Experiment, MleError> {
    design.validate()?;
    for m in &truth.modes {
        if !(m.omega_rad_per_s >= 0.0 && m.zeta >= 0.0) {
            return Err(MleError::InvalidModel(format!(
                "mode {}: ω = {} rad/s, ζ = {}: a truth mode needs ω ≥ 0 and ζ ≥ 0",
                m.id, m.omega_rad_per_s, m.zeta
            )));
        }
    }
    let t = design.sample_time_s;
    let n = design.n_samples();
    let (ni, no) = (truth.n_inputs(), truth.n_outputs());
    let modes: Vec<_> = truth
        .modes
        .iter()
        .map(|m| {
            let (a, b) = mode_zoh(m.omega_rad_per_s, m.zeta, t)
                .map_err(|e| MleError::InvalidModel(format!("mode {}: {e}", m.id)))?;
            let c = if truth.ilas { m.b.clone() } else { m.c.clone() };
            Ok((a, b, m.b.clone(), c, m.omega_rad_per_s.powi(2), m.two_zeta_omega()))
        })
        .collect::<Result<Vec<_>, MleError>>()?;
    let mut rng = Normals::new(design.seed);
    let (su, sw, sr) = ((design.u0 / t).sqrt(), (design.w0 / t).sqrt(), (design.r0 / t).sqrt());
    let ts2 = design.test_signal == TestSignal::Ts2;
    let mut prev_v = vec![0.0; ni];
    let mut prev_e = vec![0.0; ni];
    let mut q = vec![[0.0f64; 2]; modes.len()];
    let mut u = Vec::with_capacity(n * ni);
    let mut y = Vec::with_capacity(n * no);
    let mut act = vec![0.0; ni];
    for _ in 0..n {
        for l in 0..ni {
            let (v, e) = (su * rng.draw(), sw * rng.draw());
            let (uk, wk) = if ts2 {
                let r = ((v - prev_v[l]) / t, (e - prev_e[l]) / t);
                prev_v[l] = v;
                prev_e[l] = e;
                r
            } else {
                (v, e)
            };
            u.push(uk);
            act[l] = uk + wk;
        }
        let mut yk = vec![0.0; no];
        for (i, (a, b, bi, ci, a0, a1)) in modes.iter().enumerate() {
            let d: f64 = bi.iter().zip(&act).map(|(x, z)| x * z).sum();
            let h = sensed(design.output, *a0, *a1, q[i], d);
            for (j, c) in ci.iter().enumerate() {
                yk[j] += c * h;
            }
            let qi = q[i];
            q[i] = [
                a[0][0] * qi[0] + a[0][1] * qi[1] + b[0] * d,
                a[1][0] * qi[0] + a[1][1] * qi[1] + b[1] * d,
            ];
        }
        for v in yk.iter_mut() {
            *v += sr * rng.draw();
            if design.quantization > 0.0 {
                *v = (*v / design.quantization).round() * design.quantization;
            }
        }
        y.extend_from_slice(&yk);
    }
    if y.iter().any(|v| !v.is_finite()) {
        return Err(MleError::InvalidModel(
            "the simulated outputs overflow (a rigid-body or undamped mode driven for this long grows beyond the floating-point range)".into(),
        ));
    }
    Ok(Experiment {
        sample_time_s: t,
        n_in: ni,
        n_out: no,
        u,
        y,
        output: design.output,
    })
}
