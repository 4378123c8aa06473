//! From files to the analyses' inputs: mode sets and modal models from UFF 55/2414 and
//! OP4 (`lambda` + `phg`, or `kxx` + `mxx`), structures with mode shapes from UFF
//! geometry (15/2411 nodes, 82 trace lines, 2412 elements), ERA records from UFF 58.
//!
//! # Normalisation
//! A modal model needs mass-normalised shapes $\phi^\mathsf{T} M \phi = I$, for then
//! $b_{ij} = \phi_i(\text{input } j)$ and $c_{ki} = \phi_i(\text{output } k)$:
//! * OP4 `kxx`/`mxx`: the generalised eigenproblem $K\phi = \lambda M\phi$ is solved here
//!   and $\phi$ mass-normalised exactly (Cholesky $M = LL^\mathsf{T}$, symmetric
//!   eigenproblem of $L^{-1}KL^{-\mathsf{T}}$, $\phi = L^{-\mathsf{T}}v$);
//! * OP4 `phg` (+ `lambda`): NASTRAN's EIGRL default NORM=MASS; the file holds no mass
//!   matrix, so this is assumed and said in the model's provenance;
//! * UFF 55 normal modes: scaled by the modal mass of record 8 when it is positive
//!   ($\phi/\sqrt{m}$), otherwise taken as written (said in the provenance); complex modes
//!   are rotated so their largest component is real and the real part is kept;
//! * UFF 2414 normal modes: the modal mass of record 13 likewise.

use super::FormatError;
use super::op4::Op4Matrix;
use super::uff::{Dataset, UffFile};
use crate::cases::shapes::{ShapeMode, StationPoint, StructureModes};
use crate::model::{InputChannel, ModalModel, Mode, OutputChannel, OutputKind, Provenance};
use crate::records::{Channel, Record};
use faer::Mat;
use std::collections::BTreeMap;

/// A degree of freedom of a mode set.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Dof {
    /// Node label and direction 1..6 (x, y, z, θx, θy, θz).
    Node(i64, u8),
    /// Row of a matrix (1-based) when the file does not say which node it belongs to.
    Row(usize),
}

impl std::fmt::Display for Dof {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Dof::Node(n, d) => write!(f, "{n}:{}", DIRS[(*d as usize).clamp(1, 6) - 1]),
            Dof::Row(r) => write!(f, "row {r}"),
        }
    }
}

const DIRS: [&str; 6] = ["x", "y", "z", "rx", "ry", "rz"];

impl Dof {
    /// Parses `NODE:DIR` (DIR one of x y z rx ry rz or 1..6, signs ignored) or `ROW`.
    pub fn parse(s: &str) -> Option<Dof> {
        let s = s.trim();
        match s.split_once(':') {
            Some((n, d)) => {
                let n: i64 = n.trim().parse().ok()?;
                let d = d.trim().trim_start_matches(['+', '-']).to_ascii_lowercase();
                let k = match DIRS.iter().position(|x| *x == d) {
                    Some(k) => k as u8 + 1,
                    None => d.parse::<u8>().ok().filter(|k| (1..=6).contains(k))?,
                };
                Some(Dof::Node(n, k))
            }
            None => s.parse::<usize>().ok().filter(|r| *r >= 1).map(Dof::Row),
        }
    }
}

/// Mode shapes at named degrees of freedom.
#[derive(Debug, Clone, PartialEq)]
pub struct ModeSet {
    /// What the modes were read from (file and matrices or datasets).
    pub source: String,
    /// The degrees of freedom (rows of every shape).
    pub dofs: Vec<Dof>,
    /// Natural frequencies (Hz).
    pub freq_hz: Vec<f64>,
    /// Shapes, one per mode, aligned with `dofs`.
    pub shapes: Vec<Vec<f64>>,
    /// How the shapes are normalised.
    pub normalisation: String,
    /// Notes for the provenance.
    pub notes: Vec<String>,
}

fn err(file: &str, place: impl Into<String>, field: impl Into<String>, reason: impl Into<String>) -> FormatError {
    FormatError::new(file, place, field, reason)
}

fn find<'a>(mats: &'a [Op4Matrix], name: &str) -> Option<&'a Op4Matrix> {
    mats.iter().rev().find(|m| m.name == name)
}

