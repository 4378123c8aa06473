//! Test-signal and noise arithmetic of ACOSS-16 Section 3 (and $T_\mathrm{crit}$ of
//! Section 2), Table 3-2, and the noise-to-signal overlay curves of Figs 3-8..3-15 and
//! 5-1, 5-2.
//!
//! # Purpose
//! Sizes the identification test signals from the actuators' mass-stroke capability and
//! the sensors' noise from the pointing requirement, exactly as Section 3 does, so that
//! Table 3-2 can be recomputed and every later analysis starts from the same intensities.
//!
//! # Symbols (report notation)
//! * $\omega_L$, $\omega_H$: band edges of test signals and sensors (0.1, 1000 r/s).
//! * $\omega_C$: "ideal" control-loop crossover (250 r/s) bounding the noise passband.
//! * $mx$: mass-stroke product of a shaker; $RMS_{mx}$ its allowed rms (0.4 kg·m).
//! * $Q_1$, $Q_2$: force PSD intensities of Test Signals 1 and 2; $U_1$, $U_2$ the torque
//!   intensities after pairing shakers at moment arm $d$ (5 m).
//! * $W_1$, $W_2$: actuator-error (process-noise) intensities, 10 % rms of the test signal.
//! * $R_1$, $R_2$, $R_3$: position, rate and acceleration measurement-noise intensities.
//!
//! # Intensities and the position level
//! Test Signal 1 is flat at the torque level ($U_1$); Test Signal 2 is its time
//! derivative, flat at the *torque-rate* level, i.e. $U_2\omega^2$ at the torque level
//! ((3-31b); $U_2 = U_1/\omega_L^2$). A rate sensor's flat noise $R_2$ is $R_2/\omega^2$
//! at the position level, an accelerometer's $R_3/\omega^4$ (3-33). The overlays of
//! Figs 3-8..3-15 are therefore
//! $$\sqrt{\frac{R_k/\omega^{2k}}{U(\omega)}},\qquad U(\omega) = U_1\ \text{(TS 1)},\ U_2\omega^2\ \text{(TS 2)},$$
//! drawn against $\sigma(G(j\omega))$ of the position-output model.

use crate::printed::{Comparison, PrintedTable, compare};
use serde::Serialize;
use std::f64::consts::PI;

/// The identification test signals of Section 3.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum TestSignal {
    /// Band-limited white noise at the torque level (Fig. 3-7a).
    Ts1,
    /// Its time derivative: PSD growing as ω² (Fig. 3-10a).
    Ts2,
}

impl TestSignal {
    /// `ts1` / `ts2`.
    pub fn as_str(self) -> &'static str {
        match self {
            TestSignal::Ts1 => "ts1",
            TestSignal::Ts2 => "ts2",
        }
    }
    /// Report label ("Test Signal 1").
    pub fn label(self) -> &'static str {
        match self {
            TestSignal::Ts1 => "Test Signal 1",
            TestSignal::Ts2 => "Test Signal 2",
        }
    }
}

impl std::str::FromStr for TestSignal {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "ts1" | "1" => Ok(TestSignal::Ts1),
            "ts2" | "2" => Ok(TestSignal::Ts2),
            o => Err(format!("unknown test signal `{o}` (expected ts1 or ts2)")),
        }
    }
}

pub use crate::model::OutputKind as Measurement;

