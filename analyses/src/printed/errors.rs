//! Printed identification-error tables (ACOSS-16 Tables 6-1..6-7) and their comparison
//! with computed values.
//!
//! # Tolerance
//! A computed value agrees with a printed one when
//! $|x_\text{acoss} - x_\text{printed}| \le \max(\tau|x_\text{printed}|,\ h)$ with $h$ half a
//! unit in the last printed digit (the printed rounding) and $\tau$ the table's relative
//! tolerance (0.1 % for Tables 6-1..6-3, 0.5 % for the absolute errors of Table 6-4, as the
//! acceptance of the identifiability issue states). Relative errors printed with four decimals
//! (e.g. `0.0003`) are therefore compared at their rounding, not at 0.1 %.

use serde::Deserialize;

/// One printed cell.
#[derive(Debug, Clone, PartialEq)]
pub struct Cell {
    /// The text as transcribed (`?` illegible, `0` eliminated, `-` blank).
    pub text: String,
    /// Its value, when legible.
    pub value: Option<f64>,
    /// Half a unit in the last printed digit (0 when not legible).
    pub half_unit: f64,
}

impl Cell {
    /// Parses a transcribed cell.
    pub fn parse(text: &str) -> Result<Self, String> {
        let t = text.trim();
        if t == "?" || t == "-" {
            return Ok(Cell {
                text: t.into(),
                value: None,
                half_unit: 0.0,
            });
        }
        let value: f64 = t
            .parse()
            .map_err(|_| format!("cell `{t}` is not a number, `?` or `-`"))?;
        let (mantissa, exp) = match t.find(['E', 'e']) {
            Some(k) => (
                &t[..k],
                t[k + 1..]
                    .parse::<i32>()
                    .map_err(|_| format!("bad exponent in `{t}`"))?,
            ),
            None => (t, 0),
        };
        let decimals = mantissa.find('.').map_or(0, |k| mantissa.len() - k - 1) as i32;
        let half_unit = 0.5 * 10f64.powi(exp - decimals);
        Ok(Cell {
            text: t.into(),
            value: Some(value),
            half_unit,
        })
    }