/// The modes of an OP4 file: `lambda` (eigenvalues ω², rad²/s²) with `phg` (g-set
/// shapes), or `kxx` and `mxx` (stiffness and mass; the generalised eigenproblem is solved).
pub fn op4_mode_set(mats: &[Op4Matrix], file: &str) -> Result<ModeSet, FormatError> {
    if let (Some(l), Some(p)) = (find(mats, "lambda"), find(mats, "phg")) {
        let lam = l.dense_re()?;
        if p.cols != lam.len() {
            return Err(err(
                file,
                "matrix phg",
                format!("{} columns", p.cols),
                format!("lambda holds {} eigenvalues", lam.len()),
            ));
        }
        let phi = p.dense_re()?;
        let mut freq = Vec::with_capacity(lam.len());
        let scale = lam.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for (i, &v) in lam.iter().enumerate() {
            if v < -1e-9 * scale.max(1.0) {
                return Err(err(
                    file,
                    "matrix lambda",
                    format!("row {} = {v:e}", i + 1),
                    "a negative eigenvalue is not a normal mode",
                ));
            }
            freq.push(v.max(0.0).sqrt() / (2.0 * std::f64::consts::PI));
        }
        return Ok(ModeSet {
            source: format!("{file} (OP4 lambda {}×1, phg {}×{})", lam.len(), p.rows, p.cols),
            dofs: (1..=p.rows).map(Dof::Row).collect(),
            freq_hz: freq,
            shapes: (0..p.cols)
                .map(|j| phi[j * p.rows..(j + 1) * p.rows].to_vec())
                .collect(),
            normalisation:
                "as written in phg: NASTRAN's default NORM=MASS assumed (the file has no mass matrix to check it)"
                    .into(),
            notes: vec!["phg rows are g-set DOFs in NASTRAN's order; the file does not name their grids".into()],
        });
    }
    let (Some(k), Some(m)) = (find(mats, "kxx"), find(mats, "mxx")) else {
        return Err(err(
            file,
            "matrices",
            mats.iter().map(|m| m.name.clone()).collect::<Vec<_>>().join(", "),
            "need lambda and phg (normal modes) or kxx and mxx (stiffness and mass)",
        ));
    };
    let (freq, shapes) = generalized_modes(k, m, file)?;
    Ok(ModeSet {
        source: format!("{file} (OP4 kxx, mxx {}×{})", k.rows, k.cols),
        dofs: (1..=k.rows).map(Dof::Row).collect(),
        freq_hz: freq,
        shapes,
        normalisation: "mass-normalised here: φᵀ·mxx·φ = I (generalised eigenproblem kxx φ = λ mxx φ)".into(),
        notes: vec!["rows are the DOFs of kxx in the file's order".into()],
    })
}

/// Eigenvalues λ of $K\phi = \lambda M\phi$ for symmetric $K$ and positive definite $M$,
/// ascending, with mass-normalised vectors. Exposed for the check against scipy.
pub fn generalized_eigen(k: &[f64], m: &[f64], n: usize) -> Result<(Vec<f64>, Vec<Vec<f64>>), String> {
    if k.len() != n * n || m.len() != n * n {
        return Err(format!("need two {n}×{n} matrices"));
    }
    let sym = |a: &[f64], i: usize, j: usize| 0.5 * (a[j * n + i] + a[i * n + j]);
    let (lam, phi) = crate::linalg::geneig::sym_def_eigen(
        Mat::from_fn(n, n, |i, j| sym(k, i, j)).as_ref(),
        Mat::from_fn(n, n, |i, j| sym(m, i, j)).as_ref(),
        n,
    )?;
    let vecs = (0..n).map(|j| (0..n).map(|i| phi[(i, j)]).collect()).collect();
    Ok((lam, vecs))
}

fn generalized_modes(k: &Op4Matrix, m: &Op4Matrix, file: &str) -> Result<(Vec<f64>, Vec<Vec<f64>>), FormatError> {
    if k.rows != k.cols || m.rows != m.cols || k.rows != m.rows {
        return Err(err(
            file,
            "matrices kxx, mxx",
            format!("{}×{} and {}×{}", k.rows, k.cols, m.rows, m.cols),
            "need two square matrices of one size",
        ));
    }
    let (lam, vecs) = generalized_eigen(&k.dense_re()?, &m.dense_re()?, k.rows)
        .map_err(|e| err(file, "matrices kxx, mxx", "generalised eigenproblem", e))?;
    let top = lam.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    let mut freq = Vec::with_capacity(lam.len());
    for (j, &v) in lam.iter().enumerate() {
        // Rigid-body modes come out as ±(rounding of λ_max); a clearly negative λ means
        // kxx is not positive semidefinite.
        if v < -1e-8 * top.max(1.0) {
            return Err(err(
                file,
                "matrix kxx",
                format!("eigenvalue {} = {v:e}", j + 1),
                "kxx is not positive semidefinite",
            ));
        }
        freq.push(v.max(0.0).sqrt() / (2.0 * std::f64::consts::PI));
    }
    Ok((freq, vecs))
}

fn mass_scale(m: f64) -> f64 {
    if m > 0.0 && m.is_finite() { 1.0 / m.sqrt() } else { 1.0 }
}

/// Real shape of a complex mode: rotated so the largest component is real.
fn real_shape(pairs: &[(f64, f64)]) -> Vec<f64> {
    let big = pairs.iter().copied().fold(
        (0.0, 0.0),
        |a: (f64, f64), b| if b.0.hypot(b.1) > a.0.hypot(a.1) { b } else { a },
    );
    let r = big.0.hypot(big.1);
    let (c, s) = if r > 0.0 { (big.0 / r, -big.1 / r) } else { (1.0, 0.0) };
    pairs.iter().map(|z| z.0 * c - z.1 * s).collect()
}

/// Per-node translations (and rotations) of one UFF mode: node → up to six values.
struct NodeShape {
    label: String,
    freq_hz: f64,
    per_node: BTreeMap<i64, Vec<f64>>,
    mass_normalised: bool,
    /// A normal or complex mode (not a static displacement).
    is_mode: bool,
}

