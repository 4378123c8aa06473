//! Printed values of the source documents and their comparison with computed ones.
//!
//! A printed number carries its significant digits; acoss agrees with it when its own
//! value, rounded to that many significant digits, equals the printed value — or, where
//! the report itself rounds loosely (its `≈`), when the relative deviation is within the
//! documented `rel_tol` whose reason is recorded beside the number.

pub mod errors;

use serde::{Deserialize, Serialize};

/// One printed value with its provenance.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct PrintedValue {
    /// Key the analysis uses.
    pub id: String,
    /// Symbol as in the report.
    pub symbol: String,
    /// Report equation(s) the value comes from.
    pub equation: String,
    /// The number as printed.
    pub printed: f64,
    /// Significant digits printed.
    pub digits: u32,
    /// Unit.
    pub unit: String,
    /// Where it is printed.
    pub source: String,
    /// OCR resolution, if any.
    #[serde(default)]
    pub ocr: Option<String>,
    /// Relative tolerance replacing the rounding test where the report rounds loosely.
    #[serde(default)]
    pub rel_tol: Option<f64>,
    /// Why `rel_tol` is needed.
    #[serde(default)]
    pub tol_reason: Option<String>,
}

/// A set of printed values (one table).
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct PrintedTable {
    /// Schema tag, `acoss-printed-values/1`.
    pub schema: String,
    /// Table name, e.g. `Table 3-2`.
    pub table: String,
    /// Seed file.
    pub seed: String,
    /// The values.
    pub values: Vec<PrintedValue>,
}

impl PrintedTable {
    /// Parses the TOML asset.
    pub fn from_toml_str(text: &str) -> Result<Self, String> {
        toml::from_str(text).map_err(|e| e.to_string())
    }

    /// The value with this id.
    pub fn get(&self, id: &str) -> Option<&PrintedValue> {
        self.values.iter().find(|v| v.id == id)
    }
}

/// Rounds `x` to `digits` significant digits.
pub fn round_sig(x: f64, digits: u32) -> f64 {
    if x == 0.0 || !x.is_finite() {
        return x;
    }
    let e = x.abs().log10().floor() as i32;
    let scale = 10f64.powi(digits as i32 - 1 - e);
    (x * scale).round() / scale
}

/// Outcome of comparing a computed value with its printed counterpart.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Comparison {
    /// Key.
    pub id: String,
    /// Printed value.
    pub printed: f64,
    /// Computed value.
    pub computed: f64,
    /// (computed − printed)/printed.
    pub rel_dev: f64,
    /// Computed value rounded to the printed digits.
    pub computed_rounded: f64,
    /// Whether they agree (rounding test, or `rel_tol` where documented).
    pub agrees: bool,
    /// How agreement was decided.
    pub criterion: String,
}

/// Compares `computed` with a printed value.
pub fn compare(p: &PrintedValue, computed: f64) -> Comparison {
    let rounded = round_sig(computed, p.digits);
    let rel_dev = (computed - p.printed) / p.printed;
    let (agrees, criterion) = match p.rel_tol {
        Some(tol) => (rel_dev.abs() <= tol, format!("|rel. dev.| <= {tol} (report rounds)")),
        None => (
            (rounded - p.printed).abs() <= 1e-12 * p.printed.abs(),
            format!("equal at {} significant digit(s)", p.digits),
        ),
    };
    Comparison {
        id: p.id.clone(),
        printed: p.printed,
        computed,
        rel_dev,
        computed_rounded: rounded,
        agrees,
        criterion,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rounding() {
        assert_eq!(round_sig(3.77e-4, 1), 4e-4);
        assert_eq!(round_sig(0.40569, 1), 0.4);
        assert_eq!(round_sig(14.24, 2), 14.0);
        assert_eq!(round_sig(0.70716, 3), 0.707);
        assert_eq!(round_sig(-2.36e-13, 2), -2.4e-13);
    }
}
