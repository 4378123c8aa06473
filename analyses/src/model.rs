//! Modal models $G(s) = \sum_i c_i b_i^\mathsf{T} / (s^2 + 2\zeta_i\omega_i s + \omega_i^2)$.
//!
//! # Purpose
//! The data every acoss analysis starts from: a structure's modes (frequency, damping,
//! input and output influence coefficients) and the names, units and kinds of its
//! actuators and sensors. This is the form (2-6a,b), (3-8a) and (5-26a) of ACOSS-16.
//!
//! # File format
//! TOML (or JSON with the same keys), schema `acoss-modal-model/1`; see the README's
//! "Model files" section. Parsing never panics: every problem comes back as a
//! [`ModelError`] naming the field (`modes[3].zeta`), the offending value and the reason.
//!
//! # Conventions
//! * `b` has one element per input and `c` one per output; an ILAS model (identically
//!   located actuators and sensors) may write `c = "b"`.
//! * An output's `kind` says what the sensor measures of the modal coordinate `q`:
//!   `position` ($y = c\,q$), `rate` ($y = c\,\dot q$) or `acceleration` ($y = c\,\ddot q$).
//! * $\omega_i \ge 0$ (0 for a rigid-body mode) and $\zeta_i \ge 0$; analyses that need
//!   an asymptotically stable model ask for it with [`ModalModel::require_stable`].

use serde::de::{self, Deserializer, SeqAccess, Visitor};
use serde::{Deserialize, Serialize};
use std::fmt;

/// What a sensor measures of the modal displacement.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum OutputKind {
    /// $y = c\,q$.
    Position,
    /// $y = c\,\dot q$.
    Rate,
    /// $y = c\,\ddot q$.
    Acceleration,
}

impl OutputKind {
    /// Number of time derivatives of $q$ the sensor sees (0, 1, 2).
    pub fn derivative_order(self) -> u32 {
        match self {
            OutputKind::Position => 0,
            OutputKind::Rate => 1,
            OutputKind::Acceleration => 2,
        }
    }

    /// Lower-case name as written in model files and on the command line.
    pub fn as_str(self) -> &'static str {
        match self {
            OutputKind::Position => "position",
            OutputKind::Rate => "rate",
            OutputKind::Acceleration => "acceleration",
        }
    }
}

impl std::str::FromStr for OutputKind {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "position" => Ok(OutputKind::Position),
            "rate" => Ok(OutputKind::Rate),
            "acceleration" => Ok(OutputKind::Acceleration),
            other => Err(format!(
                "unknown output kind `{other}` (expected position, rate or acceleration)"
            )),
        }
    }
}

/// An actuator (input) channel.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct InputChannel {
    /// Name, e.g. `T_44x`.
    pub name: String,
    /// Physical unit of the input, e.g. `N·m`.
    pub unit: String,
    /// Free text.
    pub description: String,
}

/// A sensor (output) channel.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct OutputChannel {
    /// Name, e.g. `x_11`.
    pub name: String,
    /// Physical unit at the model's output level, e.g. `m`.
    pub unit: String,
    /// What the sensor measures.
    pub kind: OutputKind,
    /// Free text.
    pub description: String,
}

/// One structural mode.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Mode {
    /// Mode number as in the source document (e.g. 9 for ACOSS mode 9).
    pub id: u32,
    /// Natural frequency $\omega_i$ in rad/s.
    pub omega_rad_per_s: f64,
    /// Damping ratio $\zeta_i$ (dimensionless).
    pub zeta: f64,
    /// Input influence coefficients $b_i$, one per input.
    pub b: Vec<f64>,
    /// Output influence coefficients $c_i$, one per output.
    pub c: Vec<f64>,
    /// Optional label (e.g. the axis a baseline mode belongs to).
    pub label: Option<String>,
    /// True for heavily damped isolator modes (ACOSS modes 7, 8, 11, 12, 13, 16).
    pub isolator: bool,
    /// Where the numbers come from (table, row).
    pub source: Option<String>,
    /// OCR resolutions and other remarks on this mode's numbers.
    pub note: Option<String>,
    /// $|b_i|$ as printed in the source (BMAG), for cross-checks.
    pub printed_b_mag: Option<f64>,
    /// $|c_i|$ as printed in the source (CMAG), for cross-checks.
    pub printed_c_mag: Option<f64>,
}

