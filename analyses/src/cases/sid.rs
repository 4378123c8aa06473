//! # The sine-dwell identification campaign
//!
//! **Purpose.** The paper's system identification (seed `002`, "SYSTEM IDENTIFICATION
//! APPROACH"): excite each predicted resonance with each actuator (at its limit, within a deflection budget), let the
//! structure decay freely, identify frequency, damping and mode shape by ERA on the free
//! decays of all actuators for that mode, then the actuator influence coefficients from
//! the forced part — by least squares and by the b-coefficient envelope
//!
//! $$ y(t) = \frac{b\,[1 - e^{-\zeta\omega_n t}]}{\omega_n(2\zeta\omega_n)}, $$
//!
//! with the sign from the phase (output lags the input by 90° → positive) — and assemble
//! the identified model.
//!
//! **Method.** (1) Plan: dwell at the FE prediction $f_j$, at the actuator limit or at the
//! amplitude that keeps the predicted optical response within the deflection budget, for
//! $\min(\max(N_d/f_j, T_{d,\min}), T_{d,\max})$, decay for
//! $\min(\max(N_f/f_j, 1/(\zeta\omega_j)), T_{f,\max})$. (2) Ranges: every test is simulated
//! noise free and each sensor's range is `range_factor` × its peak over all tests (the
//! paper's procedure). (3) Measurements: seeded Gaussian noise, quantisation, clipping.
//! (4) ERA on the block-averaged free decays (about `samples_per_cycle` samples per period
//! of the target mode), outputs weighted by 1/range; of the modes within `search_band` of
//! the prediction whose modal singular value is at least 5 % of the largest there, the
//! nearest; then its pole and shape refined by weighted nonlinear least squares
//! ([`refine`], with the other significant ERA modes kept in the fit).
//! (5) Shapes at displacement level: $c_s = \phi_s/s^{k_s}$ with $k_s$ = 0 (optical), 1 (gyro),
//! 2 (accelerometer). (6) Least squares: $y_s(t) \approx c_s\,b\,\xi_s(t)$ with $\xi$ the
//! response of the identified mode (unit $b$) to the applied input, weights
//! $1/(\sigma_s^2 + \text{lsb}_s^2/12)$ over all sensors.
//! (7) Scale: each identified mode is mass-normalised through its best collocated
//! actuator–sensor pair (driving-point residue $c_s b_a = \phi^2 > 0$), so that the
//! identified $b$ compare directly with the FE's (the paper's BPER vs BID).

use super::CasesError;
use super::era::{EraOptions, EraResult, block_average, era, mac, realify, refine};
use super::sim::{CasesPlant, DiscreteModal, SensorKind, SensorModel};
use faer::Mat;
use rayon::prelude::*;

/// Campaign settings.
#[derive(Debug, Clone, PartialEq)]
pub struct SidOptions {
    /// Seed of the sensor noise.
    pub seed: u64,
    /// Add noise and quantisation (false: exact outputs).
    pub noisy: bool,
    /// Dwell length in cycles of the target mode.
    pub dwell_cycles: f64,
    /// Shortest dwell (s).
    pub min_dwell_s: f64,
    /// Longest dwell (s).
    pub max_dwell_s: f64,
    /// Free-decay length in cycles (at least one time constant $1/\zeta\omega$).
    pub decay_cycles: f64,
    /// Longest free decay (s).
    pub max_decay_s: f64,
    /// Samples per period of the target mode after block averaging.
    pub samples_per_cycle: f64,
    /// ERA block rows.
    pub block_rows: usize,
    /// Largest number of ERA block columns.
    pub max_block_cols: usize,
    /// ERA order.
    pub order: usize,
    /// Largest order of the stabilisation diagram.
    pub max_stab_order: usize,
    /// Relative band around the prediction where the identified mode is searched.
    pub search_band: f64,
    /// Deflection budget of the tests (m): largest predicted optical response allowed.
    /// Default 1/6 m: the paper's largest optical range (1 m, "OPTICAL - .04 TO 1 M") over
    /// its range factor 6.
    pub max_optical_response_m: f64,
    /// Refine the ERA pole and shape by nonlinear least squares ([`refine`]).
    pub refine: bool,
    /// Other ERA modes kept in the refinement.
    pub refine_other_modes: usize,
}

