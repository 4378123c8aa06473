//! Files of other programs: `acoss inspect FILE` (what is inside, as Markdown, JSON or one
//! item as CSV) and `acoss model import FILE` (a modal model from UFF or OP4 mode
//! shapes). The readers are in `acoss_analyses::formats`; here the file is read once,
//! its kind told from the extension or the first bytes, and errors become exit 2.

use crate::cli::{ImportArgs, InspectArgs, InspectFormat};
use crate::error::{BadInput, bad_input};
use acoss_analyses::formats::import::{self, Dof, OutputPick};
use acoss_analyses::formats::{FormatError, mat, op4, summary, uff};
use acoss_analyses::model::OutputKind;
use serde_json::Value;
use std::io::Write;
use std::path::Path;

/// Largest input file read (bytes): far above any modal-test or OP4 file in use, and a
/// guard against reading a device or a runaway file into memory.
pub const MAX_FILE_BYTES: u64 = 2 << 30;

/// The kinds of files read here.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FileKind {
    /// Universal file (`.uff`, `.unv`).
    Uff,
    /// NASTRAN OUTPUT4 (`.op4`).
    Op4,
    /// MATLAB level 5 (`.mat`).
    Mat,
}

/// The kind of `path` from its extension, else from its first bytes.
pub fn kind_of(path: &Path, bytes: &[u8]) -> Option<FileKind> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase());
    match ext.as_deref() {
        Some("uff" | "unv") => return Some(FileKind::Uff),
        Some("op4") => return Some(FileKind::Op4),
        Some("mat") => return Some(FileKind::Mat),
        // acoss's own text formats are never sniffed as something else.
        Some("toml" | "json" | "csv" | "txt") => return None,
        _ => {}
    }
    if bytes.starts_with(b"MATLAB") {
        return Some(FileKind::Mat);
    }
    let head = String::from_utf8_lossy(&bytes[..bytes.len().min(200)]);
    if head
        .lines()
        .find(|l| !l.trim().is_empty())
        .is_some_and(|l| l.trim_end() == "    -1")
    {
        return Some(FileKind::Uff);
    }
    // An ASCII OP4 header: four I8 integers (columns, rows, form, type), then the name.
    let op4_header = |l: &str| {
        l.is_char_boundary(32.min(l.len()))
            && l.len() >= 32
            && l[..32].split_whitespace().count() == 4
            && l[..32].split_whitespace().all(|t| t.parse::<i64>().is_ok())
    };
    if head.lines().next().is_some_and(op4_header)
        || (bytes.len() >= 4 && bytes[..4] == 24u32.to_le_bytes()
            || bytes.len() >= 4 && bytes[..4] == 24u32.to_be_bytes())
    {
        return Some(FileKind::Op4);
    }
    None
}

/// Reads a file whole, refusing directories and files beyond [`MAX_FILE_BYTES`].
pub fn read_bytes(path: &Path, what: &str) -> anyhow::Result<Vec<u8>> {
    let shown = path.display();
    let meta = std::fs::metadata(path).map_err(|e| BadInput(format!("{shown}: cannot read {what}: {e}")))?;
    if meta.is_dir() {
        return bad_input(format!("{shown}: is a directory, expected a {what}"));
    }
    if meta.len() > MAX_FILE_BYTES {
        return bad_input(format!(
            "{shown}: {} bytes: larger than the {} bytes acoss reads",
            meta.len(),
            MAX_FILE_BYTES
        ));
    }
    std::fs::read(path).map_err(|e| BadInput(format!("{shown}: cannot read {what}: {e}")).into())
}

fn fe(e: FormatError) -> anyhow::Error {
    BadInput(e.to_string()).into()
}

/// A file read and parsed.
pub enum Parsed {
    /// Universal file.
    Uff(uff::UffFile),
    /// OP4 matrices.
    Op4(Vec<op4::Op4Matrix>),
    /// MAT arrays.
    Mat(Vec<mat::MatArray>),
}

