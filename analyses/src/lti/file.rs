//! State-space files: a plant or a controller as TOML or JSON, schema `acoss-state-space/1`.
//!
//! # Purpose
//! The exchange format of controllers and plants between acoss commands and other tools:
//! `acoss lqg --save-controller K.toml` writes one, `acoss nyquist --controller K.toml`
//! and `acoss pzmap --controller K.toml` read one.
//!
//! # Format
//! ```toml
//! schema = "acoss-state-space/1"
//! name = "lqg-compensator"
//! description = "LQG/LTR compensator of acoss lqg"
//! time = "continuous"          # or "discrete", then dt = sample time in seconds
//! feedback = "negative"        # u = −K y (the Nyquist test's det[I + KG]); or "positive"
//! a = [[-1.0, 0.0], [0.0, -2.0]]   # n × n, row by row
//! b = [[1.0], [1.0]]               # n × m
//! c = [[1.0, 1.0]]                 # p × n
//! d = [[0.0]]                      # p × m (optional: zeros)
//! [[inputs]]                       # optional, m entries
//! name = "y1"
//! unit = "m"
//! [[outputs]]                      # optional, p entries
//! name = "u1"
//! unit = "N·m"
//! ```
//! A static gain has no states: leave out `a`, `b`, `c` (or give empty arrays) and give `d`.
//! Matrices are lists of rows. Every problem is a [`StateSpaceFileError`] naming the field
//! (`c[2][0]`), the value and the requirement; parsing never panics.

use super::ss::StateSpace;
use faer::Mat;
use serde::{Deserialize, Serialize};

/// The schema name.
pub const SCHEMA: &str = "acoss-state-space/1";

/// Continuous or discrete time.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub enum TimeDomain {
    /// $\dot x = Ax + Bu$.
    Continuous,
    /// $x_{k+1} = Ax_k + Bu_k$ with sample time `dt_s` seconds.
    Discrete {
        /// Sample time (s).
        dt_s: f64,
    },
}

/// The sign of the feedback a controller file is meant for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Feedback {
    /// $u = -Ky$: the loop $L = KG$, closed-loop determinant $\det[I + KG]$.
    Negative,
    /// $u = +Ky$: the same loop with $-K$.
    Positive,
}

/// A named channel.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Channel {
    /// Name.
    pub name: String,
    /// Unit.
    #[serde(default)]
    pub unit: String,
}

/// A state-space system read from (or to be written to) a file.
#[derive(Debug, Clone, PartialEq)]
pub struct StateSpaceFile {
    /// Name.
    pub name: String,
    /// Free text.
    pub description: String,
    /// Continuous or discrete.
    pub time: TimeDomain,
    /// For a controller: the sign convention.
    pub feedback: Feedback,
    /// The matrices.
    pub ss: StateSpace,
    /// Input channels (`m`).
    pub inputs: Vec<Channel>,
    /// Output channels (`p`).
    pub outputs: Vec<Channel>,
}

/// Why a state-space file was rejected.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StateSpaceFileError {
    /// Not valid TOML/JSON or a field of the wrong type.
    #[error("{0}")]
    Syntax(String),
    /// A field with a value the system cannot have.
    #[error("field `{field}` = {value}: {reason}")]
    Invalid {
        /// Field path.
        field: String,
        /// Offending value.
        value: String,
        /// Requirement.
        reason: String,
    },
}