/// Inputs of the Section 3 sizing, with the report's values as [`Default`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SizingInputs {
    /// $\omega_L$ (rad/s), 0.1.
    pub omega_l_rad_per_s: f64,
    /// $\omega_H$ (rad/s), 1000.
    pub omega_h_rad_per_s: f64,
    /// $\omega_C$ (rad/s), 250.
    pub omega_c_rad_per_s: f64,
    /// Disturbance force amplitude $|F_d|$ (N), 400 (2-2).
    pub disturbance_force_n: f64,
    /// Disturbance frequency assumed by Draper, $\Omega$ (rad/s), 31.4.
    pub disturbance_omega_rad_per_s: f64,
    /// Low end of the disturbance band (rad/s), 10.
    pub disturbance_omega_low_rad_per_s: f64,
    /// Allowed mass-stroke rms $RMS_{mx}$ (kg·m), 0.4 (Table 3-2 design constraint).
    pub rms_mass_stroke_kg_m: f64,
    /// Moment arm $d$ of the paired shakers (m), 5.
    pub moment_arm_m: f64,
    /// Actuator rms error as a fraction of the commanded signal, 0.1 (3-30a).
    pub actuator_error_fraction: f64,
    /// Allowed rms position (or angle) error over $\omega_L..\omega_C$, 1 µm (1 µrad).
    pub rms_position_error: f64,
    /// Force that limits Test Signal 2 in practice (N), 400.
    pub ts2_force_limit_n: f64,
    /// Computer sample frequency $f_s$ (Hz), 200.
    pub sample_frequency_hz: f64,
    /// Operations per control cycle, 560 (Table 3-2).
    pub operations_per_cycle: f64,
    /// Internal-disturbance torque $T_i$ (N·m) in (2-3): 400 N × 5 m = 2000.
    pub internal_torque_n_m: f64,
    /// Near-earth solar pressure $q$ (N/m²), 4.5×10⁻⁶.
    pub solar_pressure_n_per_m2: f64,
    /// Solar-panel area $A$ (m²), 2 × (7 × 20) = 280.
    pub solar_panel_area_m2: f64,
    /// Centre-of-pressure offset $c$ (m), 7.6.
    pub solar_offset_m: f64,
    /// Ratio $T_i/T_e$ the report uses in (2-3), 10⁵.
    pub torque_ratio: f64,
}

impl Default for SizingInputs {
    fn default() -> Self {
        SizingInputs {
            omega_l_rad_per_s: 0.1,
            omega_h_rad_per_s: 1000.0,
            omega_c_rad_per_s: 250.0,
            disturbance_force_n: 400.0,
            disturbance_omega_rad_per_s: 31.4,
            disturbance_omega_low_rad_per_s: 10.0,
            rms_mass_stroke_kg_m: 0.4,
            moment_arm_m: 5.0,
            actuator_error_fraction: 0.1,
            rms_position_error: 1e-6,
            ts2_force_limit_n: 400.0,
            sample_frequency_hz: 200.0,
            operations_per_cycle: 560.0,
            internal_torque_n_m: 2000.0,
            solar_pressure_n_per_m2: 4.5e-6,
            solar_panel_area_m2: 280.0,
            solar_offset_m: 7.6,
            torque_ratio: 1e5,
        }
    }
}

/// (3-24) Mass-stroke product needed to buck a sinusoidal force: $mx = |F_d|/\Omega^2$ (kg·m).
pub fn mass_stroke_product(force_n: f64, omega_rad_per_s: f64) -> f64 {
    force_n / (omega_rad_per_s * omega_rad_per_s)
}

/// (3-28a) Test Signal 1 force rms: $RMS_{F_1} = \sqrt{\omega_L^3\omega_H}\,RMS_{mx}$ (N).
pub fn ts1_force_rms(omega_l: f64, omega_h: f64, rms_mx: f64) -> f64 {
    (omega_l.powi(3) * omega_h).sqrt() * rms_mx
}

/// (3-28b) Test Signal 1 force intensity: $Q_1 = \tfrac34\pi\,\omega_L^3\,RMS_{mx}^2$ (N²/Hz).
pub fn ts1_force_intensity(omega_l: f64, rms_mx: f64) -> f64 {
    0.75 * PI * omega_l.powi(3) * rms_mx * rms_mx
}

/// (3-29a) Paired-shaker torque rms: $RMS_{T} = 2d\,RMS_F$ (N·m).
pub fn paired_torque_rms(moment_arm_m: f64, force_rms_n: f64) -> f64 {
    2.0 * moment_arm_m * force_rms_n
}