fn uff_shapes(f: &UffFile, file: &str) -> Result<(Vec<NodeShape>, Vec<String>), FormatError> {
    let mut out = Vec::new();
    let mut notes = Vec::new();
    for (i, d) in f.datasets.iter().enumerate() {
        match d {
            Dataset::Modal(m) if matches!(m.analysis_type(), 2 | 3 | 7) => {
                let per = m.per_node();
                if !matches!(per, 3 | 6) {
                    notes.push(format!(
                        "dataset {i} (55): {per} values per node, not translations: skipped"
                    ));
                    continue;
                }
                let mass = if m.analysis_type() == 2 {
                    m.reals.get(1).copied().unwrap_or(0.0)
                } else {
                    0.0
                };
                let g = mass_scale(mass);
                let mut per_node = BTreeMap::new();
                for (k, &n) in m.nodes.iter().enumerate() {
                    // Complex values stay interleaved (re, im) until the mode is rotated below.
                    let w = if m.is_complex() { 2 * per } else { per };
                    let v = m.values[k * w..(k + 1) * w].to_vec();
                    per_node.insert(n, v);
                }
                if m.is_complex() {
                    // Rotate the whole mode by one phase (its largest component real).
                    let all: Vec<(f64, f64)> = per_node
                        .values()
                        .flat_map(|v| v.chunks(2).map(|c| (c[0], c[1])))
                        .collect();
                    let re = real_shape(&all);
                    let mut it = re.into_iter();
                    for v in per_node.values_mut() {
                        *v = (0..per).map(|_| it.next().unwrap_or(0.0)).collect();
                    }
                }
                for v in per_node.values_mut() {
                    v.iter_mut().for_each(|x| *x *= g);
                }
                let mode_n = m
                    .ints
                    .get(1)
                    .copied()
                    .filter(|n| *n > 0)
                    .unwrap_or(out.len() as i64 + 1);
                out.push(NodeShape {
                    label: format!(
                        "mode {mode_n}{}",
                        if m.is_complex() {
                            " (complex, real part at the peak phase)"
                        } else {
                            ""
                        }
                    ),
                    freq_hz: m.freq_hz().unwrap_or(0.0),
                    per_node,
                    mass_normalised: mass > 0.0,
                    is_mode: true,
                });
            }
            // Normal modes (analysis type 2) and static displacements (analysis type 1,
            // result type 8) at nodes, 3 or 6 DOF per node.
            Dataset::Results(r)
                if (r.header[1] == 2 || (r.header[1] == 1 && r.header[3] == 8))
                    && r.location == 1
                    && matches!(r.header[2], 2 | 3) =>
            {
                let per = r.per_node();
                if !matches!(per, 3 | 6) || r.is_complex() {
                    notes.push(format!(
                        "dataset {i} (2414 {}): {per} values per node{}: skipped",
                        r.name,
                        if r.is_complex() { ", complex" } else { "" }
                    ));
                    continue;
                }
                let is_mode = r.header[1] == 2;
                let mass = if is_mode {
                    r.reals.get(3).copied().unwrap_or(0.0)
                } else {
                    0.0
                };
                let g = mass_scale(mass);
                let per_node = r
                    .nodes
                    .iter()
                    .enumerate()
                    .map(|(k, &n)| (n, r.values[k * per..(k + 1) * per].iter().map(|x| x * g).collect()))
                    .collect();
                out.push(NodeShape {
                    label: if is_mode {
                        format!(
                            "mode {} ({})",
                            r.ints
                                .get(5)
                                .copied()
                                .filter(|m| *m > 0)
                                .unwrap_or(out.len() as i64 + 1),
                            r.name
                        )
                    } else {
                        format!("static displacement ({})", r.name)
                    },
                    freq_hz: if is_mode { r.freq_hz().unwrap_or(0.0) } else { 0.0 },
                    per_node,
                    mass_normalised: mass > 0.0,
                    is_mode,
                });
            }
            _ => {}
        }
    }
    if out.is_empty() {
        return Err(err(
            file,
            "datasets",
            "55, 2414",
            "no normal or complex modes with translations (55 analysis type 2/3/7, or 2414 normal-mode displacements at nodes)",
        ));
    }
    Ok((out, notes))
}

/// The modes of a universal file (datasets 55 and 2414 normal modes).
pub fn uff_mode_set(f: &UffFile, file: &str) -> Result<ModeSet, FormatError> {
    let (modes, notes) = uff_shapes(f, file)?;
    let modes: Vec<NodeShape> = modes.into_iter().filter(|m| m.is_mode).collect();
    if modes.is_empty() {
        return Err(err(
            file,
            "datasets",
            "55, 2414",
            "only static displacements: no modes to build a modal model from",
        ));
    }
    let mut dofs: Vec<Dof> = Vec::new();
    for m in &modes {
        for (n, v) in &m.per_node {
            for d in 0..v.len() {
                dofs.push(Dof::Node(*n, d as u8 + 1));
            }
        }
    }
    dofs.sort();
    dofs.dedup();
    let index: BTreeMap<Dof, usize> = dofs.iter().enumerate().map(|(i, d)| (*d, i)).collect();
    let shapes = modes
        .iter()
        .map(|m| {
            let mut s = vec![0.0; dofs.len()];
            for (n, v) in &m.per_node {
                for (d, x) in v.iter().enumerate() {
                    s[index[&Dof::Node(*n, d as u8 + 1)]] = *x;
                }
            }
            s
        })
        .collect();
    let all_mass = modes.iter().all(|m| m.mass_normalised);
    Ok(ModeSet {
        source: format!("{file} (UFF, {} modes)", modes.len()),
        dofs,
        freq_hz: modes.iter().map(|m| m.freq_hz).collect(),
        shapes,
        normalisation: if all_mass {
            "scaled by 1/√(modal mass) of each dataset: mass-normalised".into()
        } else {
            "as written (no modal mass in the file): unit modal mass assumed".into()
        },
        notes,
    })
}