impl Default for SidOptions {
    fn default() -> Self {
        SidOptions {
            seed: 1,
            noisy: true,
            dwell_cycles: 10.0,
            min_dwell_s: 60.0,
            max_dwell_s: 600.0,
            decay_cycles: 60.0,
            max_decay_s: 1200.0,
            samples_per_cycle: 8.0,
            block_rows: 10,
            max_block_cols: 300,
            order: 20,
            max_stab_order: 40,
            search_band: 0.05,
            max_optical_response_m: 1.0 / 6.0,
            refine: true,
            refine_other_modes: 12,
        }
    }
}

/// One sine-dwell test.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DwellTest {
    /// Flexible-mode index (0-based among the flexible modes).
    pub mode: usize,
    /// Actuator index.
    pub actuator: usize,
    /// Excitation frequency (Hz) = FE prediction.
    pub freq_hz: f64,
    /// Dwell samples.
    pub n_dwell: usize,
    /// Total samples (dwell + decay).
    pub n_total: usize,
    /// Sine amplitude (N or N·m): the actuator limit, or less where the predicted optical
    /// response would exceed [`SidOptions::max_optical_response_m`].
    pub amplitude: f64,
}

/// Plans the tests: every flexible mode × every actuator, at the actuator limit unless the
/// simulated dwell (all modes) would move an optical channel more than the deflection
/// budget; then the amplitude is scaled down to it.
pub fn plan(plant: &CasesPlant, opts: &SidOptions) -> Result<Vec<DwellTest>, CasesError> {
    let disc = plant.discrete()?;
    let mut tests = Vec::new();
    let fs = 1.0 / plant.dt_s;
    for j in 0..plant.n_modes() - plant.n_rigid {
        let i = plant.n_rigid + j;
        let w = plant.omega_rad_per_s[i];
        let f = w / (2.0 * std::f64::consts::PI);
        let dwell = (opts.dwell_cycles / f).max(opts.min_dwell_s).min(opts.max_dwell_s);
        let decay = (opts.decay_cycles / f)
            .max(1.0 / (plant.zeta[i] * w))
            .min(opts.max_decay_s);
        let n_dwell = (dwell * fs).round() as usize;
        let n_total = n_dwell + (decay * fs).round() as usize;
        for a in 0..plant.actuators.len() {
            tests.push(DwellTest {
                mode: j,
                actuator: a,
                freq_hz: f,
                n_dwell,
                n_total,
                amplitude: plant.actuators[a].limit,
            });
        }
    }
    // Deflection budget: the response is linear in the amplitude, so one simulation of the
    // dwell at the limit (every mode, off-resonance ones included) gives the scale.
    let optical: Vec<usize> = (0..plant.sensors.len())
        .filter(|&s| plant.sensors[s].kind == SensorKind::Optical)
        .collect();
    let p = plant.sensors.len();
    let limits: Vec<f64> = plant.actuators.iter().map(|a| a.limit).collect();
    tests.par_iter_mut().for_each(|t| {
        let short = DwellTest {
            n_total: t.n_dwell,
            ..*t
        };
        let x0 = vec![0.0; disc.n_states()];
        let (y, _, _) = disc.simulate(&x0, short.n_total, &limits, |k, u| {
            write_test_input(plant, &short, k, u)
        });
        let peak = y
            .chunks(p)
            .flat_map(|row| optical.iter().map(move |&s| row[s].abs()))
            .fold(0.0, f64::max);
        if peak > opts.max_optical_response_m {
            t.amplitude *= opts.max_optical_response_m / peak;
        }
    });
    Ok(tests)
}

/// The input of a test at sample `k` (sine of the test's amplitude at the test frequency).
pub fn test_input(plant: &CasesPlant, t: &DwellTest, k: usize) -> Vec<f64> {
    let mut u = vec![0.0; plant.actuators.len()];
    write_test_input(plant, t, k, &mut u);
    u
}

/// [`test_input`] into `u` (zero on entry).
fn write_test_input(plant: &CasesPlant, t: &DwellTest, k: usize, u: &mut [f64]) {
    if k < t.n_dwell {
        let time = k as f64 * plant.dt_s;
        u[t.actuator] = t.amplitude * (2.0 * std::f64::consts::PI * t.freq_hz * time).sin();
    }
}

/// Simulates one test noise free: (outputs, inputs).
pub fn run_test(plant: &CasesPlant, disc: &DiscreteModal, t: &DwellTest) -> (Vec<f64>, Vec<f64>) {
    let limits: Vec<f64> = plant.actuators.iter().map(|a| a.limit).collect();
    let x0 = vec![0.0; disc.n_states()];
    let (y, u, _) = disc.simulate(&x0, t.n_total, &limits, |k, u| write_test_input(plant, t, k, u));
    (y, u)
}

