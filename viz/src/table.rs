//! The data a figure plots, as a table: written as the figure's CSV and logged into its
//! recording (entity `/table`, one row per entry of the `row` timeline), so that the
//! recording carries exactly the numbers of the CSV.
//!
//! Numbers use Rust's shortest round-trip formatting (the CSV loses nothing); NaN is an
//! empty cell (a gap).

use acoss_analyses::plot::{FigureData, Part};
use std::fmt::Write;

/// A column.
#[derive(Debug, Clone, PartialEq)]
pub enum ColumnData {
    /// Numbers.
    Num(Vec<f64>),
    /// Text (set names, category labels).
    Text(Vec<String>),
}

impl ColumnData {
    /// Number of entries.
    pub fn len(&self) -> usize {
        match self {
            ColumnData::Num(v) => v.len(),
            ColumnData::Text(v) => v.len(),
        }
    }

    /// Whether it is empty.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// A named column.
#[derive(Debug, Clone, PartialEq)]
pub struct Column {
    /// Name, with the unit in it.
    pub name: String,
    /// Values.
    pub data: ColumnData,
}

/// How numbers are written.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NumberStyle {
    /// Shortest round trip, positional (`0.0012`).
    Plain,
    /// Shortest round trip, scientific (`1.2e-3`).
    Scientific,
}

/// A table of equally long columns.
#[derive(Debug, Clone, PartialEq)]
pub struct DataTable {
    /// Columns, the first one the x axis.
    pub columns: Vec<Column>,
    /// Number format of the CSV.
    pub style: NumberStyle,
}

impl DataTable {
    /// Number of rows.
    pub fn rows(&self) -> usize {
        self.columns.first().map_or(0, |c| c.data.len())
    }

    /// Checks that the columns are equally long, their names unique and their numbers not
    /// +∞ (a result that overflowed; never plotted), and that no numeric column is all
    /// gaps (a curve that failed everywhere). A NaN is a gap; −∞ is the logarithm of an
    /// exact zero (σ₃ = 0 of a rank-2 plant in dB), drawn as a gap and written as `-inf`.
    pub fn validate(&self) -> Result<(), String> {
        let n = self.rows();
        let mut names = std::collections::BTreeSet::new();
        for c in &self.columns {
            if c.data.len() != n {
                return Err(format!("column `{}` has {} rows, expected {n}", c.name, c.data.len()));
            }
            if !names.insert(c.name.as_str()) {
                return Err(format!("duplicate column `{}`", c.name));
            }
            if let ColumnData::Num(v) = &c.data {
                if let Some(i) = v.iter().position(|x| *x == f64::INFINITY) {
                    return Err(format!(
                        "column `{}` row {} is {}: a result overflowed",
                        c.name,
                        i + 1,
                        v[i]
                    ));
                }
                if n > 0 && v.iter().all(|x| x.is_nan()) {
                    return Err(format!("column `{}` has no finite value in {n} rows", c.name));
                }
            }
        }
        Ok(())
    }

    /// The CSV text.
    pub fn csv(&self) -> String {
        let mut out = String::new();
        let header: Vec<String> = self.columns.iter().map(|c| field(&c.name)).collect();
        out.push_str(&header.join(","));
        out.push('\n');
        for i in 0..self.rows() {
            for (k, c) in self.columns.iter().enumerate() {
                if k > 0 {
                    out.push(',');
                }
                match &c.data {
                    ColumnData::Num(v) => out.push_str(&num(v[i], self.style)),
                    ColumnData::Text(v) => out.push_str(&field(&v[i])),
                }
            }
            out.push('\n');
        }
        out
    }
}

/// Quotes a CSV field if needed (RFC 4180).
pub fn field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// Formats a number for CSV (empty for NaN).
pub fn num(x: f64, style: NumberStyle) -> String {
    if x.is_nan() {
        String::new()
    } else {
        match style {
            NumberStyle::Plain => format!("{x}"),
            NumberStyle::Scientific => format!("{x:e}"),
        }
    }
}

/// A table as CSV: header then rows, every field quoted as needed.
pub fn table_csv(header: &[&str], rows: &[Vec<String>]) -> String {
    let mut out = String::new();
    out.push_str(&header.iter().map(|h| field(h)).collect::<Vec<_>>().join(","));
    out.push('\n');
    for r in rows {
        out.push_str(&r.iter().map(|f| field(f)).collect::<Vec<_>>().join(","));
        out.push('\n');
    }
    out
}

