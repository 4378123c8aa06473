//! The identified parameters: per mode $\omega_i^2$, $2\zeta_i\omega_i$ and the influence
//! coefficients in the report's three structures (Cases 1–3 of "Exact Identification
//! Analysis Software", (5-26a)): the SISO product $c_ib_i$, the ILAS $b_i$ ($c_i = b_i$), or
//! non-ILAS $b_i$ and $c_i$ with the element of largest share eliminated (held at its
//! starting value, (5-41)), exactly as [`crate::ident::exact`] does.
//!
//! A rigid-body mode (ω = 0 and ζ = 0 in the starting model) keeps $\omega^2 = 2\zeta\omega = 0$
//! and has only its influence coefficients identified — the adaptation the report says
//! its program "could" take (Section 5, after (5-26): the stationary analysis "precludes
//! the identification of rigid-body input and output influence vectors"). Its information
//! grows faster than the record length; [`super::predict::predict_record`] predicts it.

use super::MleError;
use crate::ident::approx::choose_elimination;
use crate::ident::exact::{FreeKind, ParamId};
use crate::ident::{ParamKind, Structure};
use crate::model::{ModalModel, Mode};

/// Values of one mode of the identification model.
#[derive(Debug, Clone, PartialEq)]
pub struct ModeValues {
    /// Mode id.
    pub id: u32,
    /// $a_0 = \omega^2$.
    pub a0: f64,
    /// $a_1 = 2\zeta\omega$.
    pub a1: f64,
    /// $b$ (SISO: 1).
    pub b: Vec<f64>,
    /// $c$ (ILAS: $b$; SISO: $c_ib_i$).
    pub c: Vec<f64>,
}

/// Where a parameter lives.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Slot {
    /// $a_0$ of mode `k` (index in the model's mode list).
    A0(usize),
    /// $a_1$ of mode `k`.
    A1(usize),
    /// $b_l$ of mode `k` (ILAS: also $c_l$).
    B(usize, usize),
    /// $c_m$ of mode `k` (SISO: the product $cb$).
    C(usize, usize),
}

/// The parameterisation of an identification model.
#[derive(Debug, Clone)]
pub struct Layout {
    /// Structure (Case 1–3).
    pub structure: Structure,
    /// Inputs.
    pub n_in: usize,
    /// Outputs.
    pub n_out: usize,
    /// The starting (and fixed) values of every mode.
    pub base: Vec<ModeValues>,
    /// The free parameters, in order.
    pub slots: Vec<Slot>,
    /// Their ids.
    pub ids: Vec<ParamId>,
    /// The model the layout came from (channels, labels, provenance).
    pub source: ModalModel,
    /// Two or more rigid-body modes: the elements held to fix their mixing.
    pub rigid: Option<RigidHold>,
}

/// Two or more rigid-body modes share the root $s = 0$, so only
/// $D = \sum_i c_ib_i^T$ is identifiable: any invertible $M$ gives the same response with
/// $B' = BM$, $C' = CM^{-T}$ (ILAS: any orthogonal $M$). The layout holds, for the $r$
/// rigid-body modes, the $r\times r$ block of $B$ at the input rows chosen by pivoting
/// (non-ILAS, $r^2$ elements, so $r(n_i + n_o - r)$ stay free: the dimension of rank-$r$
/// $n_o\times n_i$ matrices), or its strictly upper triangle (ILAS, $r(r-1)/2$ elements).
/// With one rigid-body mode the report's elimination (5-41) applies as to any mode.
#[derive(Debug, Clone, PartialEq)]
pub struct RigidHold {
    /// Indices of the rigid-body modes in the model's mode list.
    pub modes: Vec<usize>,
    /// The input rows of the held block, in pivot order.
    pub rows: Vec<usize>,
}

/// Rows of `b` (n_i × r, column-major per mode) by partial pivoting: for each column the
/// unused row of largest residual after eliminating the previous pivots; `None` when the
/// block is singular (the rigid-body modes' b are linearly dependent).
fn pivot_rows(cols: &[Vec<f64>]) -> Option<Vec<usize>> {
    let mut work: Vec<Vec<f64>> = cols.to_vec();
    let ni = work.first().map_or(0, |c| c.len());
    let scale = work.iter().flatten().fold(0.0f64, |a, x| a.max(x.abs()));
    let mut rows = Vec::new();
    for j in 0..work.len() {
        let (l, v) =
            (0..ni)
                .filter(|l| !rows.contains(l))
                .map(|l| (l, work[j][l]))
                .fold(
                    (usize::MAX, 0.0f64),
                    |a, (l, v)| if v.abs() > a.1.abs() { (l, v) } else { a },
                );
        if l == usize::MAX || v.abs() <= 1e-12 * scale {
            return None;
        }
        let pivot = work[j].clone();
        for col in work.iter_mut().skip(j + 1) {
            let f = col[l] / v;
            for (x, p) in col.iter_mut().zip(&pivot) {
                *x -= f * p;
            }
        }
        rows.push(l);
    }
    Some(rows)
}