/// Peak |output| per sensor over all tests (noise free).
pub fn peaks(plant: &CasesPlant, disc: &DiscreteModal, tests: &[DwellTest]) -> Vec<f64> {
    let p = plant.sensors.len();
    tests
        .par_iter()
        .map(|t| {
            let (y, _) = run_test(plant, disc, t);
            let mut pk = vec![0.0f64; p];
            for row in y.chunks(p) {
                for (s, v) in row.iter().enumerate() {
                    pk[s] = pk[s].max(v.abs());
                }
            }
            pk
        })
        .reduce(
            || vec![0.0; p],
            |a, b| a.iter().zip(&b).map(|(x, y)| x.max(*y)).collect(),
        )
}

/// Identification of one flexible mode.
#[derive(Debug, Clone)]
pub struct ModeId {
    /// Flexible-mode index.
    pub mode: usize,
    /// Predicted (FE = truth) frequency (Hz).
    pub freq_true_hz: f64,
    /// Truth damping ratio.
    pub zeta_true: f64,
    /// Identified frequency (Hz).
    pub freq_hz: f64,
    /// Identified damping ratio.
    pub zeta: f64,
    /// Identified displacement-level shape over all sensors: mass-normalised through the
    /// collocated pair in `normalization`, else of unit weighted norm.
    pub shape: Vec<f64>,
    /// The collocated (actuator, sensor) pair whose driving-point residue fixed the scale.
    pub normalization: Option<(usize, usize)>,
    /// MAC of the identified shape against the truth (weighted by 1/range).
    pub mac_truth: f64,
    /// MAC against every truth flexible mode (row of the MAC matrix).
    pub mac_all: Vec<f64>,
    /// EMAC.
    pub emac: f64,
    /// MPC.
    pub mpc: f64,
    /// Modal singular value.
    pub msv: f64,
    /// Block-averaging factor.
    pub decimation: usize,
    /// ERA (before refinement) frequency (Hz) and damping ratio.
    pub era_estimate: (f64, f64),
    /// Weighted residual of the refinement before and after (None: not refined).
    pub refined_cost: Option<(f64, f64)>,
    /// ERA details (singular values, stabilisation diagram, all modes).
    pub era: EraResult,
}

/// Influence coefficient of one mode–actuator pair.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Influence {
    /// Flexible-mode index.
    pub mode: usize,
    /// Actuator index.
    pub actuator: usize,
    /// Truth $b$ (mass-normalised FE shape at the actuator).
    pub b_true: f64,
    /// Least-squares $b$ (in the identified shape's scaling: mass-normalised when a
    /// collocated pair fixed it).
    pub b_ls: f64,
    /// Envelope-method $b$.
    pub b_envelope: f64,
    /// Sensor used for the residue comparison (best signal-to-noise of the mode).
    pub sensor: usize,
    /// Truth residue $c_s b$ at that sensor.
    pub residue_true: f64,
    /// Least-squares residue $c_s b$.
    pub residue_ls: f64,
    /// Envelope residue.
    pub residue_envelope: f64,
    /// Noise-free forced amplitude at the sensor at the end of the dwell, in quantisation
    /// steps.
    pub response_lsb: f64,
}

/// A measured and a noise-free trace for the recordings.
#[derive(Debug, Clone)]
pub struct Trace {
    /// Test.
    pub test: DwellTest,
    /// Sensor.
    pub sensor: usize,
    /// Times (s).
    pub t_s: Vec<f64>,
    /// Noise-free output.
    pub y_true: Vec<f64>,
    /// Measured output (noise, quantisation).
    pub y_meas: Vec<f64>,
    /// Full-rate zoom on the last two cycles of the dwell: times (s).
    pub zoom_t_s: Vec<f64>,
    /// Zoom: noise-free output.
    pub zoom_true: Vec<f64>,
    /// Zoom: measured output.
    pub zoom_meas: Vec<f64>,
}

/// Result of the campaign.
#[derive(Debug, Clone)]
pub struct SidResult {
    /// Per mode.
    pub modes: Vec<ModeId>,
    /// Per mode–actuator pair.
    pub influence: Vec<Influence>,
    /// The identified model (flexible modes only), same sensors and actuators.
    pub identified: CasesPlant,
    /// The tests.
    pub tests: Vec<DwellTest>,
    /// For each mode, the best-excited test's trace at the mode's best sensor.
    pub traces: Vec<Trace>,
}

