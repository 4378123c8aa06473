//! # The CASES system simulator
//!
//! **Purpose.** The paper's "system simulator" (seed `002`, "SIMULATOR FEATURES"): a
//! discrete-time modal model at 40 Hz with 6 rigid-body and 8 flexible modes (0.5 %
//! damping), 2 bilinear thrusters (limit 0.43 lbf ≈ 2 N) and 5 torque wheels (AMEDs,
//! 1 N·m); 24 RAMS targets seen by 2 orthogonal detector heads, rate gyros and
//! accelerometers; Gaussian sensor noise with $3\sigma$ = 1 % of range (inertial) and
//! 0.15 % (optical), range = six times the peak response of the identification tests
//! ("SENSOR RANGES AND NOISE LEVELS"), and quantisation of every measurement ("EFFECTS
//! OF QUANTIZATION").
//!
//! **Model.** Each mode $i$ obeys $\ddot q_i + 2\zeta_i\omega_i\dot q_i + \omega_i^2 q_i =
//! b_i^\mathsf{T}u$ with $b_{ia} = \phi_i(\text{DOF of actuator } a)$ (mass-normalised
//! shapes), discretised exactly with a zero-order hold (4-5a,b) per 2×2 block. Optical
//! outputs are target displacements relative to the base frame (the detector heads sit
//! on the base, so rigid-body motion is not seen); gyros measure inertial angular rate,
//! accelerometers inertial acceleration (with the direct feed-through $c\,b^\mathsf{T}u$).

use super::CasesError;
use super::beam::{BeamModel, BoomParams, ModeKind};
use crate::lti::discretize::mode_zoh;
use crate::random::normal_pair;
use faer::Mat;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// Kind of actuator.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ActuatorKind {
    /// Bilinear thruster (force, N).
    Thruster,
    /// Torque wheel / AMED (torque, N·m).
    TorqueWheel,
}

/// Kind of sensor.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SensorKind {
    /// Rate gyro (rad/s).
    RateGyro,
    /// Accelerometer (m/s²).
    Accelerometer,
    /// RAMS target seen by a detector head (m, relative to the base).
    Optical,
}

impl SensorKind {
    /// Unit of the measurement.
    pub fn unit(self) -> &'static str {
        match self {
            SensorKind::RateGyro => "rad/s",
            SensorKind::Accelerometer => "m/s²",
            SensorKind::Optical => "m",
        }
    }
}

/// Where on the boom.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Station {
    /// Tip node.
    Tip,
    /// Mid-boom node.
    Mid,
}

/// Direction (global axes; the boom is along $z$).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum AxisName {
    /// $x$.
    X,
    /// $y$.
    Y,
    /// $z$.
    Z,
}

impl AxisName {
    fn index(self) -> usize {
        match self {
            AxisName::X => 0,
            AxisName::Y => 1,
            AxisName::Z => 2,
        }
    }
}

/// An actuator.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ActuatorSpec {
    /// Name.
    pub name: String,
    /// Kind.
    pub kind: ActuatorKind,
    /// Station.
    pub station: Station,
    /// Axis of the force or torque.
    pub axis: AxisName,
    /// Command limit (N or N·m).
    pub limit: f64,
}

/// An inertial sensor.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InertialSpec {
    /// Name.
    pub name: String,
    /// Station.
    pub station: Station,
    /// Axis.
    pub axis: AxisName,
}

/// Noise and quantisation settings ("SENSOR RANGES AND NOISE LEVELS").
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NoiseSpec {
    /// Range = this factor × peak response of the identification tests (paper: 6).
    pub range_factor: f64,
    /// $3\sigma$ noise of the inertial sensors in % of range (paper: 1).
    pub inertial_3sigma_pct: f64,
    /// $3\sigma$ noise of the optical sensor in % of range (paper chart: 0.15).
    pub optical_3sigma_pct: f64,
    /// Converter bits of the inertial sensors over $\pm$range.
    pub inertial_bits: u32,
    /// Effective bits of the optical sensor over $\pm$range.
    pub optical_bits: u32,
}