/// Reads and parses `path` (a universal, OP4 or MAT file).
pub fn parse(path: &Path) -> anyhow::Result<Parsed> {
    let bytes = read_bytes(path, "file")?;
    let shown = path.display().to_string();
    match kind_of(path, &bytes) {
        Some(FileKind::Uff) => uff::read(&bytes, &shown).map(Parsed::Uff).map_err(fe),
        Some(FileKind::Op4) => op4::read(&bytes, &shown).map(Parsed::Op4).map_err(fe),
        Some(FileKind::Mat) => mat::read(&bytes, &shown).map(Parsed::Mat).map_err(fe),
        None => bad_input(format!(
            "{shown}: not a universal file (.uff/.unv), NASTRAN OUTPUT4 (.op4) or MATLAB (.mat) file by its extension or its first bytes"
        )),
    }
}

/// `acoss inspect`.
pub fn inspect(a: InspectArgs, out: &mut dyn Write) -> anyhow::Result<()> {
    let shown = a.file.display().to_string();
    let parsed = parse(&a.file)?;
    let items: Vec<Value> = match &parsed {
        Parsed::Uff(f) => summary::uff_summary(f),
        Parsed::Op4(m) => summary::op4_summary(m),
        Parsed::Mat(m) => summary::mat_summary(m),
    };
    if let Some(k) = a.item {
        if k >= items.len() {
            return bad_input(format!(
                "option --item = {k}: {shown} holds items 0..{}",
                items.len().saturating_sub(1)
            ));
        }
        let text = match (&parsed, a.format) {
            (_, InspectFormat::Json) => format!("{}\n", serde_json::to_string_pretty(&items[k])?),
            (_, InspectFormat::Md) => md(&shown, &items[k..=k]),
            (Parsed::Uff(f), InspectFormat::Csv) => summary::dataset_csv(&f.datasets[k]),
            (Parsed::Op4(m), InspectFormat::Csv) => {
                let m = &m[k];
                if m.rows.saturating_mul(m.cols) > op4::MAX_DENSE {
                    return bad_input(format!(
                        "option --item = {k}: matrix {} is {}×{}: too large to print as CSV",
                        m.name, m.rows, m.cols
                    ));
                }
                summary::matrix_csv(m.rows, m.cols, &|r, c| m.at(c * m.rows + r), m.is_complex())
            }
            (Parsed::Mat(m), InspectFormat::Csv) => {
                let a = &m[k];
                summary::matrix_csv(
                    a.rows,
                    a.cols,
                    &|r, c| (a.re[c * a.rows + r], a.im.as_ref().map_or(0.0, |v| v[c * a.rows + r])),
                    a.im.is_some(),
                )
            }
        };
        out.write_all(text.as_bytes())?;
        return Ok(());
    }
    match a.format {
        InspectFormat::Json => writeln!(out, "{}", serde_json::to_string_pretty(&Value::Array(items))?)?,
        InspectFormat::Md => out.write_all(md(&shown, &items).as_bytes())?,
        InspectFormat::Csv => {
            return bad_input(
                "option --format csv prints one item: add --item K (the position in `acoss inspect FILE`)",
            );
        }
    }
    Ok(())
}

fn cell(v: &Value) -> String {
    match v {
        Value::String(s) => s.clone(),
        Value::Number(n) => n
            .as_f64()
            .map(|x| acoss_analyses::fmt::short(x, 6))
            .unwrap_or_else(|| n.to_string()),
        Value::Object(o) if o.contains_key("n") => format!("{} values", o["n"]),
        Value::Array(a) if a.len() > 6 => {
            let head: Vec<String> = a.iter().take(5).map(cell).collect();
            format!("{}, … ({} in all)", head.join(", "), a.len())
        }
        Value::Array(a) => a.iter().map(cell).collect::<Vec<_>>().join(", "),
        other => other.to_string(),
    }
}