    /// Whether `computed` agrees with this cell within `rel_tol` or the printed rounding.
    /// `None` when the cell has no legible value.
    pub fn agrees(&self, computed: f64, rel_tol: f64) -> Option<bool> {
        let v = self.value?;
        Some((computed.abs() - v.abs()).abs() <= (rel_tol * v.abs()).max(self.half_unit * (1.0 + 1e-9)))
    }
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFile {
    schema: String,
    seed: String,
    table: Vec<RawTable>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawTable {
    id: String,
    title: String,
    lines: String,
    model: String,
    analysis: String,
    channels: String,
    params: Vec<String>,
    rows: Vec<String>,
    rel_b_normaliser: String,
    rel_c_normaliser: String,
    inputs: String,
    #[serde(default)]
    group: Option<String>,
    mode: Vec<RawMode>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawMode {
    mode: u32,
    #[serde(default)]
    ratio: Option<String>,
    #[serde(default, rename = "abs_R")]
    abs_r: Option<Vec<String>>,
    #[serde(default, rename = "rel_R")]
    rel_r: Option<Vec<String>>,
    #[serde(default, rename = "abs_W")]
    abs_w: Option<Vec<String>>,
    #[serde(default, rename = "rel_W")]
    rel_w: Option<Vec<String>>,
    #[serde(default, rename = "abs_T")]
    abs_t: Option<Vec<String>>,
    #[serde(default, rename = "rel_T")]
    rel_t: Option<Vec<String>>,
    #[serde(default)]
    exempt: Vec<String>,
    #[serde(default)]
    notes: Vec<(String, String)>,
}

/// How the table's SISO/MIMO channels are chosen from the model.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Channels {
    /// All inputs and outputs.
    All,
    /// One input and one output (single-axis tables).
    Siso {
        /// Input index.
        input: usize,
        /// Output index.
        output: usize,
    },
}

/// One mode's printed errors: `cells[row][param]`.
#[derive(Debug, Clone)]
pub struct PrintedMode {
    /// Mode id.
    pub mode: u32,
    /// Printed RATIO (condition 6-1), if legible.
    pub ratio: Option<String>,
    /// Row names present (e.g. `abs_R`), in order.
    pub rows: Vec<String>,
    /// Cells, `cells[row][param]`.
    pub cells: Vec<Vec<Cell>>,
    /// Parameters exempt from comparison (inferred nominal values).
    pub exempt: Vec<String>,
    /// OCR notes: (`param.row`, note).
    pub notes: Vec<(String, String)>,
}

impl PrintedMode {
    /// The cell of a row and parameter.
    pub fn cell(&self, row: &str, param_index: usize) -> Option<&Cell> {
        let r = self.rows.iter().position(|x| x == row)?;
        self.cells.get(r)?.get(param_index)
    }

    /// The note attached to a cell, if any.
    pub fn note(&self, param: &str, row: &str) -> Option<&str> {
        let key = format!("{param}.{row}");
        self.notes.iter().find(|(k, _)| *k == key).map(|(_, n)| n.as_str())
    }
}

/// One printed error table.
#[derive(Debug, Clone)]
pub struct PrintedErrorTable {
    /// `6-1a`, `6-3`, ….
    pub id: String,
    /// Title as printed.
    pub title: String,
    /// Seed line range.
    pub lines: String,
    /// Seed file.
    pub seed: String,
    /// Embedded model id.
    pub model: String,
    /// `approximate` or `exact`.
    pub analysis: String,
    /// Channel selection.
    pub channels: Channels,
    /// Mode group (single-axis tables).
    pub group: Option<String>,
    /// Parameter names (`w2`, `2zw`, `b1`, …).
    pub params: Vec<String>,
    /// Normaliser of relative c errors as printed (`|c|` or `|c3|`).
    pub rel_c_normaliser: String,
    /// Report inputs in words.
    pub inputs: String,
    /// The modes.
    pub modes: Vec<PrintedMode>,
}

impl PrintedErrorTable {
    /// The printed mode block.
    pub fn mode(&self, id: u32) -> Option<&PrintedMode> {
        self.modes.iter().find(|m| m.mode == id)
    }
}

/// Parses a printed-error-table file (schema `acoss-printed-errors/1`).
pub fn parse_error_tables(text: &str) -> Result<Vec<PrintedErrorTable>, String> {
    let raw: RawFile = toml::from_str(text).map_err(|e| e.to_string())?;
    if raw.schema != "acoss-printed-errors/1" {
        return Err(format!("schema `{}` (expected acoss-printed-errors/1)", raw.schema));
    }
    let mut out = Vec::new();
    for t in raw.table {
        let channels = if t.channels == "all" {
            Channels::All
        } else {
            let parts: Vec<&str> = t.channels.split(':').collect();
            match parts.as_slice() {
                ["siso", i, o] => Channels::Siso {
                    input: i
                        .parse()
                        .map_err(|_| format!("table {}: bad channels `{}`", t.id, t.channels))?,
                    output: o
                        .parse()
                        .map_err(|_| format!("table {}: bad channels `{}`", t.id, t.channels))?,
                },
                _ => return Err(format!("table {}: bad channels `{}`", t.id, t.channels)),
            }
        };
        if t.rel_b_normaliser != "|b|" {
            return Err(format!(
                "table {}: rel_b_normaliser `{}` unsupported",
                t.id, t.rel_b_normaliser
            ));
        }
        let mut modes = Vec::new();
        for m in t.mode {
            let by_row = [
                ("abs_R", &m.abs_r),
                ("rel_R", &m.rel_r),
                ("abs_W", &m.abs_w),
                ("rel_W", &m.rel_w),
                ("abs_T", &m.abs_t),
                ("rel_T", &m.rel_t),
            ];
            let mut rows = Vec::new();
            let mut cells = Vec::new();
            for (name, v) in by_row {
                let Some(v) = v else { continue };
                if !t.rows.iter().any(|r| r == name) {
                    return Err(format!("table {} mode {}: row {name} not declared", t.id, m.mode));
                }
                if v.len() != t.params.len() {
                    return Err(format!(
                        "table {} mode {} row {name}: {} cells for {} parameters",
                        t.id,
                        m.mode,
                        v.len(),
                        t.params.len()
                    ));
                }
                let parsed: Vec<Cell> = v
                    .iter()
                    .map(|s| Cell::parse(s).map_err(|e| format!("table {} mode {} row {name}: {e}", t.id, m.mode)))
                    .collect::<Result<_, _>>()?;
                rows.push(name.to_string());
                cells.push(parsed);
            }
            modes.push(PrintedMode {
                mode: m.mode,
                ratio: m.ratio,
                rows,
                cells,
                exempt: m.exempt,
                notes: m.notes,
            });
        }
        out.push(PrintedErrorTable {
            id: t.id,
            title: t.title,
            lines: t.lines,
            seed: raw.seed.clone(),
            model: t.model,
            analysis: t.analysis,
            channels,
            group: t.group,
            params: t.params,
            rel_c_normaliser: t.rel_c_normaliser,
            inputs: t.inputs,
            modes,
        });
    }
    Ok(out)
}

/// Table 6-5 column.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WorstCaseColumn {
    /// `ts1`/`ts2`.
    pub test_signal: String,
    /// `position`/`rate`.
    pub output: String,
    /// Mode as printed.
    pub mode: String,
    /// Values per parameter.
    pub values: Vec<String>,
    /// OCR notes.
    #[serde(default)]
    pub notes: Vec<(String, String)>,
}

/// Table 6-5.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Table65 {
    /// Seed lines.
    pub lines: String,
    /// $T_{ID}$ (s).
    pub t_id_s: f64,
    /// Parameter names.
    pub params: Vec<String>,
    /// Columns.
    pub column: Vec<WorstCaseColumn>,
}