/// The CASES configuration (asset `assets/cases/cases-boom.toml`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CasesConfig {
    /// Schema tag.
    pub schema: String,
    /// Boom stand-in.
    pub boom: BoomParams,
    /// Number of flexible modes in the simulator (paper: 8).
    pub n_flexible: usize,
    /// Modal damping ratio of every flexible mode (paper: 0.005).
    pub damping_ratio: f64,
    /// Sample rate (Hz; paper: 40).
    pub sample_rate_hz: f64,
    /// Number of RAMS targets, evenly spaced to the tip (paper: 24).
    pub n_targets: usize,
    /// Actuators.
    pub actuators: Vec<ActuatorSpec>,
    /// Rate gyros.
    pub rate_gyros: Vec<InertialSpec>,
    /// Accelerometers.
    pub accelerometers: Vec<InertialSpec>,
    /// Noise.
    pub noise: NoiseSpec,
}

/// Schema tag of the configuration.
pub const CONFIG_SCHEMA: &str = "acoss-cases-config/1";

impl CasesConfig {
    /// Parses and validates the TOML configuration.
    pub fn from_toml(text: &str) -> Result<Self, CasesError> {
        let c: CasesConfig = super::parse_toml(text)?;
        c.validate()?;
        Ok(c)
    }

    /// Checks the settings.
    pub fn validate(&self) -> Result<(), CasesError> {
        let bad = |f: &str, v: String, r: &str| CasesError::InvalidParameter {
            field: f.into(),
            value: v,
            reason: r.into(),
        };
        if self.schema != CONFIG_SCHEMA {
            return Err(bad("schema", self.schema.clone(), "expected \"acoss-cases-config/1\""));
        }
        self.boom.validate()?;
        if !(self.damping_ratio.is_finite() && self.damping_ratio > 0.0 && self.damping_ratio < 1.0) {
            return Err(bad(
                "damping_ratio",
                self.damping_ratio.to_string(),
                "must be in (0, 1)",
            ));
        }
        if !(self.sample_rate_hz.is_finite() && self.sample_rate_hz > 0.0) {
            return Err(bad("sample_rate_hz", self.sample_rate_hz.to_string(), "must be > 0"));
        }
        if self.n_flexible == 0 || self.n_flexible > 40 {
            return Err(bad("n_flexible", self.n_flexible.to_string(), "must be in 1..=40"));
        }
        if self.n_targets == 0
            || self.n_targets > self.boom.n_elements
            || !self.boom.n_elements.is_multiple_of(self.n_targets)
        {
            return Err(bad(
                "n_targets",
                self.n_targets.to_string(),
                "must divide boom.n_elements (targets sit on nodes)",
            ));
        }
        if self.actuators.is_empty() {
            return Err(bad("actuators", "[]".into(), "at least one actuator is required"));
        }
        for (i, a) in self.actuators.iter().enumerate() {
            if !(a.limit.is_finite() && a.limit > 0.0) {
                return Err(bad(
                    &format!("actuators[{i}].limit"),
                    a.limit.to_string(),
                    "must be > 0",
                ));
            }
        }
        let n = &self.noise;
        for (f, v) in [
            ("noise.range_factor", n.range_factor),
            ("noise.inertial_3sigma_pct", n.inertial_3sigma_pct),
            ("noise.optical_3sigma_pct", n.optical_3sigma_pct),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(bad(f, v.to_string(), "must be finite and >= 0"));
            }
        }
        if n.range_factor < 1.0 {
            return Err(bad("noise.range_factor", n.range_factor.to_string(), "must be >= 1"));
        }
        for (f, b) in [
            ("noise.inertial_bits", n.inertial_bits),
            ("noise.optical_bits", n.optical_bits),
        ] {
            if !(2..=24).contains(&b) {
                return Err(bad(f, b.to_string(), "must be in 2..=24"));
            }
        }
        Ok(())
    }

    /// Node indices of the targets.
    pub fn target_nodes(&self) -> Vec<usize> {
        let step = self.boom.n_elements / self.n_targets;
        (1..=self.n_targets).map(|k| k * step).collect()
    }

    /// Node of a station.
    pub fn station_node(&self, s: Station) -> usize {
        match s {
            Station::Tip => self.boom.n_elements,
            Station::Mid => self.boom.mid_node(),
        }
    }
}

