//! # Structures with geometry and mode shapes
//!
//! The input of the animated mode-shape viewer: node coordinates, polylines between
//! nodes (the boom, ribs, a user's truss), labelled points (targets, actuator and sensor
//! stations), boxes (a rigid base) and, per mode, the translation of every node. The CASES
//! boom stand-in produces one ([`from_beam`]); a user's structure comes from a TOML file
//! with the same fields ([`StructureModes::from_toml`]), which is how `acoss run
//! cases-modes --model FILE` shows any structure.
//!
//! File format (`schema = "acoss-structure-modes/1"`):
//!
//! ```toml
//! schema = "acoss-structure-modes/1"
//! name = "my-truss"
//! length_unit = "m"
//! nodes = [[0.0, 0.0, 0.0], [0.0, 0.0, 1.0]]
//! lines = [[0, 1]]                      # polylines by node index
//! [[points]]                            # optional labelled stations
//! label = "tip"
//! node = 1
//! [[modes]]
//! label = "1st bending"
//! freq_hz = 1.25
//! shape = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]]   # one translation per node
//! ```

use super::CasesError;
use super::beam::BeamModel;
use nalgebra::{Point3, Vector3};
use serde::{Deserialize, Serialize};

/// A labelled point at a node.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StationPoint {
    /// Label.
    pub label: String,
    /// Node index.
    pub node: usize,
    /// Kind (target, actuator, sensor, ...), for colouring.
    #[serde(default)]
    pub kind: String,
}

/// A box (e.g. the rigid base), not deformed by the modes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StaticBox {
    /// Label.
    pub label: String,
    /// Centre.
    pub center: [f64; 3],
    /// Half sizes.
    pub half_size: [f64; 3],
}

/// One mode shape.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShapeMode {
    /// Label ("1st Bending Y").
    pub label: String,
    /// Frequency (Hz).
    pub freq_hz: f64,
    /// Translation of every node.
    pub shape: Vec<[f64; 3]>,
}

/// A structure with mode shapes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StructureModes {
    /// Schema tag.
    pub schema: String,
    /// Name.
    pub name: String,
    /// Unit of the coordinates.
    #[serde(default = "default_unit")]
    pub length_unit: String,
    /// Node coordinates.
    pub nodes: Vec<[f64; 3]>,
    /// Polylines by node index.
    pub lines: Vec<Vec<usize>>,
    /// Labelled points.
    #[serde(default)]
    pub points: Vec<StationPoint>,
    /// Static boxes.
    #[serde(default)]
    pub boxes: Vec<StaticBox>,
    /// Modes.
    pub modes: Vec<ShapeMode>,
}

fn default_unit() -> String {
    "m".into()
}

/// Most nodes a structure may have (the recording draws every one in every frame).
pub const MAX_NODES: usize = 200_000;
/// Most node translations (modes × nodes) a structure may carry.
pub const MAX_NODE_MODES: usize = 5_000_000;

/// Schema tag of the structure file format.
pub const SCHEMA: &str = "acoss-structure-modes/1";

fn bad(field: String, value: String, reason: &str) -> CasesError {
    CasesError::InvalidParameter {
        field,
        value,
        reason: reason.into(),
    }
}

impl StructureModes {
    /// Parses and validates a TOML structure file.
    pub fn from_toml(text: &str) -> Result<Self, CasesError> {
        let s: StructureModes = super::parse_toml(text)?;
        s.validate()?;
        Ok(s)
    }

    /// Checks indices, lengths and finiteness.
    pub fn validate(&self) -> Result<(), CasesError> {
        if self.schema != SCHEMA {
            return Err(bad(
                "schema".into(),
                self.schema.clone(),
                &format!("expected \"{SCHEMA}\""),
            ));
        }
        let n = self.nodes.len();
        if n == 0 {
            return Err(bad("nodes".into(), "[]".into(), "at least one node is required"));
        }
        for (i, p) in self.nodes.iter().enumerate() {
            if p.iter().any(|v| !v.is_finite()) {
                return Err(bad(
                    format!("nodes[{i}]"),
                    format!("{p:?}"),
                    "coordinates must be finite",
                ));
            }
        }
        for (i, l) in self.lines.iter().enumerate() {
            if let Some(&j) = l.iter().find(|&&j| j >= n) {
                return Err(bad(
                    format!("lines[{i}]"),
                    j.to_string(),
                    &format!("node index must be < {n}"),
                ));
            }
        }
        for (i, p) in self.points.iter().enumerate() {
            if p.node >= n {
                return Err(bad(
                    format!("points[{i}].node"),
                    p.node.to_string(),
                    &format!("must be < {n}"),
                ));
            }
        }
        if n > MAX_NODES {
            return Err(bad(
                "nodes".into(),
                format!("{n} nodes"),
                &format!("at most {MAX_NODES} nodes are animated"),
            ));
        }
        if self.modes.len().saturating_mul(n) > MAX_NODE_MODES {
            return Err(bad(
                "modes".into(),
                format!("{} modes × {n} nodes", self.modes.len()),
                &format!(
                    "at most {MAX_NODE_MODES} node translations in all (the recording holds every frame of every mode)"
                ),
            ));
        }
        for (i, p) in self.points.iter().enumerate() {
            if !matches!(p.kind.as_str(), "" | "target" | "actuator" | "sensor" | "value") {
                return Err(bad(
                    format!("points[{i}].kind"),
                    format!("\"{}\"", p.kind),
                    "must be \"target\", \"actuator\", \"sensor\", \"value\" or absent",
                ));
            }
        }
        for (i, b) in self.boxes.iter().enumerate() {
            if b.center.iter().any(|v| !v.is_finite()) {
                return Err(bad(
                    format!("boxes[{i}].center"),
                    format!("{:?}", b.center),
                    "must be finite",
                ));
            }
            if b.half_size.iter().any(|v| !(v.is_finite() && *v > 0.0)) {
                return Err(bad(
                    format!("boxes[{i}].half_size"),
                    format!("{:?}", b.half_size),
                    "every half size must be finite and > 0",
                ));
            }
        }
        if self.modes.is_empty() {
            return Err(bad("modes".into(), "[]".into(), "at least one mode is required"));
        }
        for (k, m) in self.modes.iter().enumerate() {
            if !m.freq_hz.is_finite() || m.freq_hz < 0.0 {
                return Err(bad(
                    format!("modes[{k}].freq_hz"),
                    m.freq_hz.to_string(),
                    "must be finite and >= 0",
                ));
            }
            if m.shape.len() != n {
                return Err(bad(
                    format!("modes[{k}].shape"),
                    format!("{} entries", m.shape.len()),
                    &format!("one translation per node ({n}) is required"),
                ));
            }
            if let Some(i) = m.shape.iter().position(|d| d.iter().any(|v| !v.is_finite())) {
                return Err(bad(
                    format!("modes[{k}].shape[{i}]"),
                    format!("{:?}", m.shape[i]),
                    "must be finite",
                ));
            }
        }
        Ok(())
    }