/// A Markdown table per item: its scalar fields, then its arrays' sizes.
fn md(file: &str, items: &[Value]) -> String {
    let mut s = format!("# {file}\n\n| # | item | contents |\n|---|---|---|\n");
    for (i, it) in items.iter().enumerate() {
        let Value::Object(o) = it else { continue };
        let index = o.get("index").and_then(Value::as_u64).unwrap_or(i as u64);
        let head = match (o.get("type"), o.get("name")) {
            (Some(t), _) => format!("UFF {t}"),
            (None, Some(n)) => format!(
                "{} ({}×{}{})",
                cell(n),
                o["rows"],
                o["cols"],
                if o["complex"] == true { ", complex" } else { "" }
            ),
            _ => String::new(),
        };
        let body: Vec<String> = o
            .iter()
            .filter(|(k, _)| {
                !matches!(
                    k.as_str(),
                    "index" | "type" | "name" | "rows" | "cols" | "complex" | "first" | "last"
                )
            })
            .filter(|(_, v)| !matches!(v, Value::String(s) if s.is_empty() || s == "NONE"))
            .map(|(k, v)| format!("{k} {}", cell(v)))
            .collect();
        s.push_str(&format!(
            "| {index} | {head} | {} |\n",
            body.join("; ").replace('|', "/")
        ));
    }
    s
}

fn parse_range(s: &str) -> Option<(usize, usize)> {
    let (a, b) = s.split_once('-').unwrap_or((s, s));
    let (a, b) = (a.trim().parse().ok()?, b.trim().parse().ok()?);
    (a >= 1 && b >= a).then_some((a, b))
}

fn parse_outputs(list: &[String]) -> anyhow::Result<Vec<OutputPick>> {
    list.iter()
        .map(|s| {
            let (dof, kind) = match s.rsplit_once(':') {
                Some((d, "rate" | "velocity")) => (d, OutputKind::Rate),
                Some((d, "acceleration" | "accel")) => (d, OutputKind::Acceleration),
                Some((d, "displacement" | "position")) => (d, OutputKind::Position),
                _ => (s.as_str(), OutputKind::Position),
            };
            match Dof::parse(dof) {
                Some(d) => Ok(OutputPick { dof: d, kind }),
                None => bad_input(format!(
                    "option --outputs: `{s}`: expected NODE:DIR[:rate|acceleration] (DIR x y z rx ry rz or 1-6) or a matrix ROW (1-based)"
                )),
            }
        })
        .collect()
}

