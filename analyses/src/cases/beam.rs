//! # The CASES boom stand-in: 3-D Euler–Bernoulli frame model
//!
//! **Purpose.** The CASES finite-element model (663 grid points, 2050 beam elements,
//! seed `002`, "finite-element model of the CASES configuration") is not public. This
//! module builds a documented stand-in: a straight boom of length $L$ along $+z$ from a
//! large rigid base (the orbiter), with lumped tip-plate and mid-boom masses, assembled
//! from standard two-node 3-D frame elements (axial, torsion, bending in $x$–$z$ and
//! $y$–$z$, consistent mass), and solves the generalized symmetric eigenproblem
//!
//! $$ K\phi = \omega^2 M\phi,\qquad \phi^\mathsf{T}M\phi = 1 $$
//!
//! by a Cholesky reduction $M = LL^\mathsf{T}$, $\tilde K = L^{-1}KL^{-\mathsf{T}}$ and the
//! symmetric eigendecomposition of $\tilde K$ (faer).
//!
//! **Degrees of freedom.** Node $n$ (node 0 is the base, node $N$ the tip) carries
//! $(u_x, u_y, u_z, \theta_x, \theta_y, \theta_z)$ at indices $6n..6n+6$. Bending "in X"
//! (deflection $u_x$, slope $du_x/dz = \theta_y$) uses `ei_bending_x_n_m2`; bending "in Y"
//! (deflection $u_y$, slope $du_y/dz = -\theta_x$) uses `ei_bending_y_n_m2`.
//!
//! **Free–free.** The base is a free rigid body with the orbiter's mass and inertia, so
//! the model has the six rigid-body modes of the paper's simulator ("6 rigid body, 8 flex
//! modes") at zero frequency.
//!
//! **Errors.** Non-positive or non-finite parameters give [`CasesError::InvalidParameter`].

use super::CasesError;
use faer::{Mat, Side};
use serde::{Deserialize, Serialize};

/// Section properties and lumped masses of the boom stand-in (SI units).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoomParams {
    /// Boom length $L$ (m).
    pub length_m: f64,
    /// Number of frame elements along the boom.
    pub n_elements: usize,
    /// Mass per unit length $m$ (kg/m).
    pub mass_per_length_kg_per_m: f64,
    /// Polar mass moment of inertia per unit length $i_p$ (kg·m²/m).
    pub polar_inertia_per_length_kg_m: f64,
    /// Bending stiffness for deflection in $x$ (N·m²).
    pub ei_bending_x_n_m2: f64,
    /// Bending stiffness for deflection in $y$ (N·m²).
    pub ei_bending_y_n_m2: f64,
    /// Torsional stiffness $GJ$ (N·m²).
    pub gj_n_m2: f64,
    /// Axial stiffness $EA$ (N).
    pub ea_n: f64,
    /// Tip-plate mass (kg).
    pub tip_mass_kg: f64,
    /// Tip-plate moments of inertia about $x$, $y$, $z$ through the tip node (kg·m²).
    pub tip_inertia_kg_m2: [f64; 3],
    /// Mid-boom assembly mass (kg), lumped at the node nearest $L/2$.
    pub mid_mass_kg: f64,
    /// Base (orbiter) mass (kg).
    pub base_mass_kg: f64,
    /// Base (orbiter) moments of inertia about $x$, $y$, $z$ through the boom root (kg·m²).
    pub base_inertia_kg_m2: [f64; 3],
}

impl BoomParams {
    /// Checks every parameter is finite and positive.
    pub fn validate(&self) -> Result<(), CasesError> {
        let scalars = [
            ("length_m", self.length_m),
            ("mass_per_length_kg_per_m", self.mass_per_length_kg_per_m),
            ("polar_inertia_per_length_kg_m", self.polar_inertia_per_length_kg_m),
            ("ei_bending_x_n_m2", self.ei_bending_x_n_m2),
            ("ei_bending_y_n_m2", self.ei_bending_y_n_m2),
            ("gj_n_m2", self.gj_n_m2),
            ("ea_n", self.ea_n),
            ("tip_mass_kg", self.tip_mass_kg),
            ("mid_mass_kg", self.mid_mass_kg),
            ("base_mass_kg", self.base_mass_kg),
        ];
        for (field, v) in scalars
            .into_iter()
            .chain(self.tip_inertia_kg_m2.iter().map(|&v| ("tip_inertia_kg_m2", v)))
            .chain(self.base_inertia_kg_m2.iter().map(|&v| ("base_inertia_kg_m2", v)))
        {
            if !v.is_finite() || v <= 0.0 {
                return Err(CasesError::InvalidParameter {
                    field: field.to_string(),
                    value: v.to_string(),
                    reason: "must be finite and > 0".into(),
                });
            }
        }
        if self.n_elements < 4 || self.n_elements > 400 {
            return Err(CasesError::InvalidParameter {
                field: "n_elements".into(),
                value: self.n_elements.to_string(),
                reason: "must be in 4..=400".into(),
            });
        }
        Ok(())
    }