impl Layout {
    /// The parameters of `model` (its values are the start), those of kinds in `free`
    /// (all when `None`), of the modes `modes` (all when `None`).
    pub fn new(model: &ModalModel, free: Option<&[FreeKind]>, modes: Option<&[u32]>) -> Result<Self, MleError> {
        if model.modes.is_empty() {
            return Err(MleError::InvalidModel("the identification model has no modes".into()));
        }
        let structure = Structure::of(model);
        let (n_in, n_out) = (model.n_inputs(), model.n_outputs());
        let is_free = |k: FreeKind| free.is_none_or(|f| f.contains(&k));
        let rigid_modes: Vec<usize> = (0..model.modes.len())
            .filter(|&k| model.modes[k].omega_rad_per_s == 0.0 && model.modes[k].zeta == 0.0)
            .collect();
        let rigid = if rigid_modes.len() >= 2 {
            let r = rigid_modes.len();
            if structure == Structure::Siso {
                return Err(MleError::InvalidModel(format!(
                    "{r} rigid-body modes in a single-input single-output model: only the sum of their products cb is identifiable; keep one rigid-body mode"
                )));
            }
            let cols: Vec<Vec<f64>> = rigid_modes.iter().map(|&k| model.modes[k].b.clone()).collect();
            let rows = if r <= n_in { pivot_rows(&cols) } else { None };
            let Some(rows) = rows else {
                return Err(MleError::InvalidModel(format!(
                    "{r} rigid-body modes (ids {}) with {n_in} inputs: their b vectors must be linearly independent (several modes at the same root s = 0 are identifiable only through Σ c bᵀ; keep at most as many rigid-body modes as independent input directions)",
                    rigid_modes
                        .iter()
                        .map(|&k| model.modes[k].id.to_string())
                        .collect::<Vec<_>>()
                        .join(", ")
                )));
            };
            Some(RigidHold {
                modes: rigid_modes.clone(),
                rows,
            })
        } else {
            None
        };
        // Elements held for the rigid group: (mode index, input row).
        let held_rigid = |k: usize, l: usize| -> bool {
            rigid.as_ref().is_some_and(|h| {
                h.modes.iter().position(|&m| m == k).is_some_and(|i| {
                    h.rows.iter().position(|&r| r == l).is_some_and(|j| match structure {
                        Structure::Ilas => j < i,
                        _ => true,
                    })
                })
            })
        };
        let mut base = Vec::new();
        let mut slots = Vec::new();
        let mut ids = Vec::new();
        for (k, m) in model.modes.iter().enumerate() {
            let is_rigid = m.omega_rad_per_s == 0.0 && m.zeta == 0.0;
            if !(is_rigid || (m.omega_rad_per_s > 0.0 && m.zeta > 0.0)) {
                return Err(MleError::InvalidModel(format!(
                    "mode {}: ω = {} rad/s, ζ = {}: an identified mode needs ω > 0 and ζ > 0, or ω = 0 and ζ = 0 (a rigid-body mode: its b and c are identified, ω and ζ held at 0)",
                    m.id, m.omega_rad_per_s, m.zeta
                )));
            }
            if structure == Structure::Siso && m.b[0] == 0.0 {
                return Err(MleError::InvalidModel(format!(
                    "mode {}: b = 0: the input does not drive this mode, its product cb cannot be identified (remove the mode or start it with b ≠ 0)",
                    m.id
                )));
            }
            let (b, c) = match structure {
                Structure::Siso => (vec![1.0], vec![m.c[0] * m.b[0]]),
                Structure::Ilas => (m.b.clone(), m.b.clone()),
                Structure::NonIlas => (m.b.clone(), m.c.clone()),
            };
            base.push(ModeValues {
                id: m.id,
                a0: m.omega_rad_per_s.powi(2),
                a1: m.two_zeta_omega(),
                b,
                c,
            });
            if modes.is_some_and(|ids| !ids.contains(&m.id)) {
                continue;
            }
            let mut push = |s: Slot, kind: ParamKind| {
                slots.push(s);
                ids.push(ParamId { mode: m.id, kind });
            };
            if is_free(FreeKind::Omega2) && !is_rigid {
                push(Slot::A0(k), ParamKind::Omega2);
            }
            if is_free(FreeKind::TwoZetaOmega) && !is_rigid {
                push(Slot::A1(k), ParamKind::TwoZetaOmega);
            }
            if is_free(FreeKind::Influence) {
                match structure {
                    Structure::Siso => push(Slot::C(k, 0), ParamKind::Cb),
                    Structure::Ilas => (0..n_in)
                        .filter(|&l| !held_rigid(k, l))
                        .for_each(|l| push(Slot::B(k, l), ParamKind::B(l))),
                    Structure::NonIlas if rigid.as_ref().is_some_and(|h| h.modes.contains(&k)) => {
                        for l in (0..n_in).filter(|&l| !held_rigid(k, l)) {
                            push(Slot::B(k, l), ParamKind::B(l));
                        }
                        for j in 0..n_out {
                            push(Slot::C(k, j), ParamKind::C(j));
                        }
                    }
                    Structure::NonIlas => {
                        let elim = choose_elimination(&m.b, &m.c).kind;
                        for l in 0..n_in {
                            if elim != ParamKind::B(l) {
                                push(Slot::B(k, l), ParamKind::B(l));
                            }
                        }
                        for j in 0..n_out {
                            if elim != ParamKind::C(j) {
                                push(Slot::C(k, j), ParamKind::C(j));
                            }
                        }
                    }
                }
            }
        }
        if slots.is_empty() {
            return Err(MleError::InvalidModel(
                "no parameter is free (check --free and --modes)".into(),
            ));
        }
        Ok(Layout {
            structure,
            n_in,
            n_out,
            base,
            slots,
            ids,
            source: model.clone(),
            rigid,
        })
    }