/// A sensor channel of the simulator.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SensorChannel {
    /// Name ("gyro tip x", "T12 head x").
    pub name: String,
    /// Kind.
    pub kind: SensorKind,
    /// Beam DOF measured (its displacement, rate or acceleration; optical channels measure
    /// it relative to the base).
    pub dof: usize,
}

/// The continuous modal plant (rigid + flexible modes) with its sensors and actuators.
#[derive(Debug, Clone)]
pub struct CasesPlant {
    /// Frequencies (rad/s), rigid modes first.
    pub omega_rad_per_s: Vec<f64>,
    /// Damping ratios.
    pub zeta: Vec<f64>,
    /// Mode descriptions.
    pub labels: Vec<String>,
    /// Number of rigid modes.
    pub n_rigid: usize,
    /// $b_{ia}$ (modes × actuators).
    pub b: Mat<f64>,
    /// Output coefficients (sensors × modes): displacement for optical, rotation for
    /// gyros (times $\dot q$), translation for accelerometers (times $\ddot q$).
    pub c: Mat<f64>,
    /// Sensor channels.
    pub sensors: Vec<SensorChannel>,
    /// Actuators.
    pub actuators: Vec<ActuatorSpec>,
    /// Beam DOF each actuator drives.
    pub actuator_dofs: Vec<usize>,
    /// Sample time (s).
    pub dt_s: f64,
}

impl CasesPlant {
    /// Collocated (actuator, sensor) pairs: an inertial sensor measuring the DOF the
    /// actuator drives (a thruster and the accelerometer at its node and axis, a torque
    /// wheel and the gyro at its node and axis). For mass-normalised shapes their residue is
    /// $\phi^2 > 0$, which fixes the scale of an identified mode. Optical channels are not
    /// collocated: they measure relative to the base, whose rotation under the boom's
    /// reaction is not negligible (about 10 % of the tip motion in the first bending mode).
    pub fn collocated_pairs(&self) -> Vec<(usize, usize)> {
        let mut v = Vec::new();
        for (a, &da) in self.actuator_dofs.iter().enumerate() {
            for (s, ch) in self.sensors.iter().enumerate() {
                if ch.dof == da && ch.kind != SensorKind::Optical {
                    v.push((a, s));
                }
            }
        }
        v
    }