/// A table as GitHub-flavoured Markdown.
pub fn table_markdown(title: &str, header: &[&str], rows: &[Vec<String>]) -> String {
    let mut out = String::new();
    if !title.is_empty() {
        let _ = writeln!(out, "### {title}\n");
    }
    let _ = writeln!(out, "| {} |", header.join(" | "));
    let _ = writeln!(
        out,
        "|{}|",
        header.iter().map(|_| " --- ").collect::<Vec<_>>().join("|")
    );
    for r in rows {
        let cells: Vec<String> = r.iter().map(|c| c.replace('|', "\\|")).collect();
        let _ = writeln!(out, "| {} |", cells.join(" | "));
    }
    out
}

/// A table written beside the main one (`<id>-<suffix>.csv`), e.g. the slices of a surface.
#[derive(Debug, Clone, PartialEq)]
pub struct ExtraTable {
    /// File suffix.
    pub suffix: String,
    /// The table.
    pub table: DataTable,
}

/// Long format `part,set,frame,x,y` of planes and line panels together.
struct Long {
    part: Vec<String>,
    set: Vec<String>,
    frame: Vec<String>,
    x: Vec<f64>,
    y: Vec<f64>,
}

impl Long {
    fn push(&mut self, part: &str, set: &str, frame: &str, x: f64, y: f64) {
        self.part.push(part.to_string());
        self.set.push(set.to_string());
        self.frame.push(frame.to_string());
        self.x.push(x);
        self.y.push(y);
    }

    fn add(&mut self, p: &Part) {
        match p {
            Part::Plane(pl) => {
                for c in &pl.curves {
                    for &(x, y) in &c.points {
                        self.push(&pl.name, &c.csv, "", x, y);
                    }
                }
                for s in &pl.sets {
                    for q in &s.points {
                        self.push(&pl.name, &s.csv, "", q.x, q.y);
                    }
                }
                if let Some(a) = &pl.animation {
                    for f in &a.frames {
                        for s in &f.sets {
                            for q in &s.points {
                                self.push(&pl.name, &s.csv, &f.index.to_string(), q.x, q.y);
                            }
                        }
                    }
                }
            }
            Part::Lines(l) => {
                for panel in &l.panels {
                    for c in &panel.curves {
                        for (&x, &y) in l.xs.iter().zip(&c.y) {
                            self.push(&panel.name, &c.csv, "", x, y);
                        }
                    }
                }
            }
            Part::Bars(b) => {
                for panel in &b.panels {
                    for s in &panel.series {
                        for (k, &v) in s.values.iter().enumerate() {
                            self.push(&panel.name, &s.csv, "", k as f64, v);
                        }
                    }
                }
            }
            Part::Surface(_) | Part::Structure(_) => {}
        }
    }

    fn table(self) -> DataTable {
        DataTable {
            columns: vec![
                Column {
                    name: "part".into(),
                    data: ColumnData::Text(self.part),
                },
                Column {
                    name: "set".into(),
                    data: ColumnData::Text(self.set),
                },
                Column {
                    name: "frame".into(),
                    data: ColumnData::Text(self.frame),
                },
                Column {
                    name: "x".into(),
                    data: ColumnData::Num(self.x),
                },
                Column {
                    name: "y".into(),
                    data: ColumnData::Num(self.y),
                },
            ],
            style: NumberStyle::Scientific,
        }
    }
}

fn lines_table(l: &acoss_analyses::plot::LinePlot) -> DataTable {
    let mut columns = vec![Column {
        name: l.x.csv.clone(),
        data: ColumnData::Num(l.xs.clone()),
    }];
    for p in &l.panels {
        for c in &p.curves {
            columns.push(Column {
                name: c.csv.clone(),
                data: ColumnData::Num(c.y.clone()),
            });
        }
    }
    DataTable {
        columns,
        style: NumberStyle::Plain,
    }
}

fn surface_table(s: &acoss_analyses::plot::SurfacePlot) -> DataTable {
    let n = s.xs.len() * s.ys.len();
    let (mut x, mut y, mut v, mut d) = (
        Vec::with_capacity(n),
        Vec::with_capacity(n),
        Vec::with_capacity(n),
        Vec::with_capacity(n),
    );
    for i in 0..s.xs.len() {
        for j in 0..s.ys.len() {
            x.push(s.xs[i]);
            y.push(s.ys[j]);
            v.push(s.values[i][j]);
            if let Some((_, shown)) = &s.shown {
                d.push(shown[i][j]);
            }
        }
    }
    let mut columns = vec![
        Column {
            name: s.x.csv.clone(),
            data: ColumnData::Num(x),
        },
        Column {
            name: s.y.csv.clone(),
            data: ColumnData::Num(y),
        },
        Column {
            name: s.value.csv.clone(),
            data: ColumnData::Num(v),
        },
    ];
    if let Some((q, _)) = &s.shown {
        columns.push(Column {
            name: q.csv.clone(),
            data: ColumnData::Num(d),
        });
    }
    DataTable {
        columns,
        style: NumberStyle::Scientific,
    }
}