fn invalid(field: impl Into<String>, value: impl Into<String>, reason: impl Into<String>) -> StateSpaceFileError {
    StateSpaceFileError::Invalid {
        field: field.into(),
        value: value.into(),
        reason: reason.into(),
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Raw {
    schema: Option<String>,
    #[serde(default)]
    name: String,
    #[serde(default)]
    description: String,
    #[serde(default)]
    time: Option<String>,
    dt: Option<f64>,
    #[serde(default)]
    feedback: Option<Feedback>,
    #[serde(default)]
    a: Vec<Vec<f64>>,
    #[serde(default)]
    b: Vec<Vec<f64>>,
    #[serde(default)]
    c: Vec<Vec<f64>>,
    d: Option<Vec<Vec<f64>>>,
    #[serde(default)]
    inputs: Vec<Channel>,
    #[serde(default)]
    outputs: Vec<Channel>,
}

#[derive(Serialize)]
struct RawOut<'a> {
    schema: &'static str,
    name: &'a str,
    description: &'a str,
    time: &'static str,
    #[serde(skip_serializing_if = "Option::is_none")]
    dt: Option<f64>,
    feedback: Feedback,
    a: Vec<Vec<f64>>,
    b: Vec<Vec<f64>>,
    c: Vec<Vec<f64>>,
    d: Vec<Vec<f64>>,
    inputs: &'a [Channel],
    outputs: &'a [Channel],
}

/// Largest number of states a file may declare (a 10⁴-state dense A is 800 MB).
pub const MAX_STATES: usize = 5000;
/// Largest number of inputs or outputs.
pub const MAX_CHANNELS: usize = 1000;

fn rows(m: &Mat<f64>) -> Vec<Vec<f64>> {
    (0..m.nrows())
        .map(|i| (0..m.ncols()).map(|j| m[(i, j)]).collect())
        .collect()
}

/// A matrix from rows, checking that it is `nr × nc` and finite.
fn matrix(field: &str, v: &[Vec<f64>], nr: usize, nc: usize, what: &str) -> Result<Mat<f64>, StateSpaceFileError> {
    if v.len() != nr {
        return Err(invalid(
            field,
            format!("{} rows", v.len()),
            format!("needs {nr} rows ({what})"),
        ));
    }
    for (i, r) in v.iter().enumerate() {
        if r.len() != nc {
            return Err(invalid(
                format!("{field}[{i}]"),
                format!("{} entries", r.len()),
                format!("needs {nc} columns ({what})"),
            ));
        }
        for (j, x) in r.iter().enumerate() {
            if !x.is_finite() {
                return Err(invalid(format!("{field}[{i}][{j}]"), format!("{x}"), "must be finite"));
            }
        }
    }
    Ok(Mat::from_fn(nr, nc, |i, j| v[i][j]))
}

impl StateSpaceFile {
    /// A continuous-time system with default channel names (`u1..`, `y1..`).
    pub fn continuous(name: &str, description: &str, ss: StateSpace) -> Self {
        let inputs = (0..ss.n_inputs())
            .map(|j| Channel {
                name: format!("u{}", j + 1),
                unit: String::new(),
            })
            .collect();
        let outputs = (0..ss.n_outputs())
            .map(|i| Channel {
                name: format!("y{}", i + 1),
                unit: String::new(),
            })
            .collect();
        StateSpaceFile {
            name: name.into(),
            description: description.into(),
            time: TimeDomain::Continuous,
            feedback: Feedback::Negative,
            ss,
            inputs,
            outputs,
        }
    }

    /// Parses and validates a file; `json` selects JSON instead of TOML.
    pub fn parse(text: &str, json: bool) -> Result<Self, StateSpaceFileError> {
        let raw: Raw = if json {
            let mut de = serde_json::Deserializer::from_str(text);
            serde_path_to_error::deserialize(&mut de)
                .map_err(|e| StateSpaceFileError::Syntax(format!("field `{}`: {}", e.path(), e.inner())))?
        } else {
            let de = toml::Deserializer::parse(text)
                .map_err(|e| StateSpaceFileError::Syntax(format!("invalid TOML: {}", e.message().trim_end())))?;
            serde_path_to_error::deserialize(de).map_err(|e| {
                StateSpaceFileError::Syntax(format!("field `{}`: {}", e.path(), e.inner().message().trim_end()))
            })?
        };
        Self::from_raw(raw)
    }

    fn from_raw(raw: Raw) -> Result<Self, StateSpaceFileError> {
        if let Some(s) = &raw.schema
            && s != SCHEMA
        {
            return Err(invalid("schema", format!("\"{s}\""), format!("expected \"{SCHEMA}\"")));
        }
        let n = raw.a.len();
        if n > MAX_STATES {
            return Err(invalid(
                "a",
                format!("{n} rows"),
                format!("at most {MAX_STATES} states"),
            ));
        }
        // Sizes: m from b (or d, or the inputs), p from c (or d, or the outputs).
        let m = raw
            .b
            .first()
            .map(|r| r.len())
            .or_else(|| raw.d.as_ref().and_then(|d| d.first().map(|r| r.len())))
            .unwrap_or(raw.inputs.len());
        let p = if !raw.c.is_empty() {
            raw.c.len()
        } else {
            raw.d.as_ref().map_or(raw.outputs.len(), |d| d.len())
        };
        if m == 0 || p == 0 {
            return Err(invalid(
                if m == 0 { "b" } else { "c" },
                "[]",
                "a system needs at least one input and one output (give b and c, or d for a static gain)",
            ));
        }
        if m > MAX_CHANNELS || p > MAX_CHANNELS {
            return Err(invalid(
                if m > MAX_CHANNELS { "b" } else { "c" },
                format!("{} channels", m.max(p)),
                format!("at most {MAX_CHANNELS} inputs and outputs"),
            ));
        }
        let a = matrix("a", &raw.a, n, n, "A is n × n")?;
        let b = matrix("b", &raw.b, n, m, "B is n × m: one row per state")?;
        let c = matrix(
            "c",
            &raw.c,
            if n == 0 { 0 } else { p },
            n,
            "C is p × n: one column per state",
        )?;
        let c = if n == 0 { Mat::zeros(p, 0) } else { c };
        let d = match &raw.d {
            Some(d) => matrix("d", d, p, m, "D is p × m")?,
            None => Mat::zeros(p, m),
        };
        let time = match (raw.time.as_deref(), raw.dt) {
            (None | Some("continuous"), None) => TimeDomain::Continuous,
            (Some("continuous"), Some(dt)) => {
                return Err(invalid(
                    "dt",
                    format!("{dt}"),
                    "a continuous-time system has no dt (set time = \"discrete\")",
                ));
            }
            (None | Some("discrete"), Some(dt)) => {
                if !(dt.is_finite() && dt > 0.0) {
                    return Err(invalid(
                        "dt",
                        format!("{dt}"),
                        "the sample time must be finite and > 0 s",
                    ));
                }
                TimeDomain::Discrete { dt_s: dt }
            }
            (Some("discrete"), None) => {
                return Err(invalid(
                    "dt",
                    "missing",
                    "a discrete-time system needs its sample time dt in seconds",
                ));
            }
            (Some(other), _) => {
                return Err(invalid(
                    "time",
                    format!("\"{other}\""),
                    "expected \"continuous\" or \"discrete\"",
                ));
            }
        };
        let check_channels = |field: &str, ch: &[Channel], k: usize| -> Result<(), StateSpaceFileError> {
            if !ch.is_empty() && ch.len() != k {
                return Err(invalid(
                    field,
                    format!("{} entries", ch.len()),
                    format!("the matrices have {k} {field}"),
                ));
            }
            Ok(())
        };
        check_channels("inputs", &raw.inputs, m)?;
        check_channels("outputs", &raw.outputs, p)?;
        let ss = StateSpace { a, b, c, d };
        let mut f = StateSpaceFile::continuous(&raw.name, &raw.description, ss);
        f.time = time;
        f.feedback = raw.feedback.unwrap_or(Feedback::Negative);
        if !raw.inputs.is_empty() {
            f.inputs = raw.inputs;
        }
        if !raw.outputs.is_empty() {
            f.outputs = raw.outputs;
        }
        if f.name.trim().is_empty() {
            f.name = "state-space".into();
        }
        Ok(f)
    }

    /// The system as `u = −K y` would use it: for a positive-feedback file, $-C$, $-D$.
    pub fn negative_feedback_ss(&self) -> StateSpace {
        match self.feedback {
            Feedback::Negative => self.ss.clone(),
            Feedback::Positive => StateSpace {
                c: -&self.ss.c,
                d: -&self.ss.d,
                ..self.ss.clone()
            },
        }
    }

    /// The TOML text (parsed back by [`StateSpaceFile::parse`] to the same system).
    pub fn to_toml_string(&self) -> String {
        let (time, dt) = match self.time {
            TimeDomain::Continuous => ("continuous", None),
            TimeDomain::Discrete { dt_s } => ("discrete", Some(dt_s)),
        };
        let out = RawOut {
            schema: SCHEMA,
            name: &self.name,
            description: &self.description,
            time,
            dt,
            feedback: self.feedback,
            a: rows(&self.ss.a),
            b: rows(&self.ss.b),
            // A static gain (n = 0) has C with no rows, as the reader wants it.
            c: if self.ss.a.nrows() == 0 {
                Vec::new()
            } else {
                rows(&self.ss.c)
            },
            d: rows(&self.ss.d),
            inputs: &self.inputs,
            outputs: &self.outputs,
        };
        toml::to_string(&out).unwrap_or_else(|e| format!("# cannot serialise: {e}\n"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_and_static_gain() {
        let ss = StateSpace::new(
            Mat::from_fn(2, 2, |i, j| if i == j { -(i as f64) - 1.0 } else { 0.25 }),
            Mat::from_fn(2, 1, |i, _| i as f64 + 0.5),
            Mat::from_fn(3, 2, |i, j| (i * 2 + j) as f64 * 0.1 - 0.2),
            Mat::from_fn(3, 1, |i, _| i as f64 * 1e-3),
        )
        .unwrap();
        let f = StateSpaceFile::continuous("k", "test", ss);
        let back = StateSpaceFile::parse(&f.to_toml_string(), false).unwrap();
        assert_eq!(back, f);
        let g = StateSpaceFile::parse("d = [[2.0, 0.0], [0.0, 3.0]]\n", false).unwrap();
        assert_eq!((g.ss.n_states(), g.ss.n_inputs(), g.ss.n_outputs()), (0, 2, 2));
        assert_eq!(g.ss.d[(1, 1)], 3.0);
    }

    #[test]
    fn errors_name_the_field() {
        let e = StateSpaceFile::parse("a = [[1.0]]\nb = [[1.0]]\nc = [[1.0, 2.0]]\n", false).unwrap_err();
        assert!(e.to_string().contains("field `c[0]`"), "{e}");
        let e =
            StateSpaceFile::parse("a = [[1.0]]\nb = [[1.0]]\nc = [[1.0]]\ntime = \"discrete\"\n", false).unwrap_err();
        assert!(e.to_string().contains("dt"), "{e}");
        let e = StateSpaceFile::parse(
            "{\"a\": [[1.0]], \"b\": [[1.0]], \"c\": [[1.0]], \"d\": [[1.0, 2.0]]}",
            true,
        )
        .unwrap_err();
        assert!(e.to_string().contains("field `d[0]`"), "{e}");
        let e = StateSpaceFile::parse("a = [[1.0]]\nb = [[1.0]]\nc = [[1.0]]\nkind = 3\n", false).unwrap_err();
        assert!(e.to_string().contains("kind"), "{e}");
        assert!(StateSpaceFile::parse("b = []\n", false).is_err());
    }
}