    /// Number of nodes (base node 0 to tip node `n_elements`).
    pub fn n_nodes(&self) -> usize {
        self.n_elements + 1
    }

    /// Node index of the mid-boom assembly.
    pub fn mid_node(&self) -> usize {
        self.n_elements.div_ceil(2)
    }

    /// $z$ coordinate of node `n` (m).
    pub fn node_z_m(&self, n: usize) -> f64 {
        self.length_m * n as f64 / self.n_elements as f64
    }
}

/// What a mode does (from the DOF family that carries its kinetic energy).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ModeKind {
    /// Rigid-body mode (zero frequency).
    Rigid,
    /// Bending with deflection in $x$ ($u_x$, $\theta_y$).
    BendingX,
    /// Bending with deflection in $y$ ($u_y$, $\theta_x$).
    BendingY,
    /// Torsion about $z$.
    Torsion,
    /// Axial ($u_z$).
    Axial,
}

impl ModeKind {
    /// Short description as in the paper's table ("Bending Y").
    pub fn label(self) -> &'static str {
        match self {
            ModeKind::Rigid => "Rigid Body",
            ModeKind::BendingX => "Bending X",
            ModeKind::BendingY => "Bending Y",
            ModeKind::Torsion => "Torsion Z",
            ModeKind::Axial => "Axial Z",
        }
    }
}

/// One mode of the beam model.
#[derive(Debug, Clone)]
pub struct BeamMode {
    /// Frequency (Hz); 0 for rigid-body modes.
    pub freq_hz: f64,
    /// Kind.
    pub kind: ModeKind,
    /// Order within its kind (1 = first bending Y, ...); 0 for rigid modes.
    pub order: usize,
    /// Mass-normalised shape over all DOFs ($\phi^\mathsf{T}M\phi = 1$).
    pub shape: Vec<f64>,
}

impl BeamMode {
    /// "1st Bending Y" style label.
    pub fn description(&self) -> String {
        if self.kind == ModeKind::Rigid {
            return "Rigid Body".into();
        }
        let suffix = match self.order {
            1 => "st",
            2 => "nd",
            3 => "rd",
            _ => "th",
        };
        format!("{}{} {}", self.order, suffix, self.kind.label())
    }
}

/// Assembled matrices and modes.
#[derive(Debug, Clone)]
pub struct BeamModel {
    /// The parameters.
    pub params: BoomParams,
    /// Stiffness matrix ($6(N+1)$ square).
    pub k: Mat<f64>,
    /// Mass matrix.
    pub m: Mat<f64>,
    /// Modes in increasing frequency; the first six are rigid.
    pub modes: Vec<BeamMode>,
}

fn add_block(g: &mut Mat<f64>, dofs: &[usize], e: &[f64], scale: f64) {
    let n = dofs.len();
    for (i, &di) in dofs.iter().enumerate() {
        for (j, &dj) in dofs.iter().enumerate() {
            g[(di, dj)] += scale * e[i * n + j];
        }
    }
}

/// Hermite beam stiffness (without $EI/h^3$) and consistent mass (without $mh/420$) for
/// $(w_1, w_1', w_2, w_2')$.
fn hermite(h: f64) -> ([f64; 16], [f64; 16]) {
    let h2 = h * h;
    let k = [
        12.0,
        6.0 * h,
        -12.0,
        6.0 * h,
        6.0 * h,
        4.0 * h2,
        -6.0 * h,
        2.0 * h2,
        -12.0,
        -6.0 * h,
        12.0,
        -6.0 * h,
        6.0 * h,
        2.0 * h2,
        -6.0 * h,
        4.0 * h2,
    ];
    let m = [
        156.0,
        22.0 * h,
        54.0,
        -13.0 * h,
        22.0 * h,
        4.0 * h2,
        13.0 * h,
        -3.0 * h2,
        54.0,
        13.0 * h,
        156.0,
        -22.0 * h,
        -13.0 * h,
        -3.0 * h2,
        -22.0 * h,
        4.0 * h2,
    ];
    (k, m)
}