/// (3-29b) Paired-shaker torque intensity: $U = (2d)^2 Q$ ((N·m)²/Hz).
pub fn paired_torque_intensity(moment_arm_m: f64, force_intensity: f64) -> f64 {
    (2.0 * moment_arm_m).powi(2) * force_intensity
}

/// (3-30a) Actuator-error disturbance rms: $RMS_{T_d} = \epsilon\,RMS_T$ with $\epsilon = 0.1$.
pub fn actuator_error_rms(fraction: f64, torque_rms: f64) -> f64 {
    fraction * torque_rms
}

/// (3-30b) Actuator-error disturbance intensity: $W = \epsilon^2 U$.
pub fn actuator_error_intensity(fraction: f64, torque_intensity: f64) -> f64 {
    fraction * fraction * torque_intensity
}

/// (3-31a) Test Signal 2 force rms: $RMS_{F_2} = (\omega_H/\omega_L)\,RMS_{F_1}$ (N).
pub fn ts2_force_rms(omega_l: f64, omega_h: f64, rms_f1: f64) -> f64 {
    omega_h / omega_l * rms_f1
}

/// (3-31b) Test Signal 2 intensity at the force-rate level: $Q_2 = Q_1/\omega_L^2$, so that
/// $Q_2\omega^2 = (\omega/\omega_L)^2 Q_1$ at the force level.
pub fn ts2_intensity(omega_l: f64, ts1_intensity: f64) -> f64 {
    ts1_intensity / (omega_l * omega_l)
}

/// Inverse of (3-31a) with (3-28a): the $\omega_H$ that limits $RMS_{F_2}$ to `force_n`,
/// $\omega_H = (F/(\sqrt{\omega_L}\,RMS_{mx}))^{2/3}$.
pub fn ts2_omega_h_for_force(omega_l: f64, rms_mx: f64, force_n: f64) -> f64 {
    (force_n / (omega_l.sqrt() * rms_mx)).powf(2.0 / 3.0)
}

/// (3-32a) Position noise intensity: $R_1 = \tfrac34(\pi/\omega_C)\,RMS_y^2$.
pub fn position_noise_intensity(omega_c: f64, rms_y: f64) -> f64 {
    0.75 * PI / omega_c * rms_y * rms_y
}

/// (3-32b) Rate noise intensity: $R_2 = \omega_L\omega_C R_1$.
pub fn rate_noise_intensity(omega_l: f64, omega_c: f64, r1: f64) -> f64 {
    omega_l * omega_c * r1
}

/// (3-32c) Acceleration noise intensity: $R_3 = \omega_L^3\omega_C R_1$.
pub fn acceleration_noise_intensity(omega_l: f64, omega_c: f64, r1: f64) -> f64 {
    omega_l.powi(3) * omega_c * r1
}

/// (3-33) Frequencies where the position-level noise PSDs cross:
/// $(\omega_{12}, \omega_{13}, \omega_{23}) = (\sqrt{\omega_L\omega_C},\ (\omega_L^3\omega_C)^{1/4},\ \omega_L)$.
pub fn noise_crossovers(omega_l: f64, omega_c: f64) -> (f64, f64, f64) {
    (
        (omega_l * omega_c).sqrt(),
        (omega_l.powi(3) * omega_c).powf(0.25),
        omega_l,
    )
}

/// (2-3) Time after which constant external torques dominate sinusoidal internal ones:
/// $T_\mathrm{crit} = \frac{1}{\omega_i}\sqrt{2\,T_i/T_e}$ (s).
pub fn t_crit(omega_i: f64, torque_ratio: f64) -> f64 {
    (2.0 * torque_ratio).sqrt() / omega_i
}

/// Section 2 solar-torque bound $T_d < 2\,q\,A\,c$ (N·m).
pub fn solar_torque_bound(q: f64, area: f64, offset: f64) -> f64 {
    2.0 * q * area * offset
}