fn bars_table(b: &acoss_analyses::plot::BarPlot) -> DataTable {
    let mut columns = vec![Column {
        name: b.category.csv.clone(),
        data: ColumnData::Text(b.categories.clone()),
    }];
    for p in &b.panels {
        for s in &p.series {
            columns.push(Column {
                name: s.csv.clone(),
                data: ColumnData::Num(s.values.clone()),
            });
        }
    }
    DataTable {
        columns,
        style: NumberStyle::Plain,
    }
}

fn structure_table(s: &acoss_analyses::plot::StructurePlot) -> DataTable {
    let st = &s.structure;
    let u = &st.length_unit;
    let mut columns = vec![Column {
        name: "node".into(),
        data: ColumnData::Num((0..st.nodes.len()).map(|k| k as f64).collect()),
    }];
    for (d, axis) in ["x", "y", "z"].iter().enumerate() {
        columns.push(Column {
            name: format!("{axis}_{u}"),
            data: ColumnData::Num(st.nodes.iter().map(|p| p[d]).collect()),
        });
    }
    for (k, m) in st.modes.iter().enumerate() {
        for (d, axis) in ["x", "y", "z"].iter().enumerate() {
            columns.push(Column {
                name: format!("mode{}_d{axis}_{u}", k + 1),
                data: ColumnData::Num(m.shape.iter().map(|p| p[d]).collect()),
            });
        }
    }
    DataTable {
        columns,
        style: NumberStyle::Plain,
    }
}

/// The figure's main table and the tables written beside it.
pub fn figure_tables(fig: &FigureData) -> (DataTable, Vec<ExtraTable>) {
    let parts = &fig.parts;
    if let Some(Part::Surface(s)) = parts.iter().find(|p| matches!(p, Part::Surface(_))) {
        // Each further line plot goes to `<id>-<its first panel's name>.csv`, each further
        // surface (a heat map) to `<id>-<its name>.csv`.
        let extras = parts
            .iter()
            .filter_map(|p| match p {
                Part::Lines(l) => Some(ExtraTable {
                    suffix: l.panels.first().map_or_else(|| "lines".to_string(), |p| p.name.clone()),
                    table: lines_table(l),
                }),
                Part::Surface(o) if !std::ptr::eq(o, s) => Some(ExtraTable {
                    suffix: o.name.clone(),
                    table: surface_table(o),
                }),
                _ => None,
            })
            .collect();
        return (surface_table(s), extras);
    }
    match parts.as_slice() {
        [Part::Lines(l)] => (lines_table(l), vec![]),
        [Part::Bars(b)] => (bars_table(b), vec![]),
        [Part::Structure(s)] => (structure_table(s), vec![]),
        _ => {
            let mut long = Long {
                part: vec![],
                set: vec![],
                frame: vec![],
                x: vec![],
                y: vec![],
            };
            for p in parts {
                long.add(p);
            }
            (long.table(), vec![])
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_quotes_and_gaps() {
        let t = DataTable {
            columns: vec![
                Column {
                    name: "a,b".into(),
                    data: ColumnData::Text(vec!["x\"y".into(), "z".into()]),
                },
                Column {
                    name: "v".into(),
                    data: ColumnData::Num(vec![f64::NAN, 1.5]),
                },
            ],
            style: NumberStyle::Plain,
        };
        assert_eq!(t.csv(), "\"a,b\",v\n\"x\"\"y\",\nz,1.5\n");
        assert!(t.validate().is_ok());
        // +∞ (an overflow) and a column of gaps only are refused; −∞ (log of a zero) is not.
        let with = |v: Vec<f64>| DataTable {
            columns: vec![Column {
                name: "v".into(),
                data: ColumnData::Num(v),
            }],
            style: NumberStyle::Plain,
        };
        assert!(with(vec![1.0, f64::INFINITY]).validate().unwrap_err().contains("row 2"));
        assert!(
            with(vec![f64::NAN, f64::NAN])
                .validate()
                .unwrap_err()
                .contains("no finite value")
        );
        assert!(with(vec![f64::NEG_INFINITY, 0.0]).validate().is_ok());
    }
}