/// Assembles $K$ and $M$.
pub fn assemble(p: &BoomParams) -> Result<(Mat<f64>, Mat<f64>), CasesError> {
    p.validate()?;
    let nn = p.n_nodes();
    let nd = 6 * nn;
    let mut k = Mat::<f64>::zeros(nd, nd);
    let mut m = Mat::<f64>::zeros(nd, nd);
    let h = p.length_m / p.n_elements as f64;
    let (kb, mb) = hermite(h);
    // Bending in y: w = u_y, w' = -theta_x; flip the signs of rows/columns 1 and 3.
    let flip = [1.0, -1.0, 1.0, -1.0];
    let kb_y: Vec<f64> = (0..16).map(|ij| kb[ij] * flip[ij / 4] * flip[ij % 4]).collect();
    let mb_y: Vec<f64> = (0..16).map(|ij| mb[ij] * flip[ij / 4] * flip[ij % 4]).collect();
    let two = [1.0, -1.0, -1.0, 1.0];
    let two_m = [2.0, 1.0, 1.0, 2.0];
    let ml = p.mass_per_length_kg_per_m;
    for e in 0..p.n_elements {
        let (a, b) = (6 * e, 6 * (e + 1));
        // Bending in x: (u_x, theta_y).
        let dx = [a, a + 4, b, b + 4];
        add_block(&mut k, &dx, &kb, p.ei_bending_x_n_m2 / h.powi(3));
        add_block(&mut m, &dx, &mb, ml * h / 420.0);
        // Bending in y: (u_y, theta_x).
        let dy = [a + 1, a + 3, b + 1, b + 3];
        add_block(&mut k, &dy, &kb_y, p.ei_bending_y_n_m2 / h.powi(3));
        add_block(&mut m, &dy, &mb_y, ml * h / 420.0);
        // Axial.
        add_block(&mut k, &[a + 2, b + 2], &two, p.ea_n / h);
        add_block(&mut m, &[a + 2, b + 2], &two_m, ml * h / 6.0);
        // Torsion.
        add_block(&mut k, &[a + 5, b + 5], &two, p.gj_n_m2 / h);
        add_block(
            &mut m,
            &[a + 5, b + 5],
            &two_m,
            p.polar_inertia_per_length_kg_m * h / 6.0,
        );
    }
    let lump = |m: &mut Mat<f64>, node: usize, mass: f64, inertia: [f64; 3]| {
        for d in 0..3 {
            m[(6 * node + d, 6 * node + d)] += mass;
            m[(6 * node + 3 + d, 6 * node + 3 + d)] += inertia[d];
        }
    };
    lump(&mut m, 0, p.base_mass_kg, p.base_inertia_kg_m2);
    lump(&mut m, nn - 1, p.tip_mass_kg, p.tip_inertia_kg_m2);
    lump(&mut m, p.mid_node(), p.mid_mass_kg, [0.0; 3]);
    Ok((k, m))
}

/// Kinetic-energy fraction of a mass-normalised shape in each DOF family
/// (bending X, bending Y, axial, torsion).
fn family_fractions(m: &Mat<f64>, phi: &[f64]) -> [f64; 4] {
    let fam = |d: usize| match d % 6 {
        0 | 4 => 0,
        1 | 3 => 1,
        2 => 2,
        _ => 3,
    };
    let n = phi.len();
    let mut out = [0.0; 4];
    for i in 0..n {
        let mut row = 0.0;
        for j in 0..n {
            if fam(j) == fam(i) {
                row += m[(i, j)] * phi[j];
            }
        }
        out[fam(i)] += phi[i] * row;
    }
    let s: f64 = out.iter().sum();
    out.map(|v| v / s)
}

/// The six exact rigid-body motions (translations along and rotations about the global
/// axes through the boom root), $M$-orthonormalised.
fn rigid_modes(p: &BoomParams, m: &Mat<f64>) -> Result<Vec<Vec<f64>>, CasesError> {
    let nn = p.n_nodes();
    let nd = 6 * nn;
    let r = Mat::from_fn(nd, 6, |i, j| {
        let (n, d) = (i / 6, i % 6);
        let z = p.node_z_m(n);
        match j {
            0..=2 => (d == j) as u8 as f64,
            // Rotation θ about axis a: u = θ × (0, 0, z), rotations = e_a.
            3 => match d {
                1 => -z,
                3 => 1.0,
                _ => 0.0,
            },
            4 => match d {
                0 => z,
                4 => 1.0,
                _ => 0.0,
            },
            _ => (d == 5) as u8 as f64,
        }
    });
    let g = r.transpose() * m * &r;
    let llt = g
        .llt(Side::Lower)
        .map_err(|_| CasesError::Numerical("rigid-body mass matrix is not positive definite".into()))?;
    // Φ = R L^{-T}: Φᵀ M Φ = L^{-1} G L^{-T} = I.
    let mut phit = r.transpose().to_owned();
    llt.L().solve_lower_triangular_in_place(phit.as_mut());
    Ok((0..6).map(|j| (0..nd).map(|i| phit[(j, i)]).collect()).collect())
}