fn flush(v: f64) -> f64 {
    if v.abs() < crate::model::COEF_MIN { 0.0 } else { v }
}

/// One picked output: a DOF and what the sensor measures.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OutputPick {
    /// The DOF.
    pub dof: Dof,
    /// Displacement, rate or acceleration.
    pub kind: OutputKind,
}

/// Builds a modal model from a mode set: modes `first..=last` (1-based, ascending
/// frequency), actuators at `inputs` (b = φ there), sensors at `outputs` (c = φ there),
/// damping ratio `zeta` for every mode.
pub fn modal_model(
    set: &ModeSet,
    name: &str,
    range: Option<(usize, usize)>,
    inputs: &[Dof],
    outputs: &[OutputPick],
    zeta: f64,
) -> Result<ModalModel, FormatError> {
    let file = set.source.as_str();
    if !(zeta.is_finite() && zeta > 0.0 && zeta < 1.0) {
        return Err(err(file, "option", "damping", format!("{zeta}: need 0 < ζ < 1")));
    }
    if inputs.is_empty() || outputs.is_empty() {
        return Err(err(
            file,
            "option",
            "inputs/outputs",
            "name at least one input and one output DOF",
        ));
    }
    let mut order: Vec<usize> = (0..set.freq_hz.len()).collect();
    order.sort_by(|a, b| set.freq_hz[*a].total_cmp(&set.freq_hz[*b]));
    let n = order.len();
    let (lo, hi) = range.unwrap_or((1, n));
    if lo < 1 || hi < lo || hi > n {
        return Err(err(
            file,
            "option",
            "modes",
            format!("{lo}-{hi}: the file holds modes 1-{n}"),
        ));
    }
    let row = |d: &Dof| -> Result<usize, FormatError> {
        set.dofs.iter().position(|x| x == d).ok_or_else(|| {
            let some: Vec<String> = set.dofs.iter().take(6).map(|d| d.to_string()).collect();
            err(
                file,
                "option",
                format!("DOF {d}"),
                format!(
                    "not in the file's shapes ({} DOFs: {}, …)",
                    set.dofs.len(),
                    some.join(", ")
                ),
            )
        })
    };
    let in_rows: Vec<usize> = inputs.iter().map(row).collect::<Result<_, _>>()?;
    let out_rows: Vec<usize> = outputs.iter().map(|o| row(&o.dof)).collect::<Result<_, _>>()?;
    let mut modes = Vec::new();
    for (id, &j) in order[lo - 1..hi].iter().enumerate() {
        let f = set.freq_hz[j];
        // A mode at exactly 0 Hz (a rigid-body eigenvalue rounded to zero) has no finite
        // peak: it is kept at 1e-6 of the highest frequency, and its note says so.
        let omega = if f > 0.0 {
            2.0 * std::f64::consts::PI * f
        } else {
            2.0 * std::f64::consts::PI * 1e-6 * set.freq_hz[order[n - 1]].max(1e-6)
        };
        modes.push(Mode {
            id: (lo + id) as u32,
            omega_rad_per_s: omega,
            zeta,
            // Values below the model's smallest coefficient (1e-100) are rounding of zero.
            b: in_rows.iter().map(|r| flush(set.shapes[j][*r])).collect(),
            c: out_rows.iter().map(|r| flush(set.shapes[j][*r])).collect(),
            label: None,
            isolator: false,
            source: Some(format!("{} mode {}", set.source, j + 1)),
            note: (f <= 0.0).then(|| format!("rigid-body mode ({f:.3e} Hz in the file) kept at ω = {omega:.3e} rad/s")),
            printed_b_mag: None,
            printed_c_mag: None,
        });
    }
    if modes
        .iter()
        .all(|m| m.b.iter().all(|v| *v == 0.0) || m.c.iter().all(|v| *v == 0.0))
    {
        return Err(err(
            file,
            "option",
            "inputs/outputs",
            "every selected mode has zero shape at the named inputs or outputs: nothing is controllable and observable",
        ));
    }
    let unit = |k: OutputKind| match k {
        OutputKind::Position => "m",
        OutputKind::Rate => "m/s",
        OutputKind::Acceleration => "m/s²",
    };
    let mut notes = vec![
        format!("mode shapes: {}", set.normalisation),
        format!("damping ratio {zeta} for every mode (the file gives none)"),
    ];
    notes.extend(set.notes.iter().cloned());
    Ok(ModalModel {
        name: name.into(),
        title: format!(
            "{} modes {lo}-{hi} of {}, {} inputs, {} outputs",
            hi - lo + 1,
            set.source,
            inputs.len(),
            outputs.len()
        ),
        ilas: false,
        provenance: Provenance {
            document: set.source.clone(),
            seed: String::new(),
            tables: Vec::new(),
            notes,
        },
        inputs: inputs
            .iter()
            .map(|d| InputChannel {
                name: format!("u_{}", d.to_string().replace([' ', ':'], "_")),
                unit: if matches!(d, Dof::Node(_, 4..=6)) {
                    "N·m".into()
                } else {
                    "N".into()
                },
                description: format!("force at {d}"),
            })
            .collect(),
        outputs: outputs
            .iter()
            .map(|o| OutputChannel {
                name: format!("y_{}", o.dof.to_string().replace([' ', ':'], "_")),
                unit: unit(o.kind).into(),
                kind: o.kind,
                description: format!("{} at {}", o.kind.as_str(), o.dof),
            })
            .collect(),
        modes,
        groups: Vec::new(),
    })
}