impl Mode {
    /// $|b_i|$.
    pub fn b_norm(&self) -> f64 {
        norm2(&self.b)
    }
    /// $|c_i|$.
    pub fn c_norm(&self) -> f64 {
        norm2(&self.c)
    }
    /// $2\zeta_i\omega_i$.
    pub fn two_zeta_omega(&self) -> f64 {
        2.0 * self.zeta * self.omega_rad_per_s
    }
    /// Peak of the one-mode position response, $|c_i||b_i| / (2\zeta_i\omega_i^2)$
    /// $= \bar\sigma(G_i(j\omega_i))$ (5-3, 5-46).
    pub fn peak_gain(&self) -> f64 {
        self.c_norm() * self.b_norm() / (2.0 * self.zeta * self.omega_rad_per_s.powi(2))
    }
}

/// A named group of modes (e.g. the roll-axis modes of Table 6-1a).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ModeGroup {
    /// Group name, e.g. `roll`.
    pub name: String,
    /// Axis the group belongs to, e.g. `x`.
    pub axis: Option<String>,
    /// Where the grouping comes from.
    pub source: Option<String>,
    /// Mode ids in the group.
    pub modes: Vec<u32>,
}

/// Where a model's numbers come from.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct Provenance {
    /// Source document.
    pub document: String,
    /// Seed file name.
    pub seed: String,
    /// Tables the numbers were read from.
    pub tables: Vec<String>,
    /// Free remarks.
    pub notes: Vec<String>,
}

/// A validated modal model.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ModalModel {
    /// Short name, e.g. `acoss2-advanced`.
    pub name: String,
    /// One-line description.
    pub title: String,
    /// Identically located actuators and sensors ($c_i = b_i$).
    pub ilas: bool,
    /// Sources.
    pub provenance: Provenance,
    /// Actuators.
    pub inputs: Vec<InputChannel>,
    /// Sensors.
    pub outputs: Vec<OutputChannel>,
    /// Modes in file order.
    pub modes: Vec<Mode>,
    /// Optional mode groups.
    pub groups: Vec<ModeGroup>,
}

/// Why a model file was rejected.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ModelError {
    /// The text is not valid TOML/JSON, or a field has the wrong type.
    #[error("{message}")]
    Syntax {
        /// Path of the field being read when the error occurred (may be empty).
        field: String,
        /// Parser message (includes line/column when the parser gives them).
        message: String,
    },
    /// A field has a value the model cannot have.
    #[error("field `{field}` = {value}: {reason}")]
    Invalid {
        /// Path of the field, e.g. `modes[3] (id 9).zeta`.
        field: String,
        /// The offending value as text.
        value: String,
        /// Why it is rejected.
        reason: String,
    },
}

impl ModelError {
    fn invalid(field: impl Into<String>, value: impl fmt::Display, reason: impl Into<String>) -> Self {
        ModelError::Invalid {
            field: field.into(),
            value: value.to_string(),
            reason: reason.into(),
        }
    }
}

/// Largest natural frequency a model may have (rad/s): ω⁴ (in the Gramians and the
/// Fisher information) and the frequency grids stay within f64.
pub const OMEGA_MAX_RAD_PER_S: f64 = 1e9;
/// Smallest non-zero natural frequency (rad/s); ω = 0 is a rigid-body mode.
pub const OMEGA_MIN_RAD_PER_S: f64 = 1e-9;
/// Smallest non-zero damping ratio (the peak gain 1/(2ζω²) and the Gramians ∝ 1/ζ stay
/// finite); ζ = 0 is an undamped mode, which the analyses that need damping refuse.
pub const ZETA_MIN: f64 = 1e-12;
/// Largest magnitude of an influence coefficient: (b·c)² and the Gramians stay finite.
pub const COEF_MAX: f64 = 1e20;
/// Smallest non-zero magnitude of an influence coefficient (no subnormals; 0 is allowed).
pub const COEF_MIN: f64 = 1e-100;

fn num(v: f64) -> String {
    crate::fmt::short(v, 6)
}