/// Assembles and solves the model, returning the lowest `n_modes` modes (6 rigid first).
pub fn solve(p: &BoomParams, n_modes: usize) -> Result<BeamModel, CasesError> {
    let (k, m) = assemble(p)?;
    let nd = k.nrows();
    let n_modes = n_modes.min(nd);
    // Equilibrated Cholesky reduction (the base's 1e5 kg / 1e6 kg·m² next to 0.05 kg
    // boom elements): crate::linalg::geneig.
    let (s, phi) =
        crate::linalg::geneig::sym_def_eigen(k.as_ref(), m.as_ref(), n_modes).map_err(CasesError::Numerical)?;
    let lam_max = s[nd - 1].abs().max(1.0);
    let rigid = rigid_modes(p, &m)?;
    let mut counts = [0usize; 4];
    let mut modes = Vec::with_capacity(n_modes);
    for j in 0..n_modes {
        let lam = s[j];
        let shape: Vec<f64> = (0..nd).map(|i| phi[(i, j)]).collect();
        if j < 6 {
            if lam.abs() > 1e-9 * lam_max {
                return Err(CasesError::Numerical(format!(
                    "expected six rigid-body modes; eigenvalue {j} is {lam:.3e}"
                )));
            }
            // The computed null-space vectors carry rounding of order eps·λ_max; use the
            // exact rigid-body motions instead (below).
            modes.push(BeamMode {
                freq_hz: 0.0,
                kind: ModeKind::Rigid,
                order: 0,
                shape: rigid[j].clone(),
            });
            continue;
        }
        let fr = family_fractions(&m, &shape);
        let (fam, _) = fr
            .iter()
            .enumerate()
            .fold((0, -1.0), |acc, (i, &v)| if v > acc.1 { (i, v) } else { acc });
        counts[fam] += 1;
        let kind = [
            ModeKind::BendingX,
            ModeKind::BendingY,
            ModeKind::Axial,
            ModeKind::Torsion,
        ][fam];
        modes.push(BeamMode {
            freq_hz: lam.max(0.0).sqrt() / (2.0 * std::f64::consts::PI),
            kind,
            order: counts[fam],
            shape,
        });
    }
    Ok(BeamModel {
        params: p.clone(),
        k,
        m,
        modes,
    })
}

/// A frequency target: the `order`-th mode of `kind` at `freq_hz`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FreqTarget {
    /// Kind.
    pub kind: ModeKind,
    /// Order within the kind.
    pub order: usize,
    /// Target frequency (Hz).
    pub freq_hz: f64,
    /// Weight of $\ln(f/f^*)$ in the tuning cost.
    pub weight: f64,
}

/// The paper's frequency table (seed `002`, "TABLE - List of frequencies obtained from the
/// FEM and used in the simulations"), modes 7..14.
pub const PAPER_FREQUENCIES: [FreqTarget; 8] = [
    FreqTarget {
        kind: ModeKind::BendingY,
        order: 1,
        freq_hz: 0.033,
        weight: 3.0,
    },
    FreqTarget {
        kind: ModeKind::BendingX,
        order: 1,
        freq_hz: 0.034,
        weight: 3.0,
    },
    FreqTarget {
        kind: ModeKind::Torsion,
        order: 1,
        freq_hz: 0.165,
        weight: 1.0,
    },
    FreqTarget {
        kind: ModeKind::BendingY,
        order: 2,
        freq_hz: 0.431,
        weight: 1.0,
    },
    FreqTarget {
        kind: ModeKind::BendingX,
        order: 2,
        freq_hz: 0.441,
        weight: 1.0,
    },
    FreqTarget {
        kind: ModeKind::BendingY,
        order: 3,
        freq_hz: 1.412,
        weight: 1.0,
    },
    FreqTarget {
        kind: ModeKind::BendingX,
        order: 3,
        freq_hz: 1.543,
        weight: 1.0,
    },
    FreqTarget {
        kind: ModeKind::BendingY,
        order: 4,
        freq_hz: 2.744,
        weight: 1.0,
    },
];

/// Frequency of the `order`-th mode of `kind` in a solved model.
pub fn find_mode(model: &BeamModel, kind: ModeKind, order: usize) -> Option<&BeamMode> {
    model.modes.iter().find(|m| m.kind == kind && m.order == order)
}