    /// Builds the plant from a solved beam model and the configuration.
    pub fn new(model: &BeamModel, cfg: &CasesConfig) -> Result<Self, CasesError> {
        let n_modes = 6 + cfg.n_flexible;
        if model.modes.len() < n_modes {
            return Err(CasesError::Numerical(format!(
                "the beam model has {} modes; {} are needed",
                model.modes.len(),
                n_modes
            )));
        }
        let modes = &model.modes[..n_modes];
        let mut omega = Vec::new();
        let mut zeta = Vec::new();
        let mut labels = Vec::new();
        for m in modes {
            omega.push(2.0 * std::f64::consts::PI * m.freq_hz);
            zeta.push(if m.kind == ModeKind::Rigid {
                0.0
            } else {
                cfg.damping_ratio
            });
            labels.push(m.description());
        }
        let actuator_dofs: Vec<usize> = cfg
            .actuators
            .iter()
            .map(|s| {
                let off = if s.kind == ActuatorKind::Thruster { 0 } else { 3 };
                6 * cfg.station_node(s.station) + off + s.axis.index()
            })
            .collect();
        let b = Mat::from_fn(n_modes, cfg.actuators.len(), |i, a| modes[i].shape[actuator_dofs[a]]);
        let mut sensors = Vec::new();
        let mut rows: Vec<Vec<f64>> = Vec::new();
        for g in &cfg.rate_gyros {
            let d = 6 * cfg.station_node(g.station) + 3 + g.axis.index();
            sensors.push(SensorChannel {
                name: g.name.clone(),
                kind: SensorKind::RateGyro,
                dof: d,
            });
            rows.push(modes.iter().map(|m| m.shape[d]).collect());
        }
        for g in &cfg.accelerometers {
            let d = 6 * cfg.station_node(g.station) + g.axis.index();
            sensors.push(SensorChannel {
                name: g.name.clone(),
                kind: SensorKind::Accelerometer,
                dof: d,
            });
            rows.push(modes.iter().map(|m| m.shape[d]).collect());
        }
        // Optical: displacement relative to the base frame, head x then head y.
        for (head, axis) in [("x", 0usize), ("y", 1usize)] {
            for (k, &n) in cfg.target_nodes().iter().enumerate() {
                let z = cfg.boom.node_z_m(n);
                sensors.push(SensorChannel {
                    name: format!("T{} head {head}", k + 1),
                    kind: SensorKind::Optical,
                    dof: 6 * n + axis,
                });
                rows.push(
                    modes
                        .iter()
                        .map(|m| {
                            let s = &m.shape;
                            if axis == 0 {
                                s[6 * n] - s[0] - s[4] * z
                            } else {
                                s[6 * n + 1] - s[1] + s[3] * z
                            }
                        })
                        .collect(),
                );
            }
        }
        let c = Mat::from_fn(rows.len(), n_modes, |i, j| rows[i][j]);
        Ok(CasesPlant {
            omega_rad_per_s: omega,
            zeta,
            labels,
            n_rigid: 6,
            b,
            c,
            sensors,
            actuators: cfg.actuators.clone(),
            actuator_dofs,
            dt_s: 1.0 / cfg.sample_rate_hz,
        })
    }

    /// Number of modes.
    pub fn n_modes(&self) -> usize {
        self.omega_rad_per_s.len()
    }

    /// Output row of one sensor as $(c_q, c_{\dot q})$ per mode plus feed-through per
    /// actuator: the measurement is $\sum_i c_q q_i + c_{\dot q}\dot q_i + d^\mathsf{T}u$.
    pub fn output_maps(&self) -> (Mat<f64>, Mat<f64>) {
        let n = self.n_modes();
        let p = self.sensors.len();
        let m = self.actuators.len();
        let mut cx = Mat::<f64>::zeros(p, 2 * n);
        let mut d = Mat::<f64>::zeros(p, m);
        for s in 0..p {
            for i in 0..n {
                let c = self.c[(s, i)];
                let (w, z) = (self.omega_rad_per_s[i], self.zeta[i]);
                match self.sensors[s].kind {
                    SensorKind::Optical => cx[(s, 2 * i)] = c,
                    SensorKind::RateGyro => cx[(s, 2 * i + 1)] = c,
                    SensorKind::Accelerometer => {
                        cx[(s, 2 * i)] = -c * w * w;
                        cx[(s, 2 * i + 1)] = -c * 2.0 * z * w;
                        for a in 0..m {
                            d[(s, a)] += c * self.b[(i, a)];
                        }
                    }
                }
            }
        }
        (cx, d)
    }

    /// Dense discrete state space $(A, B, C, D)$ at the sample time (state
    /// $(q_1, \dot q_1, q_2, \dot q_2, \dots)$), exact ZOH per mode.
    pub fn discrete(&self) -> Result<DiscreteModal, CasesError> {
        let n = self.n_modes();
        let m = self.actuators.len();
        let mut blocks = Vec::with_capacity(n);
        for i in 0..n {
            let (a, b) = mode_zoh(self.omega_rad_per_s[i], self.zeta[i], self.dt_s)?;
            blocks.push([a[0], a[1], b]);
        }
        let (cx, d) = self.output_maps();
        let sparse = |m: &Mat<f64>| -> Vec<Vec<(usize, f64)>> {
            (0..m.nrows())
                .map(|i| {
                    let big = (0..m.ncols()).map(|j| m[(i, j)].abs()).fold(0.0, f64::max);
                    (0..m.ncols())
                        .filter(|&j| m[(i, j)] != 0.0 && m[(i, j)].abs() > 1e-13 * big)
                        .map(|j| (j, m[(i, j)]))
                        .collect()
                })
                .collect()
        };
        Ok(DiscreteModal {
            rows: sparse(&cx),
            drows: sparse(&d),
            b_rows: (0..n).flat_map(|i| (0..m).map(move |a| self.b[(i, a)])).collect(),
            blocks,
            b: self.b.clone(),
            cx,
            d,
            n_inputs: m,
            dt_s: self.dt_s,
        })
    }
}