/// The ranges every analysis can work in (see the constants): a modal model is a lightly
/// damped structure, so 0 ≤ ζ < 1; ω, ζ and the coefficients are 0 or within the ranges
/// where no intermediate quantity overflows or underflows.
fn check_domain(at: &dyn Fn(&str) -> String, omega: f64, zeta: f64, b: &[f64], c: &[f64]) -> Result<(), ModelError> {
    if omega != 0.0 && !(OMEGA_MIN_RAD_PER_S..=OMEGA_MAX_RAD_PER_S).contains(&omega) {
        return Err(ModelError::invalid(
            at("omega_rad_per_s"),
            num(omega),
            "must be 0 (a rigid-body mode) or between 1e-9 and 1e9 rad/s (beyond, ω⁴ and the frequency grids leave the range of f64)",
        ));
    }
    if zeta >= 1.0 {
        return Err(ModelError::invalid(
            at("zeta"),
            num(zeta),
            "must be < 1: the modes of a modal model are underdamped (ζ ≥ 1 is two real poles, not a vibration mode)",
        ));
    }
    if zeta != 0.0 && zeta < ZETA_MIN {
        return Err(ModelError::invalid(
            at("zeta"),
            num(zeta),
            "must be 0 or at least 1e-12 (the peak gain 1/(2ζω²) and the Gramians overflow below)",
        ));
    }
    for (name, v) in [("b", b), ("c", c)] {
        if let Some(j) = v
            .iter()
            .position(|x| *x != 0.0 && !(COEF_MIN..=COEF_MAX).contains(&x.abs()))
        {
            return Err(ModelError::invalid(
                format!("{}[{j}]", at(name)),
                num(v[j]),
                "must be 0 or of magnitude 1e-100 .. 1e20 (beyond, b·c and the Gramians overflow or underflow f64)",
            ));
        }
    }
    Ok(())
}

/// File formats a model can be read from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ModelFormat {
    /// TOML (the documented format).
    Toml,
    /// JSON with the same keys.
    Json,
}

impl ModelFormat {
    /// Chooses the format from a file name: `.json` is JSON, anything else TOML.
    pub fn from_file_name(name: &str) -> Self {
        if name.to_ascii_lowercase().ends_with(".json") {
            ModelFormat::Json
        } else {
            ModelFormat::Toml
        }
    }
}

