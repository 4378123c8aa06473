//! The catalogue of named analyses: every figure and table acoss reproduces (or says why it
//! cannot), with the source item it corresponds to and the function that computes it.

pub mod cases;
pub mod control;
pub mod ident;
pub mod likelihood;
pub mod sigma;
pub mod table_3_2;

use crate::context::Ctx;
use acoss_viz::Figure;
use serde_json::Value;

/// How faithfully an item is reproduced.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    /// Computed from the published inputs; printed numbers are matched.
    Reproduced,
    /// Computed with a documented difference from the report (e.g. a model that is not
    /// public replaced by the published modes).
    Approximated,
    /// Needs data that is not public.
    NotPossible,
}

impl Status {
    /// Lower-case name.
    pub fn as_str(self) -> &'static str {
        match self {
            Status::Reproduced => "reproduced",
            Status::Approximated => "approximated",
            Status::NotPossible => "not possible",
        }
    }
}

/// Whether an item is a figure or a table.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// Writes `<id>.rrd`, `.png`, `.csv`, `.json`.
    Figure,
    /// Writes `<id>.md`, `.csv`, `.json`; printable with `acoss table`.
    Table,
}

/// A computed table.
#[derive(Debug, Clone)]
pub struct Table {
    /// Id.
    pub id: String,
    /// Title.
    pub title: String,
    /// Column names (CSV header).
    pub header: Vec<String>,
    /// Rows.
    pub rows: Vec<Vec<String>>,
    /// Markdown text after the table (notes, OCR resolutions).
    pub notes_md: String,
    /// Machine-readable record.
    pub json: Value,
}

impl Table {
    /// Markdown rendering.
    pub fn markdown(&self) -> String {
        let header: Vec<&str> = self.header.iter().map(String::as_str).collect();
        let mut s = acoss_viz::csv::table_markdown(&self.title, &header, &self.rows);
        if !self.notes_md.is_empty() {
            s.push('\n');
            s.push_str(&self.notes_md);
            if !s.ends_with('\n') {
                s.push('\n');
            }
        }
        s
    }

    /// CSV rendering.
    pub fn csv(&self) -> String {
        let header: Vec<&str> = self.header.iter().map(String::as_str).collect();
        acoss_viz::csv::table_csv(&header, &self.rows)
    }
}

/// What an analysis produces.
#[derive(Debug, Clone)]
pub enum Product {
    /// A figure and its JSON record.
    Figure(Box<Figure>, Value),
    /// A table.
    Table(Table),
    /// A surface over a 2-D grid (3-D mesh, heat map, slices) and its JSON record.
    Surface(Box<acoss_viz::surface::SurfaceFigure>, Value),
    /// Plane panels (pole–zero maps, Nyquist contours) and line panels, with its JSON record.
    Plane(Box<acoss_viz::plane::PlaneFigure>, Value),
    /// Animated mode shapes (3-D) with 2-D projections for the PNG, and its JSON record.
    Structure(Box<acoss_viz::structure::StructureFigure>, Value),
    /// Time series on a `time` timeline, and its JSON record.
    Timeline(Box<acoss_viz::timeline::TimelineFigure>, Value),
}

/// The function computing an item.
pub type RunFn = fn(&Ctx) -> anyhow::Result<Product>;

/// One catalogue entry.
#[derive(Debug, Clone, Copy)]
pub struct Entry {
    /// Id used on the command line and as the file stem.
    pub id: &'static str,
    /// The source item, e.g. `ACOSS-16 Fig. 3-8`.
    pub reproduces: &'static str,
    /// Figure or table.
    pub kind: Kind,
    /// Status.
    pub status: Status,
    /// What differs from the source, or why it is not possible.
    pub note: &'static str,
    /// The computation (`None` for items that are not possible).
    pub run: Option<RunFn>,
}

/// Every entry, in the order `acoss list` and `acoss reproduce` use.
pub fn entries() -> Vec<Entry> {
    let mut v = Vec::new();
    v.extend(sigma::entries());
    v.extend(table_3_2::entries());
    v.extend(ident::entries());
    v.extend(likelihood::entries());
    v.extend(control::entries());
    v.extend(cases::entries());
    v.extend(not_possible());
    v
}