/// Block-diagonal discrete modal system for fast simulation.
#[derive(Debug, Clone)]
pub struct DiscreteModal {
    /// Per mode: rows of $\Phi_i$ and the column $\Gamma_i$.
    pub blocks: Vec<[[f64; 2]; 3]>,
    /// $b_{ia}$.
    pub b: Mat<f64>,
    /// Output map over the states.
    pub cx: Mat<f64>,
    /// Feed-through.
    pub d: Mat<f64>,
    /// Number of inputs.
    pub n_inputs: usize,
    /// Sample time (s).
    pub dt_s: f64,
    /// Non-zero entries of each row of `cx` (entries below 1e-13 of the row's largest,
    /// e.g. the rounding-level optical coefficients of rigid modes, are dropped).
    rows: Vec<Vec<(usize, f64)>>,
    /// Non-zero entries of each row of `d`.
    drows: Vec<Vec<(usize, f64)>>,
    /// `b` row-major (the step reads a row per mode).
    b_rows: Vec<f64>,
}

impl DiscreteModal {
    /// Number of states.
    pub fn n_states(&self) -> usize {
        2 * self.blocks.len()
    }

    /// The dense block-diagonal $A = \mathrm{diag}(\Phi_i)$ and $B$ with rows
    /// $\Gamma_i b_i^\mathsf{T}$ (for the Riccati designs; [`Self::step`] uses the blocks).
    pub fn dense_ab(&self) -> (Mat<f64>, Mat<f64>) {
        let n = self.n_states();
        let a = Mat::from_fn(n, n, |i, j| {
            if i / 2 == j / 2 {
                self.blocks[i / 2][i % 2][j % 2]
            } else {
                0.0
            }
        });
        let b = Mat::from_fn(n, self.n_inputs, |i, k| {
            self.blocks[i / 2][2][i % 2] * self.b[(i / 2, k)]
        });
        (a, b)
    }

    /// Measurement (noise free) $y = C_x x + Du$ into `y`.
    pub fn output(&self, x: &[f64], u: &[f64], y: &mut [f64]) {
        for (s, ys) in y.iter_mut().enumerate() {
            let mut acc = 0.0;
            for &(j, c) in &self.rows[s] {
                acc += c * x[j];
            }
            for &(a, c) in &self.drows[s] {
                acc += c * u[a];
            }
            *ys = acc;
        }
    }

    /// One step $x \leftarrow \Phi x + \Gamma b^\mathsf{T}u$.
    pub fn step(&self, x: &mut [f64], u: &[f64]) {
        let m = self.n_inputs;
        for (i, blk) in self.blocks.iter().enumerate() {
            let f: f64 = self.b_rows[i * m..(i + 1) * m].iter().zip(u).map(|(b, u)| b * u).sum();
            let (q, v) = (x[2 * i], x[2 * i + 1]);
            x[2 * i] = blk[0][0] * q + blk[0][1] * v + blk[2][0] * f;
            x[2 * i + 1] = blk[1][0] * q + blk[1][1] * v + blk[2][1] * f;
        }
    }