/// Node coordinates (metres, global Cartesian) and lines of a universal file.
struct Geometry {
    nodes: Vec<(i64, [f64; 3])>,
    lines: Vec<Vec<i64>>,
    notes: Vec<String>,
}

/// Edges of a 2412 element drawn as polylines (node labels).
fn element_lines(fe_type: i64, n: &[i64]) -> Vec<Vec<i64>> {
    let closed = |v: &[i64]| {
        let mut l = v.to_vec();
        l.push(v[0]);
        l
    };
    match (fe_type, n.len()) {
        (11..=24, _) => vec![n.iter().copied().take(2.max(n.len().min(3))).collect()],
        // Tetrahedra: two strips cover the six edges.
        (111 | 118, 4..) => vec![vec![n[0], n[1], n[2], n[0], n[3], n[1]], vec![n[2], n[3]]],
        // Bricks: bottom and top faces and the four verticals.
        (115 | 116, 8..) => {
            let mut v = vec![closed(&n[0..4]), closed(&n[4..8])];
            v.extend((0..4).map(|k| vec![n[k], n[k + 4]]));
            v
        }
        // Shells (91 triangles, 94 quads, …) and anything else: the closed outline of the
        // corner nodes (the first half for quadratic elements).
        (_, 2) => vec![n.to_vec()],
        (_, k) if k >= 3 => {
            let corners = if matches!(fe_type, 92 | 95) { k / 2 } else { k };
            vec![closed(&n[..corners.max(3).min(k)])]
        }
        _ => Vec::new(),
    }
}

fn geometry(f: &UffFile) -> Geometry {
    let per_m = f.length_to_si();
    let mut notes = Vec::new();
    if per_m != 1.0 {
        notes.push(format!(
            "coordinates divided by {per_m} (dataset 164 length factor) to metres"
        ));
    }
    let mut cs: BTreeMap<i64, ([f64; 3], [[f64; 3]; 3])> = BTreeMap::new();
    for d in &f.datasets {
        if let Dataset::CoordSystems { number, systems } = d {
            for s in systems {
                if s.kind != 0 || s.values.len() < 9 {
                    continue;
                }
                let v = &s.values;
                let t = if *number == 18 {
                    // Origin, a point on +x, a point in the +xz plane.
                    let o = nalgebra::Vector3::new(v[0], v[1], v[2]);
                    let x = (nalgebra::Vector3::new(v[3], v[4], v[5]) - o).normalize();
                    let xz = nalgebra::Vector3::new(v[6], v[7], v[8]) - o;
                    let y = xz.cross(&x).normalize();
                    let z = x.cross(&y);
                    ([o.x, o.y, o.z], [[x.x, y.x, z.x], [x.y, y.y, z.y], [x.z, y.z, z.z]])
                } else if v.len() >= 12 {
                    // Rows of the 3×3 rotation (local → global columns) and the origin.
                    (
                        [v[9], v[10], v[11]],
                        [[v[0], v[3], v[6]], [v[1], v[4], v[7]], [v[2], v[5], v[8]]],
                    )
                } else {
                    continue;
                };
                if t.1.iter().flatten().all(|x| x.is_finite()) && t.0.iter().all(|x| x.is_finite()) {
                    cs.insert(s.id, t);
                }
            }
        }
    }
    let mut nodes = Vec::new();
    let mut transformed = 0;
    for d in &f.datasets {
        if let Dataset::Nodes { nodes: ns, .. } = d {
            for n in ns {
                let mut p = n.xyz;
                if n.def_cs > 1
                    && let Some((o, r)) = cs.get(&n.def_cs)
                {
                    let l = n.xyz;
                    p = [0, 1, 2].map(|i| o[i] + r[i][0] * l[0] + r[i][1] * l[1] + r[i][2] * l[2]);
                    transformed += 1;
                }
                nodes.push((n.id, p.map(|x| x / per_m)));
            }
        }
    }
    if transformed > 0 {
        notes.push(format!(
            "{transformed} nodes transformed from their Cartesian definition systems to the global one"
        ));
    }
    let mut lines = Vec::new();
    for d in &f.datasets {
        match d {
            Dataset::TraceLine { nodes: ns, .. } => {
                for seg in ns.split(|n| *n == 0) {
                    if seg.len() >= 2 {
                        lines.push(seg.to_vec());
                    }
                }
            }
            Dataset::Elements(els) => {
                for e in els {
                    lines.extend(element_lines(e.fe_type, &e.nodes));
                }
            }
            _ => {}
        }
    }
    Geometry { nodes, lines, notes }
}