/// Test-signal, process-noise and measurement-noise intensities used by the
/// identification analyses. [`Intensities::table_3_2`] gives the report's values.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Intensities {
    /// $U_1$ ((N·m)²/Hz).
    pub u1: f64,
    /// $U_2$ ((N·m·s)²/Hz).
    pub u2: f64,
    /// $W_1$ ((N·m)²/Hz).
    pub w1: f64,
    /// $W_2$ ((N·m·s)²/Hz).
    pub w2: f64,
    /// $R_1$ (rad²/Hz or m²/Hz).
    pub r1: f64,
    /// $R_2$ ((rad/s)²/Hz or (m/s)²/Hz).
    pub r2: f64,
    /// $R_3$ ((rad/s²)²/Hz or (m/s²)²/Hz).
    pub r3: f64,
}

impl Intensities {
    /// The values printed in Table 3-2 ($W_2$ with the OCR resolution recorded in
    /// `assets/printed/table-3-2.toml`).
    pub fn table_3_2() -> Self {
        Intensities {
            u1: 4e-2,
            u2: 4.0,
            w1: 4e-4,
            w2: 4e-2,
            r1: 1e-14,
            r2: 2.5e-13,
            r3: 2.5e-15,
        }
    }

    /// Test-signal intensity $U_0$ of a test signal (at its own level).
    pub fn u(&self, ts: TestSignal) -> f64 {
        match ts {
            TestSignal::Ts1 => self.u1,
            TestSignal::Ts2 => self.u2,
        }
    }

    /// Process-noise intensity $W_0$ of a test signal (at its own level).
    pub fn w(&self, ts: TestSignal) -> f64 {
        match ts {
            TestSignal::Ts1 => self.w1,
            TestSignal::Ts2 => self.w2,
        }
    }

    /// Measurement-noise intensity $R_0$ of a measurement type (at its own level).
    pub fn r(&self, m: Measurement) -> f64 {
        match m {
            Measurement::Position => self.r1,
            Measurement::Rate => self.r2,
            Measurement::Acceleration => self.r3,
        }
    }

    /// Test-signal PSD at the torque level at frequency ω: $U_1$ or $U_2\omega^2$.
    pub fn u_at(&self, ts: TestSignal, omega: f64) -> f64 {
        match ts {
            TestSignal::Ts1 => self.u1,
            TestSignal::Ts2 => self.u2 * omega * omega,
        }
    }

    /// Process-noise PSD at the torque level at frequency ω: $W_1$ or $W_2\omega^2$.
    pub fn w_at(&self, ts: TestSignal, omega: f64) -> f64 {
        match ts {
            TestSignal::Ts1 => self.w1,
            TestSignal::Ts2 => self.w2 * omega * omega,
        }
    }

    /// Measurement-noise PSD reflected to the position level: $R_k/\omega^{2k}$.
    pub fn r_at_position_level(&self, m: Measurement, omega: f64) -> f64 {
        self.r(m) / omega.powi(2 * m.derivative_order() as i32)
    }

    /// $\sqrt{R/U}$ reflected to the position level (Figs 3-8..3-15):
    /// the square root of measurement-noise PSD over test-signal PSD, both at the
    /// position/torque level.
    pub fn noise_to_signal(&self, m: Measurement, ts: TestSignal, omega: f64) -> f64 {
        (self.r_at_position_level(m, omega) / self.u_at(ts, omega)).sqrt()
    }
}

/// A named curve over frequency.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Overlay {
    /// Name shown in the legend.
    pub name: String,
    /// Formula in report notation.
    pub formula: String,
    /// Values (absolute, not dB) on the grid.
    pub values: Vec<f64>,
    /// Whether the overlay belongs to Test Signal 2 (drawn in a second dash style).
    pub test_signal: Option<TestSignal>,
}