    /// Largest extent of the undeformed structure (bounding-box diagonal).
    pub fn extent(&self) -> f64 {
        let (lo, hi) = self.bounds();
        (hi - lo).norm().max(1e-12)
    }

    /// The corners of the nodes' bounding box.
    pub fn bounds(&self) -> (Point3<f64>, Point3<f64>) {
        let mut lo = Point3::from([f64::INFINITY; 3]);
        let mut hi = Point3::from([f64::NEG_INFINITY; 3]);
        for p in &self.nodes {
            let p = Point3::from(*p);
            lo = lo.inf(&p);
            hi = hi.sup(&p);
        }
        (lo, hi)
    }

    /// Scale that makes mode `k`'s largest node translation `fraction` of the extent.
    pub fn display_scale(&self, k: usize, fraction: f64) -> f64 {
        let max = self.modes[k]
            .shape
            .iter()
            .map(|d| Vector3::from(*d).norm())
            .fold(0.0, f64::max);
        if max > 0.0 { fraction * self.extent() / max } else { 1.0 }
    }
}

/// Half length of the ribs drawn at each target so torsion is visible (m).
pub const RIB_HALF_LENGTH_M: f64 = 0.6;

/// The CASES boom stand-in as a structure: boom nodes, a rib (±[`RIB_HALF_LENGTH_M`] in
/// $x$) at every target whose ends follow $u + \theta\times r$, the 24 targets and the
/// actuator stations as points, the orbiter as a box; the flexible modes `first..last`.
pub fn from_beam(
    model: &BeamModel,
    target_nodes: &[usize],
    stations: &[StationPoint],
    n_flex: usize,
) -> StructureModes {
    let p = &model.params;
    let nn = p.n_nodes();
    let mut nodes: Vec<[f64; 3]> = (0..nn).map(|n| [0.0, 0.0, p.node_z_m(n)]).collect();
    let mut lines = vec![(0..nn).collect::<Vec<_>>()];
    let mut ribs = Vec::new();
    for &t in target_nodes {
        let a = nodes.len();
        nodes.push([-RIB_HALF_LENGTH_M, 0.0, p.node_z_m(t)]);
        nodes.push([RIB_HALF_LENGTH_M, 0.0, p.node_z_m(t)]);
        lines.push(vec![a, t, a + 1]);
        ribs.push((t, a));
    }
    let mut points: Vec<StationPoint> = target_nodes
        .iter()
        .enumerate()
        .map(|(i, &n)| StationPoint {
            label: format!("T{}", i + 1),
            node: n,
            kind: "target".into(),
        })
        .collect();
    points.extend(stations.iter().cloned());
    let modes = model
        .modes
        .iter()
        .filter(|m| m.freq_hz > 0.0)
        .take(n_flex)
        .map(|m| {
            let mut shape: Vec<[f64; 3]> = (0..nn)
                .map(|n| [m.shape[6 * n], m.shape[6 * n + 1], m.shape[6 * n + 2]])
                .collect();
            for &(t, _) in &ribs {
                let u = Vector3::from(shape[t]);
                let th = Vector3::new(m.shape[6 * t + 3], m.shape[6 * t + 4], m.shape[6 * t + 5]);
                for sgn in [-1.0, 1.0] {
                    // A rib end at r = (±a, 0, 0) from the target moves by u + θ × r.
                    let r = Vector3::new(sgn * RIB_HALF_LENGTH_M, 0.0, 0.0);
                    shape.push((u + th.cross(&r)).into());
                }
            }
            ShapeMode {
                label: m.description(),
                freq_hz: m.freq_hz,
                shape,
            }
        })
        .collect();
    StructureModes {
        schema: SCHEMA.into(),
        name: "cases-boom".into(),
        length_unit: "m".into(),
        nodes,
        lines,
        points,
        boxes: vec![StaticBox {
            label: "orbiter (rigid base)".into(),
            center: [0.0, 0.0, -1.5],
            half_size: [2.5, 9.0, 1.5],
        }],
        modes,
    }
}