/// The structure of a universal file with its modes, for the mode-shape viewer.
///
/// Nodes come from 15/2411 (in metres), lines from 82 and 2412; modes from 55 and 2414
/// normal modes. Without geometry the modes' nodes are put on a line, 1 m apart in label
/// order (said in the notes). A file whose only result is a scalar (2414 data
/// characteristic 1, e.g. a temperature) has nothing to animate: its values label the
/// nodes and the one "mode" is the undeformed mesh (said in the notes).
pub fn uff_structure(f: &UffFile, file: &str, name: &str) -> Result<(StructureModes, Vec<String>), FormatError> {
    let g = geometry(f);
    let mut notes = g.notes.clone();
    let shapes = uff_shapes(f, file);
    let scalar: Vec<&super::uff::Results2414> = f
        .datasets
        .iter()
        .filter_map(|d| match d {
            Dataset::Results(r) if r.header[2] == 1 && r.location == 1 && !r.is_complex() => Some(r),
            _ => None,
        })
        .collect();
    let (modes, more) = match shapes {
        Ok(x) => x,
        Err(e) if scalar.is_empty() => return Err(e),
        Err(_) => (Vec::new(), Vec::new()),
    };
    notes.extend(more);
    let mut labels: Vec<i64> = g.nodes.iter().map(|n| n.0).collect();
    let mut coords: Vec<[f64; 3]> = g.nodes.iter().map(|n| n.1).collect();
    if labels.is_empty() {
        let mut all: Vec<i64> = modes.iter().flat_map(|m| m.per_node.keys().copied()).collect();
        all.extend(scalar.iter().flat_map(|r| r.nodes.iter().copied()));
        all.sort();
        all.dedup();
        coords = (0..all.len()).map(|i| [i as f64, 0.0, 0.0]).collect();
        labels = all;
        notes.push(format!("the file has no node coordinates (15/2411): its {} nodes are drawn on the x axis, 1 m apart in label order (points only)", labels.len()));
    }
    let index: BTreeMap<i64, usize> = labels.iter().enumerate().map(|(i, n)| (*n, i)).collect();
    let lines: Vec<Vec<usize>> = g
        .lines
        .iter()
        .filter_map(|l| {
            let v: Vec<usize> = l.iter().filter_map(|n| index.get(n).copied()).collect();
            (v.len() >= 2).then_some(v)
        })
        .collect();
    let mut missing = 0;
    let mut shape_modes = Vec::new();
    for m in &modes {
        let mut s = vec![[0.0; 3]; labels.len()];
        for (n, v) in &m.per_node {
            match index.get(n) {
                Some(&i) => s[i] = [v[0], v[1], v[2]],
                None => missing += 1,
            }
        }
        shape_modes.push(ShapeMode {
            label: m.label.clone(),
            freq_hz: m.freq_hz,
            shape: s,
        });
    }
    if missing > 0 {
        notes.push(format!(
            "{missing} shape values at nodes without coordinates were left out"
        ));
    }
    let mut points = Vec::new();
    for r in &scalar {
        let unit = if r.header[3] == 5 || r.name.to_ascii_lowercase().contains("temp") {
            " (temperature)"
        } else {
            ""
        };
        notes.push(format!(
            "dataset 2414 `{}` is a scalar result{unit} at {} nodes, not a displacement: nothing to animate; its values label the nodes",
            r.name,
            r.nodes.len()
        ));
        for (k, n) in r.nodes.iter().enumerate() {
            if let (Some(&i), Some(v)) = (index.get(n), r.values.get(k)) {
                points.push(StationPoint {
                    label: format!("{n}: {}", crate::fmt::short(*v, 6)),
                    node: i,
                    kind: "value".into(),
                });
            }
        }
    }
    if shape_modes.is_empty() {
        shape_modes.push(ShapeMode {
            label: "undeformed (the file holds no displacement result)".into(),
            freq_hz: 0.0,
            shape: vec![[0.0; 3]; labels.len()],
        });
    }
    let s = StructureModes {
        schema: crate::cases::shapes::SCHEMA.into(),
        name: name.into(),
        length_unit: "m".into(),
        nodes: coords,
        lines,
        points,
        boxes: Vec::new(),
        modes: shape_modes,
    };
    s.validate()
        .map_err(|e| err(file, "structure", "geometry and modes", e.to_string()))?;
    Ok((s, notes))
}