/// The two overlays of Figs 3-8, 3-9, 3-12..3-15: $\sqrt{R/U}$ for Test Signals 1 and 2
/// with the given measurement type, reflected to the position level.
pub fn test_signal_overlays(int: &Intensities, m: Measurement, omega: &[f64]) -> Vec<Overlay> {
    [TestSignal::Ts1, TestSignal::Ts2]
        .into_iter()
        .map(|ts| {
            let (rk, uk) = (
                format!("R{}", m.derivative_order() + 1),
                format!("U{}", if ts == TestSignal::Ts1 { 1 } else { 2 }),
            );
            let pow_r = 2 * m.derivative_order();
            let formula = match (ts, pow_r) {
                (TestSignal::Ts1, 0) => format!("sqrt({rk}/{uk})"),
                (TestSignal::Ts1, p) => format!("sqrt({rk}/({uk} w^{p}))"),
                (TestSignal::Ts2, p) => format!("sqrt({rk}/({uk} w^{}))", p + 2),
            };
            Overlay {
                name: format!("sqrt(R/U), {} ({} meas.)", ts.label(), m.as_str()),
                formula,
                values: omega.iter().map(|&w| int.noise_to_signal(m, ts, w)).collect(),
                test_signal: Some(ts),
            }
        })
        .collect()
}

/// The overlays of Figs 5-1, 5-2 (Test Signal 1, position measurements):
/// $\sqrt{R_1/U_1}$, $\sqrt{R_1/W_1}$ and $\sqrt{R_1/W_1}/2\zeta_0$ — the limits of
/// conditions (5-3)′ (Kalman filter negligible below the middle line) and (5-5)′
/// (high-gain filter above the top line).
pub fn process_noise_overlays(int: &Intensities, zeta0: f64, omega: &[f64]) -> Vec<Overlay> {
    let a = (int.r1 / int.u1).sqrt();
    let b = (int.r1 / int.w1).sqrt();
    let c = b / (2.0 * zeta0);
    vec![
        Overlay {
            name: "sqrt(R1/U1)".into(),
            formula: "sqrt(R1/U1)".into(),
            values: vec![a; omega.len()],
            test_signal: None,
        },
        Overlay {
            name: "sqrt(R1/W1), condition (5-3)'".into(),
            formula: "sqrt(R1/W1)".into(),
            values: vec![b; omega.len()],
            test_signal: None,
        },
        Overlay {
            name: format!("sqrt(R1/W1)/2zeta0 (zeta0 = {zeta0}), condition (5-5)'"),
            formula: "sqrt(R1/W1)/(2 zeta0)".into(),
            values: vec![c; omega.len()],
            test_signal: None,
        },
    ]
}

/// One row of the recomputed Table 3-2.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TableRow {
    /// Key into the printed values.
    pub id: String,
    /// Symbol.
    pub symbol: String,
    /// Equation.
    pub equation: String,
    /// Unit.
    pub unit: String,
    /// How acoss computes it (inputs are the report's values, including its rounded
    /// upstream results: the table follows the report's own chain).
    pub computation: String,
    /// Comparison with the printed value.
    pub comparison: Comparison,
    /// OCR remark from the asset, if any.
    pub ocr: Option<String>,
    /// Reason for a loose tolerance, if any.
    pub tol_reason: Option<String>,
}

