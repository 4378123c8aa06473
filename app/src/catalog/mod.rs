//! The catalogue: every figure and table acoss reproduces (or says why it cannot), as one
//! typed registry. An entry names its id, the source item, its status and the preset it
//! runs — a study of `acoss-analyses` with fixed settings that the command-line options
//! may change. This module and its children are wiring only: the numerics are in
//! `acoss_analyses::studies`, the figures in `acoss_viz`.

pub mod cases;
pub mod control;
pub mod ident;
pub mod likelihood;
pub mod ocm;
pub mod records;
pub mod sigma;
pub mod table_3_2;

use crate::context::{AnalysisOptions, Ctx, Opt};
use crate::error::bad_input;
use acoss_analyses::plot::FigureData;
use acoss_analyses::studies::{FigureStudy, TableStudy};
use serde::Serialize;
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

impl Kind {
    /// Lower-case name.
    pub fn as_str(self) -> &'static str {
        match self {
            Kind::Figure => "figure",
            Kind::Table => "table",
        }
    }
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
        let mut s = acoss_viz::table::table_markdown(&self.title, &header, &self.rows);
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
        acoss_viz::table::table_csv(&header, &self.rows)
    }
}

/// A computed figure.
#[derive(Debug, Clone)]
pub struct Figure {
    /// Id.
    pub id: String,
    /// Title (`<id>: <caption>`).
    pub title: String,
    /// Prose of the text panel.
    pub about_md: String,
    /// What is plotted.
    pub figure: FigureData,
    /// Machine-readable record.
    pub json: Value,
}

/// What an analysis produces.
#[derive(Debug, Clone)]
pub enum Product {
    /// A figure and its JSON record.
    Figure(Box<Figure>),
    /// A table.
    Table(Table),
}

/// What an entry runs: a study family with its fixed settings.
#[derive(Debug, Clone)]
pub enum Preset {
    /// Needs data that is not public.
    NotPossible,
    /// A σ plot (`acoss sigma`).
    Sigma(sigma::SigmaPreset),
    /// A Bode plot (`acoss bode`).
    Bode(sigma::BodePreset),
    /// Table 3-2.
    Table32,
    /// Loop analysis and LQG design (Section 6).
    Control(control::ControlPreset),
    /// Identifiability (Sections 5, 6).
    Ident(ident::IdentPreset),
    /// Expected-likelihood surfaces (Section 4).
    Likelihood(likelihood::LikelihoodPreset),
    /// The CASES workflow.
    Cases(cases::CasesPreset),
    /// The optimal-control model of the human operator (seed 001).
    Ocm(ocm::OcmPreset),
    /// Identification from records: Monte Carlo, add one mode at a time.
    Records(records::RecordsPreset),
}

/// One catalogue entry.
#[derive(Debug, Clone)]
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
    /// What it runs.
    pub preset: Preset,
}

/// The name a run is written under and the source item it reproduces (empty for a verb
/// on the user's own data).
#[derive(Debug, Clone, Copy)]
pub struct Item<'a> {
    /// File stem and id in the record.
    pub id: &'a str,
    /// The source item, or empty.
    pub reproduces: &'a str,
}

/// What an entry does with `--model`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ModelUse {
    /// A modal model replaces the default truth.
    Modal,
    /// A structure file (geometry and mode shapes) replaces the default structure.
    Structure,
    /// No model is used; the reason is shown when `--model` is given.
    None(&'static str),
}

impl Preset {
    /// The options the preset uses (including [`Opt::Model`] when it takes a model).
    pub fn accepts(&self) -> Vec<Opt> {
        match self {
            Preset::NotPossible | Preset::Table32 | Preset::Ocm(_) => Vec::new(),
            Preset::Sigma(_) | Preset::Bode(_) => vec![Opt::Model],
            Preset::Control(p) => control::accepts(p),
            Preset::Ident(p) => ident::accepts(p),
            Preset::Likelihood(_) => likelihood::accepts(),
            Preset::Cases(p) => cases::accepts(p),
            Preset::Records(p) => records::accepts(p),
        }
    }

    /// What `--model` means for this preset.
    pub fn model_use(&self) -> ModelUse {
        match self {
            Preset::NotPossible => ModelUse::None("the item is not possible"),
            Preset::Table32 => ModelUse::None(
                "Table 3-2 is computed from the sizing inputs of ACOSS-16 Section 3 (eqs. 2-3, 3-24..3-33), not from a modal model",
            ),
            Preset::Ident(p) => ident::model_use(p),
            Preset::Cases(p) => cases::model_use(p),
            Preset::Ocm(_) => ModelUse::None(ocm::NO_MODEL),
            Preset::Records(_) => ModelUse::None(records::NO_MODEL),
            Preset::Sigma(_) | Preset::Bode(_) | Preset::Control(_) | Preset::Likelihood(_) => ModelUse::Modal,
        }
    }
}