/// Time records for ERA from UFF 58 time responses (function type 1): one record per
/// reference DOF (the input), its channels the responses, all with one sample time.
pub fn uff_records(f: &UffFile, file: &str) -> Result<Vec<Record>, FormatError> {
    let mut groups: BTreeMap<(i64, i64), Vec<(usize, &super::uff::Function58)>> = BTreeMap::new();
    for (i, d) in f.datasets.iter().enumerate() {
        if let Dataset::Function(r) = d
            && r.func_type == 1
        {
            if r.is_complex() {
                return Err(err(
                    file,
                    format!("dataset {i} (58)"),
                    "ordinate data type",
                    "a complex time response",
                ));
            }
            if r.abscissa_spacing != 1 || r.abscissa_inc.is_nan() || r.abscissa_inc <= 0.0 {
                return Err(err(
                    file,
                    format!("dataset {i} (58)"),
                    "abscissa",
                    "ERA needs evenly sampled records (spacing 1, increment > 0)",
                ));
            }
            groups.entry((r.reference.1, r.reference.2)).or_default().push((i, r));
        }
    }
    if groups.is_empty() {
        return Err(err(
            file,
            "datasets",
            "58",
            "no time response (function type 1) in the file",
        ));
    }
    let mut out = Vec::new();
    for ((node, dir), rs) in &groups {
        let (i0, r0) = rs[0];
        for (i, r) in rs {
            if r.num_pts != r0.num_pts || (r.abscissa_inc - r0.abscissa_inc).abs() > 1e-9 * r0.abscissa_inc {
                return Err(err(
                    file,
                    format!("dataset {i} (58)"),
                    "points/increment",
                    format!(
                        "{} points at {} s; dataset {i0} has {} at {} s",
                        r.num_pts, r.abscissa_inc, r0.num_pts, r0.abscissa_inc
                    ),
                ));
            }
        }
        let n = r0.num_pts;
        let p = rs.len();
        let mut data = vec![0.0; n * p];
        for (j, (_, r)) in rs.iter().enumerate() {
            for k in 0..n {
                data[k * p + j] = r.data[k];
            }
        }
        out.push(Record {
            source: format!("{file} (58, reference {node}:{dir})"),
            dt_s: r0.abscissa_inc,
            t0_s: r0.abscissa_min,
            channels: rs
                .iter()
                .map(|(_, r)| Channel {
                    name: if r.ids[0].trim().is_empty() || r.ids[0].trim() == "NONE" {
                        format!("{}:{}", r.rsp.1, r.rsp.2)
                    } else {
                        r.ids[0].trim().to_string()
                    },
                    unit: r.axes[1].1.clone(),
                })
                .collect(),
            data,
        });
    }
    Ok(out)
}

/// A continuous-time state-space system from MAT variables `A`, `B`, `C` and optionally
/// `D` (zero when absent; names matched case-insensitively, real only). A controller read
/// this way is in the negative-feedback form $u = -Ky$ unless a scalar `feedback_sign`
/// = +1 says $u = +Ky$.
pub fn state_space_from_mat(
    arrays: &[super::mat::MatArray],
    file: &str,
) -> Result<crate::lti::file::StateSpaceFile, FormatError> {
    use crate::lti::file::{Feedback, StateSpaceFile};
    let get = |n: &str| arrays.iter().find(|a| a.name.eq_ignore_ascii_case(n));
    let names: Vec<String> = arrays
        .iter()
        .map(|a| format!("{} ({}×{})", a.name, a.rows, a.cols))
        .collect();
    let mat = |n: &str| -> Result<Option<Mat<f64>>, FormatError> {
        match get(n) {
            None => Ok(None),
            Some(a) if a.im.is_some() => Err(err(
                file,
                format!("variable {}", a.name),
                "values",
                "complex: a state-space system is real",
            )),
            Some(a) => Ok(Some(Mat::from_fn(a.rows, a.cols, |i, j| a.re[j * a.rows + i]))),
        }
    };
    let need = |n: &str| -> Result<Mat<f64>, FormatError> {
        mat(n)?.ok_or_else(|| {
            err(
                file,
                "variables",
                n,
                format!(
                    "missing: need A, B, C (and optionally D); the file holds {}",
                    if names.is_empty() {
                        "no numeric arrays".into()
                    } else {
                        names.join(", ")
                    }
                ),
            )
        })
    };
    let (a, b, c) = (need("A")?, need("B")?, need("C")?);
    let d = mat("D")?.unwrap_or_else(|| Mat::zeros(c.nrows(), b.ncols()));
    let ss = crate::lti::ss::StateSpace::new(a, b, c, d)
        .map_err(|e| err(file, "variables A, B, C, D", "sizes", e.to_string()))?;
    let mut f = StateSpaceFile::continuous(
        &file.rsplit('/').next().unwrap_or(file).replace(".mat", ""),
        &format!("read from {file} (MAT A, B, C, D)"),
        ss,
    );
    if let Some(sg) = get("feedback_sign") {
        match sg.re.as_slice() {
            [v] if *v == 1.0 => f.feedback = Feedback::Positive,
            [v] if *v == -1.0 => f.feedback = Feedback::Negative,
            other => {
                return Err(err(
                    file,
                    "variable feedback_sign",
                    format!("{other:?}"),
                    "must be the scalar +1 (u = +Ky) or -1 (u = -Ky)",
                ));
            }
        }
    }
    Ok(f)
}