/// Every Section 3 quantity, computed from [`SizingInputs`].
///
/// Each equation takes the report's stated inputs: $RMS_{mx} = 0.4$ kg·m (the Table 3-2
/// design constraint, not the unrounded 0.4057 of (3-24)), and for the noise chain the
/// rounded $R_1 = 10^{-14}$ the report carries into (3-32b,c). The values that the report
/// prints are compared at the printed digits.
pub fn table_3_2(inp: &SizingInputs, printed: &PrintedTable) -> Result<Vec<TableRow>, String> {
    let s = inp;
    let rms_f1 = ts1_force_rms(s.omega_l_rad_per_s, s.omega_h_rad_per_s, s.rms_mass_stroke_kg_m);
    let q1 = ts1_force_intensity(s.omega_l_rad_per_s, s.rms_mass_stroke_kg_m);
    let rms_t1 = paired_torque_rms(s.moment_arm_m, rms_f1);
    let u1 = paired_torque_intensity(s.moment_arm_m, q1);
    let u2 = ts2_intensity(s.omega_l_rad_per_s, u1);
    let r1 = position_noise_intensity(s.omega_c_rad_per_s, s.rms_position_error);
    let r1_report = printed.get("r1").map(|p| p.printed).unwrap_or(r1);
    let (w12, w13, w23) = noise_crossovers(s.omega_l_rad_per_s, s.omega_c_rad_per_s);
    let rows: Vec<(&str, f64, String)> = vec![
        (
            "mass_stroke_31",
            mass_stroke_product(s.disturbance_force_n, s.disturbance_omega_rad_per_s),
            format!("{} / {}^2", s.disturbance_force_n, s.disturbance_omega_rad_per_s),
        ),
        (
            "mass_stroke_10",
            mass_stroke_product(s.disturbance_force_n, s.disturbance_omega_low_rad_per_s),
            format!("{} / {}^2", s.disturbance_force_n, s.disturbance_omega_low_rad_per_s),
        ),
        (
            "rms_f1",
            rms_f1,
            format!(
                "sqrt({}^3 * {}) * {}",
                s.omega_l_rad_per_s, s.omega_h_rad_per_s, s.rms_mass_stroke_kg_m
            ),
        ),
        (
            "q1",
            q1,
            format!("3/4 * pi * {}^3 * {}^2", s.omega_l_rad_per_s, s.rms_mass_stroke_kg_m),
        ),
        ("rms_t1", rms_t1, format!("2 * {} * RMS_F1", s.moment_arm_m)),
        ("u1", u1, format!("(2 * {})^2 * Q_1", s.moment_arm_m)),
        (
            "rms_td1",
            actuator_error_rms(s.actuator_error_fraction, rms_t1),
            format!("{} * RMS_T1", s.actuator_error_fraction),
        ),
        (
            "w1",
            actuator_error_intensity(s.actuator_error_fraction, u1),
            format!("{}^2 * U_1", s.actuator_error_fraction),
        ),
        (
            "rms_f2",
            ts2_force_rms(s.omega_l_rad_per_s, s.omega_h_rad_per_s, rms_f1),
            format!("({} / {}) * RMS_F1", s.omega_h_rad_per_s, s.omega_l_rad_per_s),
        ),
        ("u2", u2, format!("U_1 / {}^2", s.omega_l_rad_per_s)),
        (
            "w2",
            actuator_error_intensity(s.actuator_error_fraction, u2),
            format!("{}^2 * U_2", s.actuator_error_fraction),
        ),
        (
            "omega_h_400n",
            ts2_omega_h_for_force(s.omega_l_rad_per_s, s.rms_mass_stroke_kg_m, s.ts2_force_limit_n),
            format!(
                "({} / (sqrt({}) * {}))^(2/3)",
                s.ts2_force_limit_n, s.omega_l_rad_per_s, s.rms_mass_stroke_kg_m
            ),
        ),
        (
            "r1",
            r1,
            format!("3/4 * pi / {} * ({:e})^2", s.omega_c_rad_per_s, s.rms_position_error),
        ),
        (
            "r2",
            rate_noise_intensity(s.omega_l_rad_per_s, s.omega_c_rad_per_s, r1_report),
            format!(
                "{} * {} * R_1 (R_1 = {r1_report:e} as the report carries it)",
                s.omega_l_rad_per_s, s.omega_c_rad_per_s
            ),
        ),
        (
            "r3",
            acceleration_noise_intensity(s.omega_l_rad_per_s, s.omega_c_rad_per_s, r1_report),
            format!(
                "{}^3 * {} * R_1 (R_1 = {r1_report:e})",
                s.omega_l_rad_per_s, s.omega_c_rad_per_s
            ),
        ),
        (
            "omega_12",
            w12,
            format!("sqrt({} * {})", s.omega_l_rad_per_s, s.omega_c_rad_per_s),
        ),
        (
            "omega_13",
            w13,
            format!("({}^3 * {})^(1/4)", s.omega_l_rad_per_s, s.omega_c_rad_per_s),
        ),
        ("omega_23", w23, format!("{}", s.omega_l_rad_per_s)),
        (
            "omega_s",
            2.0 * PI * s.sample_frequency_hz,
            format!("2 * pi * {}", s.sample_frequency_hz),
        ),
        (
            "throughput",
            s.operations_per_cycle * s.sample_frequency_hz,
            format!("{} * {}", s.operations_per_cycle, s.sample_frequency_hz),
        ),
        (
            "t_crit",
            t_crit(s.disturbance_omega_rad_per_s, s.torque_ratio),
            format!("sqrt(2 * {:e}) / {}", s.torque_ratio, s.disturbance_omega_rad_per_s),
        ),
        (
            "solar_torque",
            solar_torque_bound(s.solar_pressure_n_per_m2, s.solar_panel_area_m2, s.solar_offset_m),
            format!(
                "2 * {:e} * {} * {}",
                s.solar_pressure_n_per_m2, s.solar_panel_area_m2, s.solar_offset_m
            ),
        ),
    ];
    rows.into_iter()
        .map(|(id, value, computation)| {
            let p = printed
                .get(id)
                .ok_or_else(|| format!("printed value `{id}` missing from the Table 3-2 asset"))?;
            Ok(TableRow {
                id: id.to_string(),
                symbol: p.symbol.clone(),
                equation: p.equation.clone(),
                unit: p.unit.clone(),
                computation,
                comparison: compare(p, value),
                ocr: p.ocr.clone(),
                tol_reason: p.tol_reason.clone(),
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ts1_at_accel_equals_ts2_at_rate() {
        // Section 3: "results for Test Signal 1 and acceleration measurements are
        // identical to those for Test Signal 2 and rate measurements" (R3/U1 = R2/U2).
        let int = Intensities::table_3_2();
        for &w in &[0.1, 1.0, 37.0, 1000.0] {
            let a = int.noise_to_signal(Measurement::Acceleration, TestSignal::Ts1, w);
            let b = int.noise_to_signal(Measurement::Rate, TestSignal::Ts2, w);
            assert!((a / b - 1.0).abs() < 1e-12);
        }
    }

    #[test]
    fn position_level_noise_crosses_at_omega_12_and_13() {
        // (3-33): R2/ω² = R1 at ω12 = 5 r/s, R3/ω⁴ = R1 at ω13 = 0.707 r/s.
        let int = Intensities::table_3_2();
        let (w12, w13, _) = noise_crossovers(0.1, 250.0);
        let p = int.r_at_position_level(Measurement::Position, w12);
        assert!((int.r_at_position_level(Measurement::Rate, w12) / p - 1.0).abs() < 1e-12);
        assert!((int.r_at_position_level(Measurement::Acceleration, w13) / p - 1.0).abs() < 1e-12);
    }

    #[test]
    fn ts2_equals_ts1_at_omega_l() {
        // (3-31b): "noise intensity for Test Signal 2 is equal to that for Test Signal 1
        // at ω = ω_L and increases to a factor of (ω_H/ω_L)² = 10⁸ larger at ω = ω_H".
        let q1 = 4e-4;
        let q2 = ts2_intensity(0.1, q1);
        assert!((q2 * 0.1f64.powi(2) / q1 - 1.0).abs() < 1e-12);
        assert!((q2 * 1000f64.powi(2) / q1 / 1e8 - 1.0).abs() < 1e-12);
    }
}