    /// Simulates from `x0` with the input `u(k, u_k)` (writing step k's inputs into
    /// `u_k`, zero on entry; clipped to `limits`), returning the noise-free outputs
    /// (`n_steps` × outputs, row-major) and the applied inputs.
    pub fn simulate(
        &self,
        x0: &[f64],
        n_steps: usize,
        limits: &[f64],
        mut u: impl FnMut(usize, &mut [f64]),
    ) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let p = self.cx.nrows();
        let m = self.n_inputs;
        let mut x = x0.to_vec();
        let mut ys = vec![0.0; n_steps * p];
        let mut us = vec![0.0; n_steps * m];
        let mut uk = vec![0.0; m];
        for k in 0..n_steps {
            uk.fill(0.0);
            u(k, &mut uk);
            for (a, v) in uk.iter_mut().enumerate() {
                *v = v.clamp(-limits[a], limits[a]);
            }
            self.output(&x, &uk, &mut ys[k * p..(k + 1) * p]);
            us[k * m..(k + 1) * m].copy_from_slice(&uk);
            self.step(&mut x, &uk);
        }
        (ys, us, x)
    }
}

/// Sensor ranges, noise and quantisation.
#[derive(Debug, Clone, Serialize)]
pub struct SensorModel {
    /// Range per sensor (units of the sensor).
    pub range: Vec<f64>,
    /// Noise standard deviation per sensor.
    pub sigma: Vec<f64>,
    /// Quantisation step per sensor.
    pub lsb: Vec<f64>,
}

impl SensorModel {
    /// From the peak responses of the identification tests (paper: range = 6 × peak).
    pub fn from_peaks(peaks: &[f64], kinds: &[SensorKind], noise: &NoiseSpec) -> Self {
        let mut range = Vec::new();
        let mut sigma = Vec::new();
        let mut lsb = Vec::new();
        for (&pk, &k) in peaks.iter().zip(kinds) {
            let r = (noise.range_factor * pk).max(1e-30);
            let (pct, bits) = match k {
                SensorKind::Optical => (noise.optical_3sigma_pct, noise.optical_bits),
                _ => (noise.inertial_3sigma_pct, noise.inertial_bits),
            };
            range.push(r);
            sigma.push(pct / 100.0 * r / 3.0);
            lsb.push(2.0 * r / 2f64.powi(bits as i32));
        }
        SensorModel { range, sigma, lsb }
    }

    /// Adds seeded Gaussian noise, quantises and clips to ±range, in place
    /// (`y` row-major, samples × sensors).
    pub fn measure(&self, y: &mut [f64], seed: u64) {
        let p = self.range.len();
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut spare: Option<f64> = None;
        for row in y.chunks_mut(p) {
            for (s, v) in row.iter_mut().enumerate() {
                // Box–Muller pairs: both normals of each draw are used.
                let n = match spare.take() {
                    Some(n) => n,
                    None => {
                        let (a, b) = normal_pair(&mut rng);
                        spare = Some(b);
                        a
                    }
                };
                let x = (*v + self.sigma[s] * n).clamp(-self.range[s], self.range[s]);
                *v = self.lsb[s] * (x / self.lsb[s]).round();
            }
        }
    }
}

/// Open-loop response to an impulse of `impulse_n_s` (N·s or N·m·s) on actuator `a`: the
/// modal velocities jump by $b_{ia}\,I$ at $t = 0$ (ideal impulse, no actuator limit),
/// then free decay for `n_steps` samples. Returns the noise-free outputs (row-major).
pub fn impulse_response(
    plant: &CasesPlant,
    disc: &DiscreteModal,
    a: usize,
    impulse_n_s: f64,
    n_steps: usize,
) -> Vec<f64> {
    let mut x0 = vec![0.0; disc.n_states()];
    for i in 0..plant.n_modes() {
        x0[2 * i + 1] = plant.b[(i, a)] * impulse_n_s;
    }
    let limits = vec![f64::INFINITY; plant.actuators.len()];
    disc.simulate(&x0, n_steps, &limits, |_, _| {}).0
}

/// Last time (s) at which |y| exceeds `level` (None if never).
pub fn last_time_above(y: &[f64], dt_s: f64, level: f64) -> Option<f64> {
    y.iter().rposition(|v| v.abs() > level).map(|k| k as f64 * dt_s)
}