    /// Number of free parameters.
    pub fn n_params(&self) -> usize {
        self.slots.len()
    }

    /// The starting values of the free parameters.
    pub fn start(&self) -> Vec<f64> {
        self.slots.iter().map(|s| self.get(&self.base, *s)).collect()
    }

    fn get(&self, v: &[ModeValues], s: Slot) -> f64 {
        match s {
            Slot::A0(k) => v[k].a0,
            Slot::A1(k) => v[k].a1,
            Slot::B(k, l) => v[k].b[l],
            Slot::C(k, j) => v[k].c[j],
        }
    }

    /// The mode values at $\alpha$.
    pub fn values(&self, alpha: &[f64]) -> Vec<ModeValues> {
        let mut v = self.base.clone();
        for (s, &x) in self.slots.iter().zip(alpha) {
            match *s {
                Slot::A0(k) => v[k].a0 = x,
                Slot::A1(k) => v[k].a1 = x,
                Slot::B(k, l) => {
                    v[k].b[l] = x;
                    if self.structure == Structure::Ilas {
                        v[k].c[l] = x;
                    }
                }
                Slot::C(k, j) => v[k].c[j] = x,
            }
        }
        v
    }

    /// Whether $\alpha$ describes a stable model ($\omega^2 > 0$, $2\zeta\omega > 0$, finite).
    pub fn in_domain(&self, alpha: &[f64]) -> bool {
        alpha.iter().all(|x| x.is_finite())
            && self
                .slots
                .iter()
                .zip(alpha)
                .all(|(s, &x)| !matches!(s, Slot::A0(_) | Slot::A1(_)) || x > 0.0)
    }

    /// The identification model at $\alpha$ as a [`ModalModel`] (SISO products go to $c$,
    /// with the original $b$ sign kept: $b = \pm1$ scaled back to the start's $|b|$).
    pub fn model(&self, alpha: &[f64]) -> ModalModel {
        let v = self.values(alpha);
        let mut out = self.source.clone();
        for (m, x) in out.modes.iter_mut().zip(&v) {
            let omega = x.a0.max(0.0).sqrt();
            let (omega, zeta) = (omega, if omega > 0.0 { x.a1 / (2.0 * omega) } else { 0.0 });
            *m = Mode {
                omega_rad_per_s: omega,
                zeta,
                b: match self.structure {
                    Structure::Siso => m.b.clone(),
                    _ => x.b.clone(),
                },
                c: match self.structure {
                    Structure::Siso => vec![x.c[0] / m.b[0]],
                    _ => x.c.clone(),
                },
                ..m.clone()
            };
        }
        out
    }
}