impl Entry {
    /// Refuses every option the entry does not use (exit 2), naming the option, the entry
    /// and what it accepts — an option never silently does nothing.
    pub fn check_options(&self, o: &AnalysisOptions) -> anyhow::Result<()> {
        let accepts = self.preset.accepts();
        for opt in Opt::ALL {
            if !opt.given(o) || accepts.contains(&opt) {
                continue;
            }
            if opt == Opt::Model
                && let ModelUse::None(why) = self.preset.model_use()
            {
                return bad_input(format!("option --model: `{}` does not use a model: {why}", self.id));
            }
            let list: Vec<&str> = accepts.iter().map(|a| a.flag()).collect();
            return bad_input(format!(
                "option {}: `{}` does not use it ({})",
                opt.flag(),
                self.id,
                if list.is_empty() {
                    "it takes no options".to_string()
                } else {
                    format!("it accepts {}", list.join(", "))
                }
            ));
        }
        Ok(())
    }

    /// Whether the entry can run.
    pub fn runnable(&self) -> bool {
        !matches!(self.preset, Preset::NotPossible)
    }

    /// Computes the entry.
    pub fn run(&self, ctx: &Ctx) -> anyhow::Result<Product> {
        self.preset.run(
            &Item {
                id: self.id,
                reproduces: self.reproduces,
            },
            ctx,
        )
    }
}

impl Preset {
    /// Runs the preset as `item` (a catalogue entry, or a verb under its output name).
    pub fn run(&self, item: &Item<'_>, ctx: &Ctx) -> anyhow::Result<Product> {
        let e = item;
        match self {
            Preset::NotPossible => bad_input(format!("`{}` ({}) is not possible", e.id, e.reproduces)),
            Preset::Sigma(p) => sigma::run_sigma(e, p, ctx),
            Preset::Bode(p) => sigma::run_bode(e, p, ctx),
            Preset::Table32 => table_3_2::run(e, ctx),
            Preset::Control(p) => control::run(e, p, ctx),
            Preset::Ident(p) => ident::run(e, p, ctx),
            Preset::Likelihood(p) => likelihood::run(e, p, ctx),
            Preset::Cases(p) => cases::run(e, p, ctx),
            Preset::Ocm(p) => ocm::run(e, p, ctx),
            Preset::Records(p) => records::run(e, p, ctx),
        }
    }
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
    v.extend(ocm::entries());
    v.extend(records::entries());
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
    let e = |id, reproduces, note| Entry {
        id,
        reproduces,
        kind: Kind::Figure,
        status: Status::NotPossible,
        note,
        preset: Preset::NotPossible,
    };
    vec![
        e("fig-2-2", "ACOSS-16 Figs. 2-2a..c (disturbance to LOS/DEFOCUS)", LOS),
        e(
            "fig-2-4",
            "ACOSS-16 Figs. 2-4a..c (concept 1 loop transmissions)",
            CONCEPTS,
        ),
        e("fig-2-5", "ACOSS-16 Fig. 2-5 (concept 1 singular values)", CONCEPTS),
        e(
            "fig-2-6",
            "ACOSS-16 Figs. 2-6a..c (concept 2 loop transmissions)",
            CONCEPTS,
        ),
        e("fig-2-7", "ACOSS-16 Fig. 2-7 (concept 2 singular values)", CONCEPTS),
        e(
            "fig-2-12",
            "ACOSS-16 Figs. 2-12a..c (concept 6 loop transmissions)",
            CONCEPTS,
        ),
        e("fig-2-13", "ACOSS-16 Fig. 2-13 (concept 6 singular values)", CONCEPTS),
        e("fig-6-2", "ACOSS-16 Fig. 6-2 (closed-loop disturbance to LOS)", LOS),
        e(
            "fig-6-20",
            "ACOSS-16 Figs. 6-20a..c (closed-loop disturbance to LOS)",
            LOS,
        ),
    ]
}

/// Builds the common part of a record: id, title, source item, generator.
pub fn json_header(entry_id: &str, reproduces: &str, title: &str) -> serde_json::Map<String, Value> {
    let mut m = serde_json::Map::new();
    m.insert("id".into(), Value::from(entry_id));
    m.insert("title".into(), Value::from(title));
    if !reproduces.is_empty() {
        m.insert("reproduces".into(), Value::from(reproduces));
    }
    m.insert(
        "generator".into(),
        Value::from(format!("acoss {}", env!("CARGO_PKG_VERSION"))),
    );
    m
}

/// The JSON of a record: the header, then every field of the record.
pub fn record_json<R: Serialize>(id: &str, reproduces: &str, title: &str, record: &R) -> anyhow::Result<Value> {
    let mut j = json_header(id, reproduces, title);
    match serde_json::to_value(record)? {
        Value::Object(o) => j.extend(o),
        other => {
            j.insert("record".into(), other);
        }
    }
    Ok(Value::Object(j))
}

/// The product of a figure study run as entry `e` (or a verb named `id`).
pub fn figure_product<R: Serialize>(id: &str, reproduces: &str, st: FigureStudy<R>) -> anyhow::Result<Product> {
    let title = format!("{id}: {}", st.caption);
    let json = record_json(id, reproduces, &title, &st.record)?;
    Ok(Product::Figure(Box::new(Figure {
        id: id.to_string(),
        title,
        about_md: st.about_md,
        figure: st.figure,
        json,
    })))
}

/// The product of a table study.
pub fn table_product<R: Serialize>(id: &str, reproduces: &str, st: TableStudy<R>) -> anyhow::Result<Product> {
    let json = record_json(id, reproduces, &st.title, &st.record)?;
    Ok(Product::Table(Table {
        id: id.to_string(),
        title: st.title,
        header: st.header,
        rows: st.rows,
        notes_md: st.notes_md,
        json,
    }))
}