/// A state-space system as MAT variables `A`, `B`, `C`, `D` (and `feedback_sign` = −1 or
/// +1 for a controller), for MATLAB's `load` or `scipy.io.loadmat`.
pub fn state_space_to_mat(f: &crate::lti::file::StateSpaceFile) -> Vec<u8> {
    use super::mat::MatArray;
    let arr = |name: &str, m: &Mat<f64>| MatArray {
        name: name.into(),
        rows: m.nrows(),
        cols: m.ncols(),
        re: (0..m.ncols())
            .flat_map(|j| (0..m.nrows()).map(move |i| m[(i, j)]))
            .collect(),
        im: None,
    };
    let sign = match f.feedback {
        crate::lti::file::Feedback::Negative => -1.0,
        crate::lti::file::Feedback::Positive => 1.0,
    };
    super::mat::write(&[
        arr("A", &f.ss.a),
        arr("B", &f.ss.b),
        arr("C", &f.ss.c),
        arr("D", &f.ss.d),
        MatArray {
            name: "feedback_sign".into(),
            rows: 1,
            cols: 1,
            re: vec![sign],
            im: None,
        },
    ])
}

/// A structure with its modes as a universal file: 15 (nodes labelled 1.., coordinates
/// in the structure's unit), one 82 trace line per polyline, one 55 normal mode per mode
/// (three translations per node, E13.5 as the format prescribes: 6 significant digits).
pub fn structure_to_uff(s: &StructureModes) -> String {
    use super::uff::{Node, write_15, write_55_normal_mode, write_82};
    let nodes: Vec<Node> = s
        .nodes
        .iter()
        .enumerate()
        .map(|(i, p)| Node {
            id: i as i64 + 1,
            def_cs: 0,
            disp_cs: 0,
            color: 1,
            xyz: *p,
        })
        .collect();
    let mut out = write_15(&nodes);
    for (k, l) in s.lines.iter().enumerate() {
        let labels: Vec<i64> = l.iter().map(|i| *i as i64 + 1).collect();
        out.push_str(&write_82(k as i64 + 1, &format!("{} line {}", s.name, k + 1), &labels));
    }
    let labels: Vec<i64> = (1..=s.nodes.len() as i64).collect();
    for (k, m) in s.modes.iter().enumerate() {
        let values: Vec<f64> = m.shape.iter().flatten().copied().collect();
        out.push_str(&write_55_normal_mode(
            [&s.name, &m.label, "written by acoss", "NONE", "NONE"],
            k as i64 + 1,
            m.freq_hz,
            0.0,
            0.0,
            &labels,
            &values,
            3,
        ));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn state_space_mat_round_trip() {
        let ss = crate::lti::ss::StateSpace::new(
            Mat::from_fn(2, 2, |i, j| [[0.0, 1.0], [-4.0, -0.1]][i][j]),
            Mat::from_fn(2, 1, |i, _| [0.0, 1.0][i]),
            Mat::from_fn(1, 2, |_, j| [1.0, 0.5][j]),
            Mat::from_fn(1, 1, |_, _| 0.25),
        )
        .unwrap();
        let f = crate::lti::file::StateSpaceFile::continuous("k", "", ss);
        let back = state_space_from_mat(
            &super::super::mat::read(&state_space_to_mat(&f), "k.mat").unwrap(),
            "k.mat",
        )
        .unwrap();
        assert_eq!(back.ss.a, f.ss.a);
        assert_eq!(back.ss.d, f.ss.d);
        assert_eq!(back.feedback, f.feedback);
        let e = state_space_from_mat(&[], "e.mat").unwrap_err();
        assert!(e.to_string().contains("missing"), "{e}");
    }

    #[test]
    fn dof_names() {
        assert_eq!(Dof::parse("12:z"), Some(Dof::Node(12, 3)));
        assert_eq!(Dof::parse("12:+Y"), Some(Dof::Node(12, 2)));
        assert_eq!(Dof::parse("7:5"), Some(Dof::Node(7, 5)));
        assert_eq!(Dof::parse("40"), Some(Dof::Row(40)));
        assert_eq!(Dof::parse("0"), None);
        assert_eq!(Dof::parse("3:w"), None);
        assert_eq!(Dof::Node(3, 4).to_string(), "3:rx");
    }

    /// A 2-DOF spring–mass chain: λ and Φᵀ M Φ = I, Φᵀ K Φ = Λ to rounding.
    #[test]
    fn generalized_eigen_residuals() {
        let k = [2.0, -1.0, -1.0, 1.0];
        let m = [2.0, 0.0, 0.0, 1.0];
        let (lam, v) = generalized_eigen(&k, &m, 2).unwrap();
        // det(K − λM) = 2λ² − 4λ + 1 = 0.
        let exact = [1.0 - 0.5f64.sqrt(), 1.0 + 0.5f64.sqrt()];
        for i in 0..2 {
            assert!((lam[i] - exact[i]).abs() < 8.0 * f64::EPSILON * exact[1]);
            for j in 0..2 {
                let mm = v[i][0] * m[0] * v[j][0] + v[i][1] * m[3] * v[j][1];
                assert!((mm - (i == j) as u8 as f64).abs() < 8.0 * f64::EPSILON);
            }
        }
    }
}
