//! Seeded synthetic modal models of any size, for tests, benchmarks and examples.
//!
//! # Purpose
//! A structure of the user's kind without the user's file: `n` lightly damped modes
//! log-spaced in frequency, random input and output influence coefficients, `m` inputs
//! and `p` outputs. The same [`SyntheticSpec`] gives the same model on every machine
//! (ChaCha8 seeded by `seed`), so the size-robustness tests, the 500-mode benchmarks and
//! the README examples share one generator.
//!
//! # Model
//! $\omega_i = \omega_{\min} (\omega_{\max}/\omega_{\min})^{(i-1)/(n-1)}$, $\zeta_i = \zeta$,
//! $b_{ij}, c_{ik} \sim \mathcal N(0, s^2)$ with $s$ chosen so that the peak gains
//! $|c_i||b_i|/(2\zeta\omega_i^2)$ are of the order of those of the ACOSS-16 advanced model
//! (Tables 6-3/6-4: $|b|, |c| \sim 10^{-3}$ at $\omega \sim 1..100$ rad/s).
//! Inputs are torques `u1..um` in N·m, outputs positions `y1..yp` in m (or the
//! [`OutputKind`] asked for).

use crate::model::{InputChannel, ModalModel, Mode, OutputChannel, OutputKind, Provenance};
use crate::random::normal_pair;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// What synthetic model to make.
#[derive(Debug, Clone, PartialEq)]
pub struct SyntheticSpec {
    /// Number of modes $n \ge 1$.
    pub n_modes: usize,
    /// Number of inputs $m \ge 1$.
    pub n_inputs: usize,
    /// Number of outputs $p \ge 1$.
    pub n_outputs: usize,
    /// Lowest and highest modal frequency in rad/s.
    pub omega_range_rad_per_s: (f64, f64),
    /// Damping ratio of every mode.
    pub zeta: f64,
    /// What the sensors measure.
    pub output_kind: OutputKind,
    /// Seed of the influence coefficients.
    pub seed: u64,
}

impl SyntheticSpec {
    /// `n` modes between 1 and 100 rad/s at ζ = 0.005 (the report's damping), `m` inputs,
    /// `p` position outputs, seed 1.
    pub fn new(n_modes: usize, n_inputs: usize, n_outputs: usize) -> Self {
        SyntheticSpec {
            n_modes,
            n_inputs,
            n_outputs,
            omega_range_rad_per_s: (1.0, 100.0),
            zeta: 0.005,
            output_kind: OutputKind::Position,
            seed: 1,
        }
    }

    /// With another seed.
    pub fn seed(mut self, seed: u64) -> Self {
        self.seed = seed;
        self
    }

    /// With another frequency range.
    pub fn omega_range(mut self, lo: f64, hi: f64) -> Self {
        self.omega_range_rad_per_s = (lo, hi);
        self
    }

    /// The model's name, e.g. `synthetic-500m-6x6-s1`.
    pub fn name(&self) -> String {
        format!(
            "synthetic-{}m-{}x{}-s{}",
            self.n_modes, self.n_outputs, self.n_inputs, self.seed
        )
    }
}

/// Builds the model of `spec`.
///
/// # Panics
/// Never for `n_modes, n_inputs, n_outputs ≥ 1` and a finite positive frequency range;
/// sizes of 0 give a model with no modes or channels, which [`ModalModel::parse`] would
/// refuse (use it only with sizes ≥ 1).
pub fn modal_model(spec: &SyntheticSpec) -> ModalModel {
    let mut rng = ChaCha8Rng::seed_from_u64(spec.seed);
    let mut normals = Vec::new();
    let mut draw = move || {
        if normals.is_empty() {
            let (a, b) = normal_pair(&mut rng);
            normals.push(a);
            normals.push(b);
        }
        normals.pop().unwrap_or(0.0)
    };
    let (lo, hi) = spec.omega_range_rad_per_s;
    let n = spec.n_modes;
    // |b| ~ |c| ~ 3e-3 per channel at the geometric-mean frequency, scaled with ω so that
    // the peaks keep the same order over the band (peak ∝ |b||c|/ω²).
    let s0 = 3.0e-3;
    let w_mid = (lo * hi).sqrt();
    let modes = (0..n)
        .map(|i| {
            let t = if n > 1 { i as f64 / (n - 1) as f64 } else { 0.0 };
            let w = lo * (hi / lo).powf(t);
            let s = s0 * (w / w_mid).sqrt();
            Mode {
                id: (i + 1) as u32,
                omega_rad_per_s: w,
                zeta: spec.zeta,
                b: (0..spec.n_inputs).map(|_| s * draw()).collect(),
                c: (0..spec.n_outputs).map(|_| s * draw()).collect(),
                label: None,
                isolator: false,
                source: Some(format!("synthetic (seed {})", spec.seed)),
                note: None,
                printed_b_mag: None,
                printed_c_mag: None,
            }
        })
        .collect();
    ModalModel {
        name: spec.name(),
        title: format!(
            "Synthetic structure: {n} modes at ζ = {} between {lo} and {hi} rad/s, {} inputs, {} outputs, seed {}",
            spec.zeta, spec.n_inputs, spec.n_outputs, spec.seed
        ),
        ilas: false,
        provenance: Provenance {
            document: "acoss synthetic model (acoss_analyses::synthetic)".into(),
            seed: String::new(),
            tables: Vec::new(),
            notes: vec!["random influence coefficients from a seeded ChaCha8 generator".into()],
        },
        inputs: (0..spec.n_inputs)
            .map(|j| InputChannel {
                name: format!("u{}", j + 1),
                unit: "N·m".into(),
                description: format!("torque actuator {}", j + 1),
            })
            .collect(),
        outputs: (0..spec.n_outputs)
            .map(|k| OutputChannel {
                name: format!("y{}", k + 1),
                unit: match spec.output_kind {
                    OutputKind::Position => "m",
                    OutputKind::Rate => "m/s",
                    OutputKind::Acceleration => "m/s²",
                }
                .into(),
                kind: spec.output_kind,
                description: format!("sensor {}", k + 1),
            })
            .collect(),
        modes,
        groups: Vec::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::ModelFormat;

    #[test]
    fn same_seed_same_model_and_round_trip_through_toml() {
        let spec = SyntheticSpec::new(7, 2, 3).seed(5);
        let a = modal_model(&spec);
        let b = modal_model(&spec);
        assert_eq!(a, b);
        assert_ne!(a, modal_model(&spec.clone().seed(6)));
        assert_eq!(a.n_modes(), 7);
        assert_eq!(a.n_inputs(), 2);
        assert_eq!(a.n_outputs(), 3);
        let w: Vec<f64> = a.modes.iter().map(|m| m.omega_rad_per_s).collect();
        assert!((w[0] - 1.0).abs() < 1e-15 && (w[6] - 100.0).abs() < 1e-12);
        assert!(w.windows(2).all(|p| p[1] > p[0]));
        let text = a.to_toml_string();
        let back = ModalModel::parse(&text, ModelFormat::Toml).expect("synthetic model parses back");
        assert_eq!(back, a);
    }

    #[test]
    fn one_mode_model_is_valid() {
        let m = modal_model(&SyntheticSpec::new(1, 1, 1));
        assert_eq!(m.modes[0].omega_rad_per_s, 1.0);
        ModalModel::parse(&m.to_toml_string(), ModelFormat::Toml).expect("parses");
    }
}