fn output_order(kind: SensorKind) -> i32 {
    match kind {
        SensorKind::Optical => 0,
        SensorKind::RateGyro => 1,
        SensorKind::Accelerometer => 2,
    }
}

/// Response of a unit-$b$ mode (ω, ζ) to input `f(k)` at the sensor kinds, as
/// (displacement, rate, acceleration) per sample, exact ZOH.
fn unit_mode_response(omega: f64, zeta: f64, dt: f64, f: &[f64]) -> Result<Vec<[f64; 3]>, CasesError> {
    let (a, b) = crate::lti::discretize::mode_zoh(omega, zeta, dt)?;
    let (mut q, mut v) = (0.0, 0.0);
    let mut out = Vec::with_capacity(f.len());
    for &fk in f {
        out.push([q, v, -omega * omega * q - 2.0 * zeta * omega * v + fk]);
        (q, v) = (
            a[0][0] * q + a[0][1] * v + b[0] * fk,
            a[1][0] * q + a[1][1] * v + b[1] * fk,
        );
    }
    Ok(out)
}

/// What one mode's tests give: the identified mode, its influence coefficients, a trace.
type ModeOutcome = (ModeId, Vec<Influence>, Trace);

/// Runs the campaign `tests` (from [`plan`] with the same `opts`) on `truth` with the
/// sensor model `sm` (whose ranges came from [`peaks`] of the same tests).
pub fn identify(
    truth: &CasesPlant,
    sm: &SensorModel,
    tests: &[DwellTest],
    opts: &SidOptions,
) -> Result<SidResult, CasesError> {
    let disc = truth.discrete()?;
    let p = truth.sensors.len();
    let m = truth.actuators.len();
    let nf = truth.n_modes() - truth.n_rigid;
    let weights: Vec<f64> = sm.range.iter().map(|r| 1.0 / r).collect();
    let noise_var: Vec<f64> = (0..p).map(|s| sm.sigma[s].powi(2) + sm.lsb[s].powi(2) / 12.0).collect();

    let per_mode: Vec<Result<ModeOutcome, CasesError>> = (0..nf)
        .into_par_iter()
        .map(|j| {
            let mt: Vec<&DwellTest> = tests.iter().filter(|t| t.mode == j).collect();
            let mut meas = Vec::with_capacity(m);
            let mut clean = Vec::with_capacity(m);
            let mut inputs = Vec::with_capacity(m);
            for t in &mt {
                let (y, u) = run_test(truth, &disc, t);
                let mut ym = y.clone();
                if opts.noisy {
                    let seed = opts
                        .seed
                        .wrapping_mul(1_000_003)
                        .wrapping_add((j * m + t.actuator) as u64);
                    sm.measure(&mut ym, seed);
                }
                meas.push(ym);
                clean.push(y);
                inputs.push(u);
            }
            let t0 = mt[0];
            let f_pred = t0.freq_hz;
            let samples_per_cycle = 1.0 / (f_pred * truth.dt_s);
            let d = ((samples_per_cycle / opts.samples_per_cycle).floor() as usize).max(1);
            let decays: Vec<Vec<f64>> = meas.iter().map(|y| block_average(&y[t0.n_dwell * p..], p, d)).collect();
            let refs: Vec<&[f64]> = decays.iter().map(|v| v.as_slice()).collect();
            let ns = decays[0].len() / p;
            let block_cols = (ns.saturating_sub(opts.block_rows + 1)).min(opts.max_block_cols);
            let er = era(
                &refs,
                p,
                truth.dt_s * d as f64,
                &weights,
                &EraOptions {
                    block_rows: opts.block_rows,
                    block_cols,
                    order: opts.order.min(p * opts.block_rows).min(m * block_cols),
                    max_stab_order: opts.max_stab_order,
                },
            )?;
            // The significant modes in the band (modal singular value at least 5 % of the
            // largest there); of those, the one nearest the prediction (a near-resonant
            // neighbour, e.g. mode 2 in the mode-1 tests, can carry more energy).
            let msv_max = er
                .modes
                .iter()
                .filter(|md| md.freq_hz > 0.0 && (md.freq_hz / f_pred - 1.0).abs() < opts.search_band)
                .map(|md| md.msv)
                .fold(0.0, f64::max);
            let best = er
                .modes
                .iter()
                .filter(|md| {
                    md.freq_hz > 0.0 && (md.freq_hz / f_pred - 1.0).abs() < opts.search_band && md.msv >= 0.05 * msv_max
                })
                .min_by(|a, b| (a.freq_hz - f_pred).abs().total_cmp(&(b.freq_hz - f_pred).abs()))
                .ok_or_else(|| {
                    // The realisation order is the user's choice (`--era-order`): an order
                    // too low to hold this mode beside its neighbours is an input error.
                    CasesError::InvalidParameter {
                        field: "era_order".into(),
                        value: opts.order.to_string(),
                        reason: format!(
                            "ERA of order {} ({} modes) found no mode within {:.0} % of the predicted {:.4} Hz (flexible mode {}): raise the order",
                            opts.order,
                            opts.order / 2,
                            100.0 * opts.search_band,
                            f_pred,
                            j + 1
                        ),
                    }
                })?
                .clone();
            let era_estimate = (best.freq_hz, best.zeta);
            let mut best = best;
            let mut refined_cost = None;
            if opts.refine {
                // Other significant modes of the realisation stay in the fit.
                let mut basis: Vec<_> = er
                    .modes
                    .iter()
                    .filter(|md| md.z != best.z && md.msv > 1e-9 * best.msv)
                    .cloned()
                    .collect();
                basis.sort_by(|a, b| b.msv.total_cmp(&a.msv));
                basis.truncate(opts.refine_other_modes);
                basis.insert(0, best.clone());
                let inv_sigma: Vec<f64> = noise_var.iter().map(|v| (d as f64 / v).sqrt()).collect();
                let rf = refine(&refs, p, truth.dt_s * d as f64, &inv_sigma, &basis, 0, 30);
                best.s = rf.s;
                best.freq_hz = rf.freq_hz;
                best.zeta = rf.zeta;
                best.shape = rf.shape;
                refined_cost = Some(rf.cost);
            }
            // Displacement-level shape, weighted unit norm, sign: largest weighted entry > 0.
            let disp: Vec<crate::linalg::c64> = (0..p)
                .map(|s| best.shape[s] / best.s.powi(output_order(truth.sensors[s].kind)))
                .collect();
            let real = realify(&disp);
            let wn = real
                .iter()
                .zip(&weights)
                .map(|(v, w)| (v * w).powi(2))
                .sum::<f64>()
                .sqrt();
            let imax = (0..p)
                .max_by(|&a, &b| (real[a] * weights[a]).abs().total_cmp(&(real[b] * weights[b]).abs()))
                .unwrap_or(0);
            let sgn = if real[imax] < 0.0 { -1.0 } else { 1.0 };
            let shape: Vec<f64> = real.iter().map(|v| sgn * v / wn).collect();
            let i_true = truth.n_rigid + j;
            let disp_w: Vec<crate::linalg::c64> = disp.iter().zip(&weights).map(|(v, w)| *v * *w).collect();
            let mac_all: Vec<f64> = (0..nf)
                .map(|q| {
                    let tw: Vec<f64> = (0..p).map(|s| truth.c[(s, truth.n_rigid + q)] * weights[s]).collect();
                    mac(&disp_w, &tw)
                })
                .collect();
            let mode = ModeId {
                mode: j,
                freq_true_hz: f_pred,
                zeta_true: truth.zeta[i_true],
                freq_hz: best.freq_hz,
                zeta: best.zeta,
                mac_truth: mac_all[j],
                mac_all,
                emac: best.emac,
                mpc: super::era::mpc(&disp_w),
                msv: best.msv,
                shape,
                decimation: d,
                normalization: None,
                era_estimate,
                refined_cost,
                era: er,
            };
            // Best sensor of the mode: largest |c_s| / noise.
            let sbest = (0..p)
                .max_by(|&a, &b| {
                    (mode.shape[a].abs() / noise_var[a].sqrt()).total_cmp(&(mode.shape[b].abs() / noise_var[b].sqrt()))
                })
                .unwrap_or(0);
            let w_id = 2.0 * std::f64::consts::PI * mode.freq_hz;
            let mut infl = Vec::with_capacity(m);
            let mut best_test = 0;
            let mut best_amp = -1.0;
            for (k, t) in mt.iter().enumerate() {
                let a = t.actuator;
                let f: Vec<f64> = (0..t.n_dwell).map(|s| inputs[k][s * m + a]).collect();
                let xi = unit_mode_response(w_id, mode.zeta, truth.dt_s, &f)?;
                let (mut num, mut den) = (0.0, 0.0);
                for (step, x) in xi.iter().enumerate() {
                    for s in 0..p {
                        let reg = mode.shape[s] * x[output_order(truth.sensors[s].kind) as usize];
                        num += reg * meas[k][step * p + s] / noise_var[s];
                        den += reg * reg / noise_var[s];
                    }
                }
                let b_ls = if den > 0.0 { num / den } else { 0.0 };
                // Envelope: sinusoid fit over the last whole cycles (up to 3) of the dwell.
                let ncyc = ((t.n_dwell as f64 * truth.dt_s * t.freq_hz).floor()).clamp(1.0, 3.0);
                let nfit = ((ncyc / (t.freq_hz * truth.dt_s)).round() as usize).min(t.n_dwell);
                let (mut ss, mut sc, mut cc, mut ys, mut yc) = (0.0, 0.0, 0.0, 0.0, 0.0);
                for step in t.n_dwell - nfit..t.n_dwell {
                    let ph = 2.0 * std::f64::consts::PI * t.freq_hz * step as f64 * truth.dt_s;
                    let (sn, cs) = ph.sin_cos();
                    let y = meas[k][step * p + sbest];
                    ss += sn * sn;
                    sc += sn * cs;
                    cc += cs * cs;
                    ys += y * sn;
                    yc += y * cs;
                }
                let det = ss * cc - sc * sc;
                let (a_s, a_c) = if det.abs() > 0.0 {
                    ((ys * cc - yc * sc) / det, (yc * ss - ys * sc) / det)
                } else {
                    (0.0, 0.0)
                };
                let amp = (a_s * a_s + a_c * a_c).sqrt();
                // Phase of the output relative to sin(ωt): y = amp sin(ωt + φ).
                let phi = a_c.atan2(a_s);
                // Displacement-level lag: rates lead by 90°, accelerations by 180°.
                let k_ord = output_order(truth.sensors[sbest].kind) as f64;
                let phi_disp = phi - k_ord * std::f64::consts::FRAC_PI_2;
                let lags = phi_disp.sin() < 0.0; // lag of ~90° → sin(φ) = -1
                // The fitted amplitude is the mean over the window: evaluate the envelope at its centre.
                let tdw = (t.n_dwell as f64 - 0.5 * nfit as f64) * truth.dt_s;
                let gain =
                    w_id.powi(k_ord as i32) * (1.0 - (-mode.zeta * w_id * tdw).exp()) / (w_id * 2.0 * mode.zeta * w_id);
                let limit = t.amplitude;
                let mag = if gain > 0.0 && mode.shape[sbest] != 0.0 {
                    amp / (gain * limit * mode.shape[sbest].abs())
                } else {
                    0.0
                };
                let b_env = mag * mode.shape[sbest].signum() * if lags { 1.0 } else { -1.0 };
                let c_true = truth.c[(sbest, i_true)];
                let b_true = truth.b[(i_true, a)];
                // Noise-free forced amplitude at the end of the dwell, in lsb.
                // Target-mode forced amplitude at the sensor (the paper's envelope on the truth).
                let amp_true = dwell_amplitude(truth, j, a, sbest, t.n_dwell as f64 * truth.dt_s) * t.amplitude
                    / truth.actuators[a].limit;
                if amp_true > best_amp {
                    best_amp = amp_true;
                    best_test = k;
                }
                infl.push(Influence {
                    mode: j,
                    actuator: a,
                    b_true,
                    b_ls,
                    b_envelope: b_env,
                    sensor: sbest,
                    residue_true: c_true * b_true,
                    residue_ls: mode.shape[sbest] * b_ls,
                    residue_envelope: mode.shape[sbest] * b_env,
                    response_lsb: amp_true / sm.lsb[sbest],
                });
            }
            // Mass normalisation from the best collocated pair (driving-point residue
            // r = c_s b_a = φ² > 0): scale the shape so that c_s = b_a = √r.
            let mut mode = mode;
            let colloc = truth
                .collocated_pairs()
                .into_iter()
                .filter_map(|(a, s)| {
                    let r = mode.shape[s] * infl[a].b_ls;
                    let lsb = dwell_amplitude(truth, j, a, s, mt[a].n_dwell as f64 * truth.dt_s) * mt[a].amplitude
                        / truth.actuators[a].limit
                        / sm.lsb[s];
                    (r > 0.0 && mode.shape[s] != 0.0).then_some((a, s, r, lsb))
                })
                .max_by(|x, y| x.3.total_cmp(&y.3));
            if let Some((a, s, r, _)) = colloc {
                let alpha = r.sqrt() / mode.shape[s];
                for v in mode.shape.iter_mut() {
                    *v *= alpha;
                }
                for i in infl.iter_mut() {
                    i.b_ls /= alpha;
                    i.b_envelope /= alpha;
                }
                mode.normalization = Some((a, s));
            }
            // The truth's shape sign is arbitrary: align it with the identified one at the
            // best sensor so b can be compared directly.
            let sgn = (truth.c[(sbest, i_true)] * mode.shape[sbest]).signum();
            for i in infl.iter_mut() {
                i.b_true *= sgn;
            }
            let t = mt[best_test];
            let step = (t.n_total / 4000).max(1);
            let idx: Vec<usize> = (0..t.n_total).step_by(step).collect();
            let nz = ((2.0 / (t.freq_hz * truth.dt_s)).round() as usize)
                .clamp(8, 4000)
                .min(t.n_dwell);
            let zidx: Vec<usize> = (t.n_dwell - nz..t.n_dwell).collect();
            let trace = Trace {
                test: *t,
                sensor: sbest,
                t_s: idx.iter().map(|&k| k as f64 * truth.dt_s).collect(),
                y_true: idx.iter().map(|&k| clean[best_test][k * p + sbest]).collect(),
                y_meas: idx.iter().map(|&k| meas[best_test][k * p + sbest]).collect(),
                zoom_t_s: zidx.iter().map(|&k| k as f64 * truth.dt_s).collect(),
                zoom_true: zidx.iter().map(|&k| clean[best_test][k * p + sbest]).collect(),
                zoom_meas: zidx.iter().map(|&k| meas[best_test][k * p + sbest]).collect(),
            };
            Ok((mode, infl, trace))
        })
        .collect();
    let mut modes = Vec::new();
    let mut influence = Vec::new();
    let mut traces = Vec::new();
    for r in per_mode {
        let (md, inf, tr) = r?;
        modes.push(md);
        influence.extend(inf);
        traces.push(tr);
    }
    let omega: Vec<f64> = modes.iter().map(|md| 2.0 * std::f64::consts::PI * md.freq_hz).collect();
    let zeta: Vec<f64> = modes.iter().map(|md| md.zeta).collect();
    let labels: Vec<String> = modes
        .iter()
        .map(|md| format!("identified {}", truth.labels[truth.n_rigid + md.mode]))
        .collect();
    let b = Mat::from_fn(nf, m, |i, a| influence[i * m + a].b_ls);
    let c = Mat::from_fn(p, nf, |s, i| modes[i].shape[s]);
    let identified = CasesPlant {
        omega_rad_per_s: omega,
        zeta,
        labels,
        n_rigid: 0,
        b,
        c,
        sensors: truth.sensors.clone(),
        actuators: truth.actuators.clone(),
        actuator_dofs: truth.actuator_dofs.clone(),
        dt_s: truth.dt_s,
    };
    Ok(SidResult {
        modes,
        influence,
        identified,
        tests: tests.to_vec(),
        traces,
    })
}

/// The paper's envelope (b-coefficient method) evaluated on a plant: amplitude at sensor
/// `s` after a dwell of `t_s` seconds at flexible mode `j`'s resonance with actuator `a` at
/// its limit, $|c_s b_a|\,u_{\max}[1 - e^{-\zeta\omega t}]/(\omega\cdot 2\zeta\omega)$ times
/// $\omega^k$ for rate ($k = 1$) and acceleration ($k = 2$) sensors (single mode, small
/// damping, zero initial conditions).
pub fn dwell_amplitude(truth: &CasesPlant, j: usize, a: usize, s: usize, t_s: f64) -> f64 {
    let i = truth.n_rigid + j;
    let (w, z) = (truth.omega_rad_per_s[i], truth.zeta[i]);
    let k = output_order(truth.sensors[s].kind);
    (truth.c[(s, i)] * truth.b[(i, a)]).abs() * truth.actuators[a].limit * (1.0 - (-z * w * t_s).exp())
        / (w * 2.0 * z * w)
        * w.powi(k)
}