/// Finds an entry by id.
pub fn find(id: &str) -> Option<Entry> {
    entries().into_iter().find(|e| e.id == id)
}

fn not_possible() -> Vec<Entry> {
    const CONCEPTS: &str =
        "influence coefficients at nodes 46, 42, 43 and of the node-11 shakers (concepts 1, 2, 6) are not printed";
    const LOS: &str = "needs the node-46 disturbance and LOS/DEFOCUS influence coefficients of the 84-mode NASTRAN model, which are not public";
    vec![
        Entry {
            id: "fig-2-2",
            reproduces: "ACOSS-16 Figs. 2-2a..c (disturbance to LOS/DEFOCUS)",
            kind: Kind::Figure,
            status: Status::NotPossible,
            note: LOS,
            run: None,
        },
        Entry {
            id: "fig-2-4",
            reproduces: "ACOSS-16 Figs. 2-4a..c (concept 1 loop transmissions)",
            kind: Kind::Figure,
            status: Status::NotPossible,
            note: CONCEPTS,
            run: None,
        },
        Entry {
            id: "fig-2-5",
            reproduces: "ACOSS-16 Fig. 2-5 (concept 1 singular values)",
            kind: Kind::Figure,
            status: Status::NotPossible,
            note: CONCEPTS,
            run: None,
        },
        Entry {
            id: "fig-2-6",
            reproduces: "ACOSS-16 Figs. 2-6a..c (concept 2 loop transmissions)",
            kind: Kind::Figure,
            status: Status::NotPossible,
            note: CONCEPTS,
            run: None,
        },
        Entry {
            id: "fig-2-7",
            reproduces: "ACOSS-16 Fig. 2-7 (concept 2 singular values)",
            kind: Kind::Figure,
            status: Status::NotPossible,
            note: CONCEPTS,
            run: None,
        },
        Entry {
            id: "fig-2-12",
            reproduces: "ACOSS-16 Figs. 2-12a..c (concept 6 loop transmissions)",
            kind: Kind::Figure,
            status: Status::NotPossible,
            note: CONCEPTS,
            run: None,
        },
        Entry {
            id: "fig-2-13",
            reproduces: "ACOSS-16 Fig. 2-13 (concept 6 singular values)",
            kind: Kind::Figure,
            status: Status::NotPossible,
            note: CONCEPTS,
            run: None,
        },
        Entry {
            id: "fig-6-2",
            reproduces: "ACOSS-16 Fig. 6-2 (closed-loop disturbance to LOS)",
            kind: Kind::Figure,
            status: Status::NotPossible,
            note: LOS,
            run: None,
        },
        Entry {
            id: "fig-6-20",
            reproduces: "ACOSS-16 Figs. 6-20a..c (closed-loop disturbance to LOS)",
            kind: Kind::Figure,
            status: Status::NotPossible,
            note: LOS,
            run: None,
        },
    ]
}

/// Builds the common part of a figure's JSON record.
pub fn json_header(entry_id: &str, reproduces: &str, title: &str) -> serde_json::Map<String, Value> {
    let mut m = serde_json::Map::new();
    m.insert("id".into(), Value::from(entry_id));
    m.insert("title".into(), Value::from(title));
    m.insert("reproduces".into(), Value::from(reproduces));
    m.insert(
        "generator".into(),
        Value::from(format!("acoss {}", env!("CARGO_PKG_VERSION"))),
    );
    m
}

/// A "nice" axis step: 1, 2 or 5 times a power of ten, not below `x`.
pub fn nice_step(x: f64) -> f64 {
    let e = 10f64.powf(x.log10().floor());
    let m = x / e;
    let k = if m <= 1.0 {
        1.0
    } else if m <= 2.0 {
        2.0
    } else if m <= 5.0 {
        5.0
    } else {
        10.0
    };
    k * e
}
