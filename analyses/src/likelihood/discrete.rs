//! Sampled modal forms: the block-diagonal (4-3) discretised mode by mode (4-5).

use super::{Discretization, LikelihoodError};
use crate::lti::discretize::{small_t, zoh};
use crate::model::{ModalModel, Mode, OutputKind};
use faer::Mat;

/// One sampled mode: $x_{k+1} = A_ix_k + B_iu_k$, $y_k = C_ix_k$ (2 states).
#[derive(Debug, Clone)]
pub struct ModeBlock {
    /// Mode id.
    pub id: u32,
    /// $A_i$ (2×2).
    pub a: Mat<f64>,
    /// $B_i$ (2×n_i).
    pub b: Mat<f64>,
    /// $C_i$ (n_o×2).
    pub c: Mat<f64>,
}

/// Samples one mode $\ddot q + 2\zeta\omega\dot q + \omega^2 q = b^Tu$, $y = c\,q$ (position) or
/// $c\,\dot q$ (rate); `c` is the output coefficient vector (the mode's `b` for ILAS).
pub fn sample_mode(
    mode: &Mode,
    c: &[f64],
    output: OutputKind,
    t: f64,
    disc: Discretization,
) -> Result<ModeBlock, LikelihoodError> {
    let (id, omega, zeta, b) = (mode.id, mode.omega_rad_per_s, mode.zeta, &mode.b);
    let f = Mat::from_fn(2, 2, |i, j| [[0.0, 1.0], [-omega * omega, -2.0 * zeta * omega]][i][j]);
    let g = Mat::from_fn(2, b.len(), |i, j| if i == 1 { b[j] } else { 0.0 });
    let (a, bd) = match disc {
        Discretization::Exact => zoh(&f, &g, t)?,
        Discretization::SmallT => small_t(&f, &g, t)?,
    };
    let col = match output {
        OutputKind::Position => 0,
        OutputKind::Rate => 1,
        OutputKind::Acceleration => {
            return Err(LikelihoodError::InvalidOption {
                field: "output",
                value: "acceleration".into(),
                reason: "the Kalman-filter likelihood is implemented for position and rate sensors (an accelerometer has a direct feedthrough)".into(),
            });
        }
    };
    // Spectral radius of the 2×2 A (the small-T form I + FT is unstable when ωT > 2ζ).
    let (tr, det) = (a[(0, 0)] + a[(1, 1)], a[(0, 0)] * a[(1, 1)] - a[(0, 1)] * a[(1, 0)]);
    let disc_ = tr * tr - 4.0 * det;
    let rho = if disc_ >= 0.0 {
        (0.5 * (tr.abs() + disc_.sqrt())).max((0.5 * (tr.abs() - disc_.sqrt())).abs())
    } else {
        det.abs().sqrt()
    };
    if rho.is_nan() || rho >= 1.0 {
        return Err(LikelihoodError::InvalidOption {
            field: "discretization",
            value: format!(
                "{} at T = {t} s",
                if disc == Discretization::SmallT {
                    "small-t"
                } else {
                    "exact"
                }
            ),
            reason: if disc == Discretization::SmallT {
                format!(
                    "mode {id} (ω = {} rad/s, ζ = {}) samples to an unstable A (spectral radius {rho:.6}); the small-T form I + FT needs ωT < 2ζ, use the exact ZOH or a shorter sample interval",
                    crate::fmt::short(omega, 6),
                    crate::fmt::short(zeta, 4)
                )
            } else {
                // The exact ZOH of a stable mode has radius e^(−ζωT) < 1; it rounds to 1
                // when ζωT is below the rounding of 1.
                format!(
                    "mode {id} (ω = {} rad/s, ζ = {}) decays by e^(−ζωT) = 1 − {} per sample, below the rounding of 1: raise the sample interval or the mode's ζω",
                    crate::fmt::short(omega, 6),
                    crate::fmt::short(zeta, 4),
                    crate::fmt::short(zeta * omega * t, 3)
                )
            },
        });
    }
    let cm = Mat::from_fn(c.len(), 2, |i, j| if j == col { c[i] } else { 0.0 });
    Ok(ModeBlock { id, a, b: bd, c: cm })
}

/// A sampled modal model.
#[derive(Debug, Clone)]
pub struct DiscreteModal {
    /// Mode blocks.
    pub blocks: Vec<ModeBlock>,
    /// Inputs.
    pub n_in: usize,
    /// Outputs.
    pub n_out: usize,
}

impl DiscreteModal {
    /// Samples every mode of `model` (the output kind is the model's first output's; the
    /// ILAS convention c = b applies).
    pub fn new(model: &ModalModel, t: f64, disc: Discretization) -> Result<Self, LikelihoodError> {
        let output = model.outputs.first().map(|o| o.kind).unwrap_or(OutputKind::Position);
        if model.outputs.iter().any(|o| o.kind != output) {
            return Err(LikelihoodError::InvalidModel(
                "all outputs must be of the same kind (position or rate)".into(),
            ));
        }
        let blocks = model
            .modes
            .iter()
            .map(|m| {
                let c: &[f64] = if model.ilas { &m.b } else { &m.c };
                sample_mode(m, c, output, t, disc)
            })
            .collect::<Result<_, _>>()?;
        Ok(DiscreteModal {
            blocks,
            n_in: model.n_inputs(),
            n_out: model.n_outputs(),
        })
    }

    /// Number of states.
    pub fn n_states(&self) -> usize {
        2 * self.blocks.len()
    }

    /// The block-diagonal $A$.
    pub fn a(&self) -> Mat<f64> {
        let n = self.n_states();
        let mut a = Mat::<f64>::zeros(n, n);
        for (k, bl) in self.blocks.iter().enumerate() {
            for i in 0..2 {
                for j in 0..2 {
                    a[(2 * k + i, 2 * k + j)] = bl.a[(i, j)];
                }
            }
        }
        a
    }

    /// The stacked $B$.
    pub fn b(&self) -> Mat<f64> {
        let n = self.n_states();
        Mat::from_fn(n, self.n_in, |i, j| self.blocks[i / 2].b[(i % 2, j)])
    }

    /// The concatenated $C$.
    pub fn c(&self) -> Mat<f64> {
        let n = self.n_states();
        Mat::from_fn(self.n_out, n, |i, j| self.blocks[j / 2].c[(i, j % 2)])
    }
}