/// Result of [`tune`].
#[derive(Debug, Clone)]
pub struct TuneResult {
    /// Tuned parameters.
    pub params: BoomParams,
    /// Relative frequency mismatch per target, $f/f^* - 1$.
    pub rel_mismatch: Vec<f64>,
    /// Levenberg–Marquardt iterations.
    pub iterations: usize,
}

fn tuned_vector(p: &BoomParams) -> [f64; 7] {
    [
        p.ei_bending_y_n_m2,
        p.ei_bending_x_n_m2,
        p.gj_n_m2,
        p.tip_mass_kg,
        p.tip_inertia_kg_m2[0],
        p.tip_inertia_kg_m2[1],
        p.mid_mass_kg,
    ]
}

fn with_vector(p: &BoomParams, v: &[f64; 7]) -> BoomParams {
    let mut q = p.clone();
    q.ei_bending_y_n_m2 = v[0];
    q.ei_bending_x_n_m2 = v[1];
    q.gj_n_m2 = v[2];
    q.tip_mass_kg = v[3];
    q.tip_inertia_kg_m2[0] = v[4];
    q.tip_inertia_kg_m2[1] = v[5];
    q.mid_mass_kg = v[6];
    q
}

fn log_residuals(p: &BoomParams, targets: &[FreqTarget]) -> Result<Vec<f64>, CasesError> {
    let model = solve(p, 6 + 3 * targets.len())?;
    targets
        .iter()
        .map(|t| {
            find_mode(&model, t.kind, t.order)
                .map(|m| t.weight * (m.freq_hz / t.freq_hz).ln())
                .ok_or_else(|| CasesError::Numerical(format!("no {:?} mode of order {}", t.kind, t.order)))
        })
        .collect()
}

/// Tunes the bending and torsion stiffnesses, the tip mass, the tip inertias about $x$
/// and $y$ and the mid-boom mass (7 parameters, in logarithms) so the model's modes
/// match `targets` in the least-squares sense on $\ln(f/f^*)$ (Levenberg–Marquardt with
/// forward-difference Jacobian). The mass per length, polar inertia, tip inertia about
/// $z$ and the base are held (they are assumptions stated in the asset file).
pub fn tune(p0: &BoomParams, targets: &[FreqTarget], max_iter: usize) -> Result<TuneResult, CasesError> {
    let mut x: Vec<f64> = tuned_vector(p0).iter().map(|v| v.ln()).collect();
    let eval = |x: &[f64]| {
        let v: [f64; 7] = std::array::from_fn(|i| x[i].exp());
        log_residuals(&with_vector(p0, &v), targets)
    };
    let cost = |r: &[f64]| r.iter().map(|v| v * v).sum::<f64>();
    let mut r = eval(&x)?;
    let mut mu = 1e-2;
    let mut it = 0;
    while it < max_iter && cost(&r) > 1e-14 {
        it += 1;
        let np = x.len();
        let nr = r.len();
        let mut jac = Mat::<f64>::zeros(nr, np);
        for j in 0..np {
            let mut xp = x.clone();
            xp[j] += 1e-6;
            let rp = eval(&xp)?;
            for i in 0..nr {
                jac[(i, j)] = (rp[i] - r[i]) / 1e-6;
            }
        }
        let jtj = jac.transpose() * &jac;
        let jtr = jac.transpose() * Mat::from_fn(nr, 1, |i, _| r[i]);
        let mut improved = false;
        for _ in 0..12 {
            let a = Mat::from_fn(np, np, |i, j| {
                jtj[(i, j)] + if i == j { mu * (1.0 + jtj[(i, i)]) } else { 0.0 }
            });
            let step = a.llt(Side::Lower).map(|c| {
                use faer::linalg::solvers::Solve;
                c.solve(&jtr)
            });
            let Ok(step) = step else {
                mu *= 10.0;
                continue;
            };
            let xn: Vec<f64> = (0..np).map(|j| x[j] - step[(j, 0)].clamp(-1.0, 1.0)).collect();
            if let Ok(rn) = eval(&xn)
                && cost(&rn) < cost(&r)
            {
                x = xn;
                r = rn;
                mu = (mu / 3.0).max(1e-9);
                improved = true;
                break;
            }
            mu *= 10.0;
        }
        if !improved {
            break;
        }
    }
    let v: [f64; 7] = std::array::from_fn(|i| x[i].exp());
    Ok(TuneResult {
        params: with_vector(p0, &v),
        rel_mismatch: r.iter().zip(targets).map(|(v, t)| (v / t.weight).exp() - 1.0).collect(),
        iterations: it,
    })
}