/// Table 6-6.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Table66 {
    /// Seed lines.
    pub lines: String,
    /// $T_{ID}$ (s).
    pub t_id_s: f64,
    /// Mode as printed.
    pub mode: String,
    /// Parameter names.
    pub params: Vec<String>,
    /// Values.
    pub values: Vec<String>,
    /// Entries whose printed value inherits the rounding of another table:
    /// (parameter, the source value as printed there, explanation).
    #[serde(default)]
    pub source_rounding: Vec<(String, String, String)>,
    /// OCR notes.
    #[serde(default)]
    pub notes: Vec<(String, String)>,
}

/// Table 6-7 row.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Table67Row {
    /// Mode.
    pub mode: u32,
    /// Printed Δω/ω of the pair (on the second mode of each pair).
    #[serde(default)]
    pub delta_omega_over_omega: Option<String>,
    /// Percent increases per parameter.
    pub values: Vec<String>,
    /// OCR notes.
    #[serde(default)]
    pub notes: Vec<(String, String)>,
}

/// Table 6-7.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Table67 {
    /// Seed lines.
    pub lines: String,
    /// Parameter names.
    pub params: Vec<String>,
    /// Rows.
    pub row: Vec<Table67Row>,
}

/// Tables 6-5, 6-6, 6-7 (schema `acoss-printed-worst-case/1`).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WorstCaseTables {
    /// Schema tag.
    pub schema: String,
    /// Seed file.
    pub seed: String,
    /// Table 6-5.
    pub table_6_5: Table65,
    /// Table 6-6.
    pub table_6_6: Table66,
    /// Table 6-7.
    pub table_6_7: Table67,
}

/// Parses Tables 6-5..6-7.
pub fn parse_worst_case(text: &str) -> Result<WorstCaseTables, String> {
    let t: WorstCaseTables = toml::from_str(text).map_err(|e| e.to_string())?;
    if t.schema != "acoss-printed-worst-case/1" {
        return Err(format!("schema `{}` (expected acoss-printed-worst-case/1)", t.schema));
    }
    Ok(t)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cells_and_rounding() {
        let c = Cell::parse("4.9421E-02").unwrap();
        assert_eq!(c.value, Some(4.9421e-2));
        assert!((c.half_unit - 5e-7).abs() < 1e-20);
        let c = Cell::parse("0.0003").unwrap();
        assert!((c.half_unit - 5e-5).abs() < 1e-18);
        assert_eq!(c.agrees(0.00027678, 1e-3), Some(true));
        assert_eq!(c.agrees(0.00036, 1e-3), Some(false));
        assert_eq!(Cell::parse("?").unwrap().agrees(1.0, 1e-3), None);
        assert!(Cell::parse("1.2.3").is_err());
        let c = Cell::parse("1406.4938").unwrap();
        assert!((c.half_unit - 5e-5).abs() < 1e-15);
    }
}