// ----------------------------------------------------------------------------------------
// Raw (unvalidated) file structure.

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawModel {
    schema: Option<String>,
    name: String,
    #[serde(default)]
    title: String,
    #[serde(default)]
    ilas: bool,
    #[serde(default)]
    provenance: RawProvenance,
    inputs: Vec<RawInput>,
    outputs: Vec<RawOutput>,
    modes: Vec<RawMode>,
    #[serde(default)]
    groups: Vec<RawGroup>,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RawProvenance {
    #[serde(default)]
    document: String,
    #[serde(default)]
    seed: String,
    #[serde(default)]
    tables: Vec<String>,
    #[serde(default)]
    notes: Vec<String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawInput {
    name: String,
    #[serde(default)]
    unit: String,
    #[serde(default)]
    description: String,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawOutput {
    name: String,
    #[serde(default)]
    unit: String,
    kind: OutputKind,
    #[serde(default)]
    description: String,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawMode {
    id: u32,
    omega_rad_per_s: f64,
    zeta: f64,
    b: Vec<f64>,
    c: CField,
    label: Option<String>,
    #[serde(default)]
    isolator: bool,
    source: Option<String>,
    note: Option<String>,
    printed_b_mag: Option<f64>,
    printed_c_mag: Option<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawGroup {
    name: String,
    axis: Option<String>,
    source: Option<String>,
    modes: Vec<u32>,
}

/// `c` is either an array of numbers or the string `"b"` (ILAS).
enum CField {
    Values(Vec<f64>),
    SameAsB,
}

impl<'de> Deserialize<'de> for CField {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = CField;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("an array of numbers (one per output) or the string \"b\" (ILAS)")
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<CField, E> {
                if v == "b" {
                    Ok(CField::SameAsB)
                } else {
                    Err(E::invalid_value(de::Unexpected::Str(v), &self))
                }
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<CField, A::Error> {
                let mut out = Vec::new();
                while let Some(x) = seq.next_element::<f64>()? {
                    out.push(x);
                }
                Ok(CField::Values(out))
            }
        }
        deserializer.deserialize_any(V)
    }
}

/// " at line L, column C" of a TOML error (1-based), or "" without a span.
fn toml_location(text: &str, e: &toml::de::Error) -> String {
    let Some(span) = e.span() else {
        return String::new();
    };
    let before = &text[..span.start.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    format!(" at line {line}, column {col}")
}

fn norm2(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

fn fmt_vec(v: &[f64]) -> String {
    let parts: Vec<String> = v.iter().map(|x| format!("{x:e}")).collect();
    format!("[{}]", parts.join(", "))
}

impl ModalModel {
    /// Parses and validates a model from text.
    pub fn parse(text: &str, format: ModelFormat) -> Result<Self, ModelError> {
        let raw: RawModel = match format {
            ModelFormat::Toml => {
                let de = toml::Deserializer::parse(text).map_err(|e| ModelError::Syntax {
                    field: String::new(),
                    message: format!("invalid TOML{}: {}", toml_location(text, &e), e.message().trim_end()),
                })?;
                serde_path_to_error::deserialize(de).map_err(|e| {
                    let field = e.path().to_string();
                    ModelError::Syntax {
                        message: format!(
                            "field `{field}`{}: {}",
                            toml_location(text, e.inner()),
                            e.inner().message().trim_end()
                        ),
                        field,
                    }
                })?
            }
            ModelFormat::Json => {
                let mut de = serde_json::Deserializer::from_str(text);
                serde_path_to_error::deserialize(&mut de).map_err(|e| {
                    let field = e.path().to_string();
                    let inner = e.inner().to_string();
                    let hint = if text.contains("NaN") || text.contains("Infinity") {
                        " (JSON has no NaN or Infinity; numbers must be finite)"
                    } else {
                        ""
                    };
                    ModelError::Syntax {
                        message: if field == "." || field.is_empty() {
                            format!("invalid JSON: {inner}{hint}")
                        } else {
                            format!("field `{field}`: {inner}{hint}")
                        },
                        field,
                    }
                })?
            }
        };
        Self::from_raw(raw)
    }

    /// The model as a TOML file of schema `acoss-modal-model/1` that [`ModalModel::parse`]
    /// reads back to the same model.
    pub fn to_toml_string(&self) -> String {
        let mut table = match toml::Table::try_from(self) {
            Ok(t) => t,
            // A ModalModel is plain data (strings, finite numbers, arrays, tables): it always
            // serialises; keep the function total anyway.
            Err(e) => return format!("# cannot serialise model: {e}\n"),
        };
        table.insert("schema".into(), toml::Value::String("acoss-modal-model/1".into()));
        toml::to_string(&table).unwrap_or_else(|e| format!("# cannot serialise model: {e}\n"))
    }

    /// Parses a TOML model (the documented format).
    pub fn from_toml_str(text: &str) -> Result<Self, ModelError> {
        Self::parse(text, ModelFormat::Toml)
    }

    fn from_raw(raw: RawModel) -> Result<Self, ModelError> {
        if let Some(schema) = &raw.schema
            && schema != "acoss-modal-model/1"
        {
            return Err(ModelError::invalid(
                "schema",
                format!("\"{schema}\""),
                "unsupported schema (expected \"acoss-modal-model/1\")",
            ));
        }
        if raw.name.trim().is_empty() {
            return Err(ModelError::invalid("name", "\"\"", "a model needs a name"));
        }
        if raw.inputs.is_empty() {
            return Err(ModelError::invalid("inputs", "[]", "a model needs at least one input"));
        }
        if raw.outputs.is_empty() {
            return Err(ModelError::invalid(
                "outputs",
                "[]",
                "a model needs at least one output",
            ));
        }
        if raw.modes.is_empty() {
            return Err(ModelError::invalid("modes", "[]", "a model needs at least one mode"));
        }
        check_unique_names(raw.inputs.iter().map(|c| c.name.as_str()), "inputs")?;
        check_unique_names(raw.outputs.iter().map(|c| c.name.as_str()), "outputs")?;
        let n_in = raw.inputs.len();
        let n_out = raw.outputs.len();
        if raw.ilas && n_in != n_out {
            return Err(ModelError::invalid(
                "ilas",
                "true",
                format!("an ILAS model needs as many outputs as inputs ({n_out} outputs, {n_in} inputs)"),
            ));
        }

        let mut modes = Vec::with_capacity(raw.modes.len());
        let mut seen = std::collections::BTreeSet::new();
        for (k, m) in raw.modes.into_iter().enumerate() {
            let at = |f: &str| format!("modes[{k}] (id {}).{f}", m.id);
            if !seen.insert(m.id) {
                return Err(ModelError::invalid(at("id"), m.id, "duplicate mode id"));
            }
            if !m.omega_rad_per_s.is_finite() {
                return Err(ModelError::invalid(
                    at("omega_rad_per_s"),
                    m.omega_rad_per_s,
                    "not a finite number",
                ));
            }
            if m.omega_rad_per_s < 0.0 {
                return Err(ModelError::invalid(
                    at("omega_rad_per_s"),
                    num(m.omega_rad_per_s),
                    "natural frequency must be >= 0 rad/s",
                ));
            }
            if !m.zeta.is_finite() {
                return Err(ModelError::invalid(at("zeta"), m.zeta, "not a finite number"));
            }
            if m.zeta < 0.0 {
                return Err(ModelError::invalid(
                    at("zeta"),
                    num(m.zeta),
                    "damping ratio must be >= 0",
                ));
            }
            if m.b.len() != n_in {
                return Err(ModelError::invalid(
                    at("b"),
                    fmt_vec(&m.b),
                    format!("has {} elements, the model has {n_in} inputs", m.b.len()),
                ));
            }
            if let Some(j) = m.b.iter().position(|x| !x.is_finite()) {
                return Err(ModelError::invalid(
                    format!("{}[{j}]", at("b")),
                    m.b[j],
                    "not a finite number",
                ));
            }
            let c = match m.c {
                CField::SameAsB => {
                    if !raw.ilas {
                        return Err(ModelError::invalid(
                            at("c"),
                            "\"b\"",
                            "c = \"b\" is only allowed in an ILAS model (set ilas = true)",
                        ));
                    }
                    m.b.clone()
                }
                CField::Values(c) => {
                    if c.len() != n_out {
                        return Err(ModelError::invalid(
                            at("c"),
                            fmt_vec(&c),
                            format!("has {} elements, the model has {n_out} outputs", c.len()),
                        ));
                    }
                    if let Some(j) = c.iter().position(|x| !x.is_finite()) {
                        return Err(ModelError::invalid(
                            format!("{}[{j}]", at("c")),
                            c[j],
                            "not a finite number",
                        ));
                    }
                    if raw.ilas && c != m.b {
                        return Err(ModelError::invalid(
                            at("c"),
                            fmt_vec(&c),
                            "an ILAS model needs c = b for every mode",
                        ));
                    }
                    c
                }
            };
            for (name, v) in [("printed_b_mag", m.printed_b_mag), ("printed_c_mag", m.printed_c_mag)] {
                if let Some(v) = v
                    && !(v.is_finite() && v >= 0.0)
                {
                    return Err(ModelError::invalid(
                        at(name),
                        v,
                        "a magnitude must be a finite number >= 0",
                    ));
                }
            }
            check_domain(&at, m.omega_rad_per_s, m.zeta, &m.b, &c)?;
            // −0.0 is 0: store +0.0 so no later sign test or log sees a negative zero.
            let plus = |v: Vec<f64>| -> Vec<f64> { v.into_iter().map(|x| x + 0.0).collect() };
            modes.push(Mode {
                id: m.id,
                omega_rad_per_s: m.omega_rad_per_s + 0.0,
                zeta: m.zeta + 0.0,
                b: plus(m.b),
                c: plus(c),
                label: m.label,
                isolator: m.isolator,
                source: m.source,
                note: m.note,
                printed_b_mag: m.printed_b_mag,
                printed_c_mag: m.printed_c_mag,
            });
        }

        let mut groups = Vec::with_capacity(raw.groups.len());
        for (k, g) in raw.groups.into_iter().enumerate() {
            for id in &g.modes {
                if !seen.contains(id) {
                    return Err(ModelError::invalid(
                        format!("groups[{k}] ({}).modes", g.name),
                        id,
                        "no mode with this id",
                    ));
                }
            }
            groups.push(ModeGroup {
                name: g.name,
                axis: g.axis,
                source: g.source,
                modes: g.modes,
            });
        }

        Ok(ModalModel {
            name: raw.name,
            title: raw.title,
            ilas: raw.ilas,
            provenance: Provenance {
                document: raw.provenance.document,
                seed: raw.provenance.seed,
                tables: raw.provenance.tables,
                notes: raw.provenance.notes,
            },
            inputs: raw
                .inputs
                .into_iter()
                .map(|c| InputChannel {
                    name: c.name,
                    unit: c.unit,
                    description: c.description,
                })
                .collect(),
            outputs: raw
                .outputs
                .into_iter()
                .map(|c| OutputChannel {
                    name: c.name,
                    unit: c.unit,
                    kind: c.kind,
                    description: c.description,
                })
                .collect(),
            modes,
            groups,
        })
    }

    /// Number of inputs $n_i$.
    pub fn n_inputs(&self) -> usize {
        self.inputs.len()
    }

    /// Number of outputs $n_o$.
    pub fn n_outputs(&self) -> usize {
        self.outputs.len()
    }

    /// Number of modes.
    pub fn n_modes(&self) -> usize {
        self.modes.len()
    }

    /// The mode with this id.
    pub fn mode(&self, id: u32) -> Option<&Mode> {
        self.modes.iter().find(|m| m.id == id)
    }

    /// The group with this name.
    pub fn group(&self, name: &str) -> Option<&ModeGroup> {
        self.groups.iter().find(|g| g.name == name)
    }

    /// Checks that every mode is asymptotically stable ($\zeta_i\omega_i > 0$), as the
    /// identification analyses need (5-26: "the model must be asymptotically stable or the
    /// residual covariance ... grows without bound").
    pub fn require_stable(&self) -> Result<(), ModelError> {
        for (k, m) in self.modes.iter().enumerate() {
            if m.zeta * m.omega_rad_per_s <= 0.0 {
                return Err(ModelError::invalid(
                    format!("modes[{k}] (id {})", m.id),
                    format!("omega_rad_per_s = {}, zeta = {}", m.omega_rad_per_s, m.zeta),
                    "this analysis needs an asymptotically stable model (zeta * omega > 0 for every mode)",
                ));
            }
        }
        Ok(())
    }

    /// A copy with the damping of every isolator mode set to `zeta` (the Section 2 plots
    /// use 0.005 on the isolator modes "to show the location of mode frequencies").
    pub fn with_isolator_zeta(&self, zeta: f64) -> Self {
        let mut m = self.clone();
        for mode in &mut m.modes {
            if mode.isolator {
                mode.zeta = zeta;
            }
        }
        m
    }

    /// A copy with every output's kind set to `kind`.
    pub fn with_output_kind(&self, kind: OutputKind) -> Self {
        let mut m = self.clone();
        for o in &mut m.outputs {
            o.kind = kind;
        }
        m
    }

    /// A copy keeping only the modes with the given ids, in the model's order.
    pub fn with_modes(&self, ids: &[u32]) -> Self {
        let mut m = self.clone();
        m.modes.retain(|mode| ids.contains(&mode.id));
        m.groups.clear();
        m
    }

    /// A copy with the modes sorted by increasing frequency.
    pub fn sorted_by_frequency(&self) -> Self {
        let mut m = self.clone();
        m.modes.sort_by(|a, b| a.omega_rad_per_s.total_cmp(&b.omega_rad_per_s));
        m
    }

    /// The ids of the `n` lowest-frequency modes, lowest first.
    pub fn lowest_mode_ids(&self, n: usize) -> Vec<u32> {
        self.sorted_by_frequency().modes.iter().take(n).map(|m| m.id).collect()
    }

    /// The single-input single-output model from input `input` to output `output`.
    pub fn siso(&self, input: usize, output: usize) -> Self {
        let mut m = self.clone();
        m.inputs = vec![self.inputs[input].clone()];
        m.outputs = vec![self.outputs[output].clone()];
        m.ilas = self.ilas && input == output;
        for mode in &mut m.modes {
            mode.b = vec![mode.b[input]];
            mode.c = vec![mode.c[output]];
            mode.printed_b_mag = None;
            mode.printed_c_mag = None;
        }
        m
    }
}

fn check_unique_names<'a>(names: impl Iterator<Item = &'a str>, what: &str) -> Result<(), ModelError> {
    let mut seen = std::collections::BTreeSet::new();
    for (k, n) in names.enumerate() {
        if n.trim().is_empty() {
            return Err(ModelError::invalid(
                format!("{what}[{k}].name"),
                "\"\"",
                "a channel needs a name",
            ));
        }
        if !seen.insert(n) {
            return Err(ModelError::invalid(
                format!("{what}[{k}].name"),
                format!("\"{n}\""),
                "duplicate channel name",
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    const MINIMAL: &str = r#"
name = "two-mode"
[[inputs]]
name = "u"
[[outputs]]
name = "y"
kind = "position"
[[modes]]
id = 1
omega_rad_per_s = 1.0
zeta = 0.01
b = [1.0]
c = [2.0]
[[modes]]
id = 2
omega_rad_per_s = 3.0
zeta = 0.02
b = [0.5]
c = [1.0]
"#;

    fn invalid_field(text: &str) -> String {
        match ModalModel::from_toml_str(text) {
            Err(ModelError::Invalid { field, .. }) => field,
            Err(ModelError::Syntax { message, .. }) => {
                panic!("expected Invalid, got Syntax: {message}")
            }
            Ok(_) => panic!("expected an error"),
        }
    }

    #[test]
    fn parses_minimal_model() {
        let m = ModalModel::from_toml_str(MINIMAL).unwrap();
        assert_eq!(m.n_modes(), 2);
        assert_eq!(m.modes[1].c, vec![1.0]);
        assert_eq!(m.outputs[0].kind, OutputKind::Position);
    }

    #[test]
    fn negative_damping_is_named() {
        let text = MINIMAL.replace("zeta = 0.02", "zeta = -0.02");
        assert_eq!(invalid_field(&text), "modes[1] (id 2).zeta");
    }

    #[test]
    fn negative_frequency_is_named() {
        let text = MINIMAL.replace("omega_rad_per_s = 3.0", "omega_rad_per_s = -3.0");
        assert_eq!(invalid_field(&text), "modes[1] (id 2).omega_rad_per_s");
    }

    #[test]
    fn nan_is_named() {
        let text = MINIMAL.replace("zeta = 0.02", "zeta = nan");
        assert_eq!(invalid_field(&text), "modes[1] (id 2).zeta");
        let text = MINIMAL.replace("b = [0.5]", "b = [nan]");
        assert_eq!(invalid_field(&text), "modes[1] (id 2).b[0]");
    }

    #[test]
    fn wrong_length_is_named() {
        let text = MINIMAL.replace("c = [1.0]", "c = [1.0, 2.0]");
        assert_eq!(invalid_field(&text), "modes[1] (id 2).c");
    }

    #[test]
    fn c_alias_needs_ilas() {
        let text = MINIMAL.replace("c = [1.0]", "c = \"b\"");
        assert_eq!(invalid_field(&text), "modes[1] (id 2).c");
    }

    #[test]
    fn syntax_error_reports_line() {
        let text = MINIMAL.replace("zeta = 0.02", "zeta = = 0.02");
        match ModalModel::from_toml_str(&text) {
            Err(ModelError::Syntax { message, .. }) => {
                assert!(message.contains("line"), "{message}")
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn wrong_type_reports_field_path() {
        let text = MINIMAL.replace("zeta = 0.02", "zeta = \"low\"");
        match ModalModel::from_toml_str(&text) {
            Err(ModelError::Syntax { field, .. }) => assert_eq!(field, "modes[1].zeta"),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn unknown_field_rejected() {
        let text = MINIMAL.replace("zeta = 0.02", "zeta = 0.02\nomega = 3.0");
        assert!(matches!(
            ModalModel::from_toml_str(&text),
            Err(ModelError::Syntax { .. })
        ));
    }

    #[test]
    fn json_nan_gets_hint() {
        let json = r#"{"name":"x","inputs":[{"name":"u"}],"outputs":[{"name":"y","kind":"position"}],
            "modes":[{"id":1,"omega_rad_per_s":1.0,"zeta":NaN,"b":[1.0],"c":[1.0]}]}"#;
        match ModalModel::parse(json, ModelFormat::Json) {
            Err(ModelError::Syntax { message, .. }) => {
                assert!(message.contains("NaN"), "{message}")
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn stability_requirement() {
        let m = ModalModel::from_toml_str(MINIMAL).unwrap();
        assert!(m.require_stable().is_ok());
        let text = MINIMAL.replace("zeta = 0.02", "zeta = 0.0");
        let m = ModalModel::from_toml_str(&text).unwrap();
        assert!(m.require_stable().is_err());
    }
}