/// `acoss model import`.
pub fn import(a: &ImportArgs, out: &mut dyn Write) -> anyhow::Result<()> {
    let shown = a.file.display().to_string();
    let set = match parse(&a.file)? {
        Parsed::Uff(f) => import::uff_mode_set(&f, &shown).map_err(fe)?,
        Parsed::Op4(m) => import::op4_mode_set(&m, &shown).map_err(fe)?,
        Parsed::Mat(_) => {
            return bad_input(format!(
                "{shown}: a MAT file holds matrices, not mode shapes: use it as a controller (--controller), or import UFF 55/2414 or OP4 lambda+phg / kxx+mxx"
            ));
        }
    };
    let range = match &a.modes {
        None => None,
        Some(s) => Some(parse_range(s).ok_or_else(|| {
            BadInput(format!(
                "option --modes = \"{s}\": expected FIRST-LAST (1-based, e.g. 7-20) or one number"
            ))
        })?),
    };
    let inputs: Vec<Dof> = a
        .inputs
        .iter()
        .map(|s| {
            Dof::parse(s).ok_or_else(|| {
                BadInput(format!(
                    "option --inputs: `{s}`: expected NODE:DIR (DIR x y z rx ry rz or 1-6) or a matrix ROW (1-based)"
                ))
            })
        })
        .collect::<Result<_, _>>()?;
    let outputs = parse_outputs(&a.outputs)?;
    let name = a.name.clone().unwrap_or_else(|| {
        a.file
            .file_stem()
            .map(|s| s.to_string_lossy().replace(' ', "_"))
            .unwrap_or_else(|| "imported".into())
    });
    let model = import::modal_model(&set, &name, range, &inputs, &outputs, a.damping).map_err(|e| {
        // The library names the option field; say it as the flag.
        let msg = e
            .to_string()
            .replace(": option: damping:", ": option --damping:")
            .replace(": option: modes:", ": option --modes:");
        anyhow::Error::new(BadInput(msg))
    })?;
    let text = model.to_toml_string();
    // The written model must load as any other model file does.
    // A file's modes can fall outside the ranges a model may hold (ω above 1e9 rad/s,
    // shape values beyond 1e20): that is the file's content, exit 2 with the field.
    acoss_analyses::model::ModalModel::parse(&text, acoss_analyses::model::ModelFormat::Toml).map_err(|e| {
        BadInput(format!(
            "{shown}: the imported model is outside the ranges a model may hold (see `acoss model show`): {e}; choose other --modes or DOFs"
        ))
    })?;
    let mut o = acoss_viz::Outputs::new();
    o.add(a.out.clone(), text.into_bytes());
    o.commit().map_err(crate::error::output_error)?;
    let hz = |w: f64| acoss_analyses::fmt::short(w / (2.0 * std::f64::consts::PI), 5);
    let top = model.modes.last().map_or(0.0, |m| m.omega_rad_per_s);
    writeln!(
        out,
        "{}: {} modes ({}–{} Hz), {} inputs, {} outputs from {}; shapes {}",
        a.out.display(),
        model.n_modes(),
        hz(model.modes.first().map_or(0.0, |m| m.omega_rad_per_s)),
        hz(top),
        model.n_inputs(),
        model.n_outputs(),
        set.source,
        set.normalisation
    )?;
    // Rigid-body modes come out of an eigensolver as rounding of zero (λ ≈ ε·λ_max).
    let rigid = model.modes.iter().filter(|m| m.omega_rad_per_s < 1e-6 * top).count();
    if rigid > 0 && a.modes.is_none() {
        writeln!(
            out,
            "note: the {rigid} lowest modes are below 1e-6 of the highest frequency (rigid-body modes, eigenvalues at rounding level); --modes {}-{} leaves them out",
            rigid + 1,
            model.n_modes()
        )?;
    }
    Ok(())
}

/// `acoss verify DIR`: completes interrupted commits of dead runs, removes their
/// temporaries, then checks every manifest (`<id>.json` → sizes and SHA-256 of the set's
/// other files). Exit 2 naming the torn sets.
pub fn verify(dir: &Path, out: &mut dyn Write) -> anyhow::Result<()> {
    if !dir.is_dir() {
        return bad_input(format!("{}: not a directory", dir.display()));
    }
    let r = acoss_viz::files::recover(dir).map_err(crate::error::output_error)?;
    for j in &r.completed {
        writeln!(out, "completed an interrupted commit ({})", j.display())?;
    }
    if !r.removed.is_empty() {
        writeln!(out, "removed {} temporaries of killed runs", r.removed.len())?;
    }
    let sets =
        acoss_viz::files::verify_dir(dir).map_err(|e| BadInput(format!("{}: cannot read: {e}", dir.display())))?;
    let torn: Vec<&acoss_viz::files::SetCheck> = sets.iter().filter(|s| !s.problems.is_empty()).collect();
    writeln!(
        out,
        "{}: {} complete output sets, {} torn",
        dir.display(),
        sets.len() - torn.len(),
        torn.len()
    )?;
    if torn.is_empty() {
        return Ok(());
    }
    let list: Vec<String> = torn
        .iter()
        .map(|s| {
            format!(
                "{} ({})",
                s.manifest
                    .file_name()
                    .map(|n| n.to_string_lossy().to_string())
                    .unwrap_or_default(),
                s.problems.join("; ")
            )
        })
        .collect();
    bad_input(format!("{}: torn output sets: {}", dir.display(), list.join(" | ")))
}
