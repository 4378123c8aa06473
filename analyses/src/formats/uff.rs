//! Universal files (UFF/UNV): the datasets of modal testing and finite-element exchange.
//!
//! # Format
//! A universal file is a sequence of datasets, each between two delimiter lines `    -1`
//! (I6). The first line of a dataset is its number (I6), for the binary function record
//! `58b` followed by byte order, floating-point format, the number of ASCII header lines
//! and the number of bytes of binary data. Records are Fortran fixed-format lines (fields
//! run into each other: `-3.111111E+03-1.111110E+05` is two numbers of E13.5; exponents
//! may be written with `D`). The layouts are those of the I-DEAS universal file
//! documentation (Siemens, "Universal File Datasets Summary") as pyuff 2.5.8 reads them.
//!
//! Datasets read: 151 (header), 164 (units), 15 and 2411 (nodes), 18 and 2420 (coordinate
//! systems), 82 (trace lines), 2412 (elements), 55 (data at nodes: normal modes, complex
//! modes, frequency responses), 58 and 58b (function at a DOF: time histories, FRFs,
//! spectra; real or complex, single or double, even or uneven abscissa), 2414 (analysis
//! results at nodes). Others are kept as [`Dataset::Other`] with their lines.
//!
//! # Units
//! Dataset 164 gives the factors that convert the file's units to SI
//! (`length`, `force`, `temperature`); readers keep values as written and report the
//! factors ([`Units164`]); [`UffFile::length_to_si`] gives the length factor.
//!
//! # Safety
//! Counts read from the file are checked against the data that follows before anything is
//! allocated; the binary block of 58b must fit the file. Errors name the dataset (by
//! position and number), the line and the field.

use super::FormatError;

/// Node of datasets 15 and 2411.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Node {
    /// Label.
    pub id: i64,
    /// Definition coordinate system.
    pub def_cs: i64,
    /// Displacement coordinate system.
    pub disp_cs: i64,
    /// Colour.
    pub color: i64,
    /// Coordinates in the file's length unit.
    pub xyz: [f64; 3],
}

/// A coordinate system of datasets 18 or 2420.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct CoordSystem {
    /// Label.
    pub id: i64,
    /// Type (0 Cartesian, 1 cylindrical, 2 spherical).
    pub kind: i64,
    /// Name.
    pub name: String,
    /// Dataset 18: origin, a point on +x, a point in the +xz plane. Dataset 2420: the
    /// 4 × 3 transformation matrix rows.
    pub values: Vec<f64>,
}

/// An element of dataset 2412.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Element {
    /// Label.
    pub id: i64,
    /// FE descriptor id (11 rod, 21 beam, 91 thin-shell triangle, 94 quad, 111 tetra, …).
    pub fe_type: i64,
    /// Colour.
    pub color: i64,
    /// Node labels.
    pub nodes: Vec<i64>,
}

/// Dataset 164.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Units164 {
    /// Units code (1 SI, 2 BG, 3 MG, 4 BA, 5 MM (mm, kN?), 6 CM, 7 IN, 8 GM, 9 user, …).
    pub code: i64,
    /// Description.
    pub description: String,
    /// Temperature mode (1 absolute, 2 relative).
    pub temp_mode: i64,
    /// File length unit → SI (m): divide file values by this to get metres.
    pub length: f64,
    /// Force factor.
    pub force: f64,
    /// Temperature factor.
    pub temp: f64,
    /// Temperature offset.
    pub temp_offset: f64,
}

/// Dataset 55: data at nodes.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Modal55 {
    /// The five id lines.
    pub ids: [String; 5],
    /// Model type, analysis type (2 normal mode, 3 complex eigenvalue first order,
    /// 5 frequency response, 7 complex eigenvalue second order), data characteristic
    /// (2 translation, 3 translation + rotation), specific data type, data type (2 real,
    /// 5 complex), values per node.
    pub header: [i64; 6],
    /// Integer analysis parameters (load case, mode or frequency step, …).
    pub ints: Vec<i64>,
    /// Real analysis parameters (normal mode: frequency Hz, modal mass, viscous and
    /// hysteretic damping; complex: eigenvalue re/im, modal A re/im, modal B re/im).
    pub reals: Vec<f64>,
    /// Node labels.
    pub nodes: Vec<i64>,
    /// Values, node-major: `values_per_node` (real) or `2·values_per_node` (re, im) per node.
    pub values: Vec<f64>,
}

impl Modal55 {
    /// Analysis type.
    pub fn analysis_type(&self) -> i64 {
        self.header[1]
    }
    /// Whether complex.
    pub fn is_complex(&self) -> bool {
        self.header[4] == 5
    }
    /// Values per node.
    pub fn per_node(&self) -> usize {
        self.header[5].max(0) as usize
    }
    /// Frequency (Hz) of a normal mode or a frequency-response step, or |eigenvalue|/2π.
    pub fn freq_hz(&self) -> Option<f64> {
        match self.analysis_type() {
            2 | 5 => self.reals.first().copied(),
            3 | 7 => {
                let (re, im) = (*self.reals.first()?, *self.reals.get(1)?);
                Some((re * re + im * im).sqrt() / (2.0 * std::f64::consts::PI))
            }
            _ => None,
        }
    }
}

/// Dataset 58: a function at a DOF.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Function58 {
    /// The five id lines.
    pub ids: [String; 5],
    /// Function type (1 time response, 2 auto spectrum, 3 cross spectrum, 4 FRF, …).
    pub func_type: i64,
    /// Function id, version, load case.
    pub func_id: i64,
    /// Response entity name, node, direction.
    pub rsp: (String, i64, i64),
    /// Reference entity name, node, direction.
    pub reference: (String, i64, i64),
    /// Ordinate data type (2 real single, 4 real double, 5 complex single, 6 complex double).
    pub ord_data_type: i64,
    /// Number of points.
    pub num_pts: usize,
    /// 1 even abscissa, 0 uneven.
    pub abscissa_spacing: i64,
    /// Abscissa minimum and increment.
    pub abscissa_min: f64,
    /// Increment.
    pub abscissa_inc: f64,
    /// Axis label and units label of abscissa, ordinate, ordinate denominator, z.
    pub axes: [(String, String); 4],
    /// Whether the data were binary (58b).
    pub binary: bool,
    /// Abscissa values.
    pub x: Vec<f64>,
    /// Ordinates: real, or interleaved (re, im).
    pub data: Vec<f64>,
}

impl Function58 {
    /// Whether complex.
    pub fn is_complex(&self) -> bool {
        matches!(self.ord_data_type, 5 | 6)
    }
}

/// Dataset 2414: analysis results.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Results2414 {
    /// Analysis dataset label.
    pub label: i64,
    /// Name.
    pub name: String,
    /// Location (1 data at nodes, 2 at elements, 3 at nodes on elements, 5 at points).
    pub location: i64,
    /// The five id lines.
    pub ids: [String; 5],
    /// Model type, analysis type (2 normal mode, 5 frequency response …), data
    /// characteristic (1 scalar, 2 3-DOF translation, 3 6-DOF), result type, data type
    /// (2 real, 5 complex), values per node.
    pub header: [i64; 6],
    /// Records 10 and 11 (16 integers).
    pub ints: Vec<i64>,
    /// Records 12 and 13 (12 reals: time, frequency, eigenvalue, modal mass, …).
    pub reals: Vec<f64>,
    /// Node labels (location 1).
    pub nodes: Vec<i64>,
    /// Values, node-major (real, or interleaved re, im).
    pub values: Vec<f64>,
}

impl Results2414 {
    /// Values per node.
    pub fn per_node(&self) -> usize {
        self.header[5].max(0) as usize
    }
    /// Whether complex.
    pub fn is_complex(&self) -> bool {
        self.header[4] == 5 || self.header[4] == 6
    }
    /// Frequency (record 12, field 2) in Hz for normal-mode results.
    pub fn freq_hz(&self) -> Option<f64> {
        self.reals.get(1).copied().filter(|f| *f > 0.0)
    }
}

/// One dataset.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub enum Dataset {
    /// 151: header lines (model name, description, program, dates).
    Header151(Vec<String>),
    /// 164: units.
    Units164(Units164),
    /// 15 or 2411: nodes.
    Nodes {
        /// 15 or 2411.
        number: u32,
        /// The nodes.
        nodes: Vec<Node>,
    },
    /// 18 or 2420: coordinate systems.
    CoordSystems {
        /// 18 or 2420.
        number: u32,
        /// The systems.
        systems: Vec<CoordSystem>,
    },
    /// 82: a trace line (node 0 lifts the pen).
    TraceLine {
        /// Trace number.
        trace: i64,
        /// Colour.
        color: i64,
        /// Identification.
        id: String,
        /// Node labels (the announced number).
        nodes: Vec<i64>,
        /// Values written on the node lines, padding included (readers such as pyuff
        /// report these).
        written: usize,
    },
    /// 2412: elements.
    Elements(Vec<Element>),
    /// 55: data at nodes.
    Modal(Modal55),
    /// 58 / 58b: function at a DOF.
    Function(Function58),
    /// 2414: analysis results.
    Results(Results2414),
    /// Another dataset number, kept as lines.
    Other {
        /// Dataset number.
        number: u32,
        /// Lines after the number line.
        lines: Vec<String>,
    },
}

impl Dataset {
    /// The dataset number (58 for 58b).
    pub fn number(&self) -> u32 {
        match self {
            Dataset::Header151(_) => 151,
            Dataset::Units164(_) => 164,
            Dataset::Nodes { number, .. } | Dataset::CoordSystems { number, .. } => *number,
            Dataset::TraceLine { .. } => 82,
            Dataset::Elements(_) => 2412,
            Dataset::Modal(_) => 55,
            Dataset::Function(_) => 58,
            Dataset::Results(_) => 2414,
            Dataset::Other { number, .. } => *number,
        }
    }
}

/// A universal file.
#[derive(Debug, Clone, PartialEq)]
pub struct UffFile {
    /// The datasets in file order.
    pub datasets: Vec<Dataset>,
}

impl UffFile {
    /// The length factor of dataset 164 (file length unit per metre), 1 if absent.
    pub fn length_to_si(&self) -> f64 {
        self.datasets
            .iter()
            .find_map(|d| match d {
                Dataset::Units164(u) if u.length > 0.0 => Some(u.length),
                _ => None,
            })
            .unwrap_or(1.0)
    }
}

// ------------------------------------------------------------------------- reading

/// A dataset's lines with the file line number of each, for messages.
struct Block<'a> {
    file: &'a str,
    index: usize,
    number: u32,
    lines: Vec<(usize, &'a str)>,
    pos: usize,
}

impl<'a> Block<'a> {
    fn place(&self, k: usize) -> String {
        let line = self.lines.get(k).map_or(0, |l| l.0);
        format!("dataset {} ({}), line {line}", self.index + 1, self.number)
    }
    fn err(&self, k: usize, field: impl Into<String>, reason: impl Into<String>) -> FormatError {
        FormatError::new(self.file, self.place(k), field, reason)
    }
    fn next(&mut self, what: &str) -> Result<&'a str, FormatError> {
        match self.lines.get(self.pos) {
            Some(l) => {
                self.pos += 1;
                Ok(l.1)
            }
            None => Err(self.err(self.pos.saturating_sub(1), what, "the dataset ends early (truncated?)")),
        }
    }
    fn left(&self) -> usize {
        self.lines.len() - self.pos
    }
    /// Fixed-width integer fields.
    fn ints(&mut self, widths: &[usize], what: &str) -> Result<Vec<i64>, FormatError> {
        let k = self.pos;
        let l = self.next(what)?;
        fixed_ints(l, widths).map_err(|(i, s)| self.err(k, format!("{what}, field {}: `{s}`", i + 1), "not an integer"))
    }
    /// Fixed-width real fields (`count` of `width`, or fewer at the line's end).
    fn reals(&mut self, width: usize, count: usize, what: &str) -> Result<Vec<f64>, FormatError> {
        let k = self.pos;
        let l = self.next(what)?;
        fixed_reals(l, width, count)
            .map_err(|(i, s)| self.err(k, format!("{what}, field {}: `{s}`", i + 1), "not a finite number"))
    }
    fn text(&mut self, what: &str) -> Result<String, FormatError> {
        Ok(self.next(what)?.trim_end().to_string())
    }
}

fn parse_real(s: &str) -> Option<f64> {
    let t = s.trim();
    if t.is_empty() {
        return None;
    }
    let t = t.replace(['D', 'd'], "E");
    t.parse::<f64>().ok().filter(|v| v.is_finite())
}

/// Integers in fixed fields; a blank field counts as 0 (Fortran), a line shorter than the
/// widths ends the list.
fn fixed_ints(line: &str, widths: &[usize]) -> Result<Vec<i64>, (usize, String)> {
    let mut out = Vec::new();
    let mut a = 0;
    for (i, w) in widths.iter().enumerate() {
        if a >= line.len() {
            break;
        }
        let s = line.get(a..(a + w).min(line.len())).unwrap_or("");
        let t = s.trim();
        if t.is_empty() {
            out.push(0);
        } else {
            out.push(t.parse::<i64>().map_err(|_| (i, t.to_string()))?);
        }
        a += w;
    }
    Ok(out)
}

/// Reals in fixed fields of `width`; whitespace-separated numbers are accepted too when
/// the fields do not parse (files written with free format).
fn fixed_reals(line: &str, width: usize, count: usize) -> Result<Vec<f64>, (usize, String)> {
    let mut out = Vec::new();
    let mut a = 0;
    let mut fixed_ok = true;
    while a < line.len() && out.len() < count {
        let s = line.get(a..(a + width).min(line.len())).unwrap_or("");
        if s.trim().is_empty() {
            break;
        }
        match parse_real(s) {
            Some(v) => out.push(v),
            None => {
                fixed_ok = false;
                break;
            }
        }
        a += width;
    }
    if fixed_ok {
        return Ok(out);
    }
    let mut free = Vec::new();
    for (i, t) in line.split_whitespace().take(count).enumerate() {
        free.push(parse_real(t).ok_or((i, t.to_string()))?);
    }
    Ok(free)
}

fn is_delimiter(line: &[u8]) -> bool {
    let l = line.strip_suffix(b"\r").unwrap_or(line);
    l.len() >= 6 && &l[..6] == b"    -1" && l[6..].iter().all(|c| *c == b' ')
}

/// Reads a universal file.
pub fn read(bytes: &[u8], file: &str) -> Result<UffFile, FormatError> {
    let mut datasets = Vec::new();
    let mut pos = 0usize;
    let mut line_no = 0usize;
    // Line iterator over bytes that can also jump over binary blocks.
    let next_line = |pos: &mut usize, line_no: &mut usize| -> Option<&[u8]> {
        if *pos >= bytes.len() {
            return None;
        }
        let rest = &bytes[*pos..];
        let end = rest.iter().position(|c| *c == b'\n').unwrap_or(rest.len());
        *pos += (end + 1).min(rest.len());
        *line_no += 1;
        Some(&rest[..end])
    };
    loop {
        // Find the opening delimiter.
        let mut found = false;
        while let Some(l) = next_line(&mut pos, &mut line_no) {
            if is_delimiter(l) {
                found = true;
                break;
            }
            if !l.iter().all(|c| c.is_ascii_whitespace()) && datasets.is_empty() && line_no > 1 {
                // Text before the first dataset is not allowed.
                return Err(FormatError::new(
                    file,
                    format!("line {line_no}"),
                    "text outside a dataset",
                    "a universal file holds datasets between `    -1` lines",
                ));
            }
        }
        if !found {
            break;
        }
        let start_line = line_no;
        let Some(num_line) = next_line(&mut pos, &mut line_no) else {
            break;
        };
        let num_str = String::from_utf8_lossy(num_line);
        let head = num_str.get(..6.min(num_str.len())).unwrap_or("").trim();
        if head.is_empty() && num_str.trim().is_empty() {
            // An empty dataset ("-1" twice): the closing delimiter of a pair.
            continue;
        }
        let number: u32 = head.parse().map_err(|_| {
            FormatError::new(
                file,
                format!("line {line_no}"),
                format!("dataset number `{}`", num_str.trim()),
                "not a number",
            )
        })?;
        let binary = num_str.as_bytes().get(6).is_some_and(|c| *c == b'b' || *c == b'B');
        let mut lines: Vec<(usize, String)> = Vec::new();
        if binary {
            // 58b: I6,A1,I6,I6,I12,I12,I6,I6,I12,I12 — byte order, format, ASCII lines, bytes.
            let f = fixed_ints(num_str.get(7..).unwrap_or(""), &[6, 6, 12, 12, 6, 6, 12, 12]).map_err(|(i, s)| {
                FormatError::new(
                    file,
                    format!("line {line_no}"),
                    format!("58b header field {}: `{s}`", i + 2),
                    "not an integer",
                )
            })?;
            let (order, n_ascii, n_bytes) = (
                f.first().copied().unwrap_or(0),
                f.get(2).copied().unwrap_or(0),
                f.get(3).copied().unwrap_or(0),
            );
            if !(0..=1000).contains(&n_ascii) || n_bytes < 0 || n_bytes as usize > bytes.len() - pos {
                return Err(FormatError::new(
                    file,
                    format!("line {line_no}"),
                    format!("58b header: {n_ascii} ASCII lines, {n_bytes} bytes"),
                    format!(
                        "the binary block must fit the {} bytes left in the file",
                        bytes.len() - pos
                    ),
                ));
            }
            for _ in 0..n_ascii {
                let l = next_line(&mut pos, &mut line_no).ok_or_else(|| {
                    FormatError::new(
                        file,
                        format!("line {line_no}"),
                        "58b header",
                        "the file ends inside the ASCII header",
                    )
                })?;
                lines.push((line_no, String::from_utf8_lossy(l).trim_end_matches('\r').to_string()));
            }
            let n = n_bytes as usize;
            if pos + n > bytes.len() {
                return Err(FormatError::new(
                    file,
                    format!("line {line_no}"),
                    format!("{n} bytes"),
                    "the binary block runs past the end of the file",
                ));
            }
            let blob = &bytes[pos..pos + n];
            pos += n;
            // The rest of the line after the block, then the closing delimiter.
            let mut closed = false;
            while let Some(l) = next_line(&mut pos, &mut line_no) {
                if is_delimiter(l) {
                    closed = true;
                    break;
                }
            }
            if !closed {
                return Err(FormatError::new(
                    file,
                    format!("line {line_no}"),
                    "58b",
                    "no closing `    -1` after the binary block",
                ));
            }
            let big = order == 2;
            let block = Block {
                file,
                index: datasets.len(),
                number,
                lines: lines.iter().map(|(n, l)| (*n, l.as_str())).collect(),
                pos: 0,
            };
            datasets.push(Dataset::Function(read_58(block, Some((blob, big)))?));
            continue;
        }
        let mut closed = false;
        while let Some(l) = next_line(&mut pos, &mut line_no) {
            if is_delimiter(l) {
                closed = true;
                break;
            }
            lines.push((line_no, String::from_utf8_lossy(l).trim_end_matches('\r').to_string()));
        }
        if !closed {
            return Err(FormatError::new(
                file,
                format!("dataset {} ({number}), line {start_line}", datasets.len() + 1),
                format!("dataset {number}"),
                "no closing `    -1` (the file is truncated)",
            ));
        }
        let block = Block {
            file,
            index: datasets.len(),
            number,
            lines: lines.iter().map(|(n, l)| (*n, l.as_str())).collect(),
            pos: 0,
        };
        let ds = match number {
            151 => Dataset::Header151(lines.iter().map(|(_, l)| l.trim_end().to_string()).collect()),
            164 => Dataset::Units164(read_164(block)?),
            15 | 2411 => Dataset::Nodes {
                number,
                nodes: read_nodes(block)?,
            },
            18 | 2420 => Dataset::CoordSystems {
                number,
                systems: read_cs(block)?,
            },
            82 => read_82(block)?,
            2412 => Dataset::Elements(read_2412(block)?),
            55 => Dataset::Modal(read_55(block)?),
            58 => Dataset::Function(read_58(block, None)?),
            2414 => Dataset::Results(read_2414(block)?),
            _ => Dataset::Other {
                number,
                lines: lines.into_iter().map(|(_, l)| l).collect(),
            },
        };
        datasets.push(ds);
    }
    if datasets.is_empty() {
        return Err(FormatError::new(
            file,
            "line 1",
            "datasets",
            "no dataset found (a universal file holds datasets between `    -1` lines)",
        ));
    }
    Ok(UffFile { datasets })
}

fn read_164(mut b: Block<'_>) -> Result<Units164, FormatError> {
    let k = b.pos;
    let l = b.next("record 1")?;
    let code = fixed_ints(l, &[10]).map_err(|(_, s)| b.err(k, format!("units code `{s}`"), "not an integer"))?;
    let description = l.get(10..30.min(l.len())).unwrap_or("").trim().to_string();
    let temp_mode = fixed_ints(l.get(30..).unwrap_or(""), &[10])
        .ok()
        .and_then(|v| v.first().copied())
        .unwrap_or(0);
    let f = b.reals(25, 3, "record 2 (length, force, temperature factors)")?;
    let off = if b.left() > 0 {
        b.reals(25, 1, "record 3 (temperature offset)")?
    } else {
        vec![0.0]
    };
    if f.len() < 3 {
        return Err(b.err(1, "record 2", "needs three factors (length, force, temperature)"));
    }
    Ok(Units164 {
        code: code.first().copied().unwrap_or(0),
        description,
        temp_mode,
        length: f[0],
        force: f[1],
        temp: f[2],
        temp_offset: off.first().copied().unwrap_or(0.0),
    })
}

fn read_nodes(mut b: Block<'_>) -> Result<Vec<Node>, FormatError> {
    let mut nodes = Vec::new();
    let two_line = b.number == 2411;
    while b.left() > 0 {
        let k = b.pos;
        if two_line {
            let i = b.ints(&[10, 10, 10, 10], "record 1 (node label, coordinate systems, colour)")?;
            let x = b.reals(25, 3, "record 2 (coordinates)")?;
            if i.is_empty() || x.len() < 3 {
                return Err(b.err(k, "node", "needs a label and three coordinates"));
            }
            nodes.push(Node {
                id: i[0],
                def_cs: *i.get(1).unwrap_or(&0),
                disp_cs: *i.get(2).unwrap_or(&0),
                color: *i.get(3).unwrap_or(&0),
                xyz: [x[0], x[1], x[2]],
            });
        } else {
            let l = b.next("node record")?;
            let i = fixed_ints(l.get(..40.min(l.len())).unwrap_or(""), &[10, 10, 10, 10])
                .map_err(|(j, s)| b.err(k, format!("field {}: `{s}`", j + 1), "not an integer"))?;
            let x = fixed_reals(l.get(40..).unwrap_or(""), 13, 3)
                .map_err(|(j, s)| b.err(k, format!("coordinate {}: `{s}`", j + 1), "not a finite number"))?;
            if i.is_empty() || x.len() < 3 {
                return Err(b.err(k, "node", "needs a label and three coordinates (4I10, 3E13.5)"));
            }
            nodes.push(Node {
                id: i[0],
                def_cs: *i.get(1).unwrap_or(&0),
                disp_cs: *i.get(2).unwrap_or(&0),
                color: *i.get(3).unwrap_or(&0),
                xyz: [x[0], x[1], x[2]],
            });
        }
    }
    Ok(nodes)
}

fn read_cs(mut b: Block<'_>) -> Result<Vec<CoordSystem>, FormatError> {
    let mut out = Vec::new();
    if b.number == 18 {
        while b.left() > 0 {
            let i = b.ints(
                &[10, 10, 10, 10, 10],
                "record 1 (label, type, reference, colour, method)",
            )?;
            let name = b.text("record 2 (name)")?;
            let mut v = b.reals(13, 6, "record 3 (origin, point on +x)")?;
            v.extend(b.reals(13, 3, "record 4 (point in the +xz plane)")?);
            out.push(CoordSystem {
                id: i.first().copied().unwrap_or(0),
                kind: i.get(1).copied().unwrap_or(0),
                name: name.trim().to_string(),
                values: v,
            });
        }
    } else {
        // 2420: part UID, part name, then per system: label/type/colour, name, 4 rows of 3.
        if b.left() >= 2 {
            b.next("part UID")?;
            b.next("part name")?;
        }
        while b.left() > 0 {
            let i = b.ints(&[10, 10, 10], "record 3 (label, type, colour)")?;
            let name = b.text("record 4 (name)")?;
            let mut v = Vec::new();
            for r in 0..4 {
                v.extend(b.reals(25, 3, &format!("transformation row {}", r + 1))?);
            }
            out.push(CoordSystem {
                id: i.first().copied().unwrap_or(0),
                kind: i.get(1).copied().unwrap_or(0),
                name: name.trim().to_string(),
                values: v,
            });
        }
    }
    Ok(out)
}

fn read_82(mut b: Block<'_>) -> Result<Dataset, FormatError> {
    let h = b.ints(&[10, 10, 10], "record 1 (trace number, number of nodes, colour)")?;
    if h.len() < 2 || h[1] < 0 {
        return Err(b.err(0, "record 1", "needs the trace number and the number of nodes"));
    }
    let id = b.text("record 2 (identification)")?;
    let n = h[1] as usize;
    if n.div_ceil(8) > b.left() {
        return Err(b.err(
            b.pos,
            format!("{n} nodes"),
            "more nodes announced than the dataset holds",
        ));
    }
    let mut nodes = Vec::with_capacity(n);
    let mut written = 0;
    while nodes.len() < n && b.left() > 0 {
        let v = b.ints(&[10; 8], "record 3 (nodes)")?;
        written += v.len();
        nodes.extend(v.into_iter().take(n - nodes.len()));
    }
    if nodes.len() < n {
        return Err(b.err(
            b.pos,
            format!("{} of {n} nodes", nodes.len()),
            "the node list ends early",
        ));
    }
    Ok(Dataset::TraceLine {
        trace: h[0],
        color: h.get(2).copied().unwrap_or(0),
        id: id.trim().to_string(),
        nodes,
        written,
    })
}

fn read_2412(mut b: Block<'_>) -> Result<Vec<Element>, FormatError> {
    let mut out = Vec::new();
    while b.left() > 0 {
        let k = b.pos;
        let h = b.ints(&[10; 6], "record 1 (label, FE type, property, material, colour, nodes)")?;
        if h.len() < 6 || h[5] < 0 {
            return Err(b.err(k, "record 1", "needs six fields (4I10 … number of nodes)"));
        }
        let fe = h[1];
        // Beam-like elements carry a record of orientation and section ids first.
        if matches!(fe, 11 | 21 | 22 | 23 | 24) {
            b.next("record 2 (beam orientation)")?;
        }
        let n = h[5] as usize;
        if n.div_ceil(8) > b.left() {
            return Err(b.err(k, format!("{n} nodes"), "more nodes announced than the dataset holds"));
        }
        let mut nodes = Vec::with_capacity(n);
        while nodes.len() < n {
            let v = b.ints(&[10; 8], "node record")?;
            if v.is_empty() {
                return Err(b.err(b.pos - 1, "node record", "empty"));
            }
            nodes.extend(v.into_iter().take(n - nodes.len()));
        }
        out.push(Element {
            id: h[0],
            fe_type: fe,
            color: h[4],
            nodes,
        });
    }
    Ok(out)
}

fn ids5(b: &mut Block<'_>) -> Result<[String; 5], FormatError> {
    Ok([
        b.text("id line 1")?.trim().to_string(),
        b.text("id line 2")?.trim().to_string(),
        b.text("id line 3")?.trim().to_string(),
        b.text("id line 4")?.trim().to_string(),
        b.text("id line 5")?.trim().to_string(),
    ])
}

/// Reads `count` reals of `width` from the following lines (at most `per_line` a line).
fn reals_over_lines(
    b: &mut Block<'_>,
    count: usize,
    width: usize,
    per_line: usize,
    what: &str,
) -> Result<Vec<f64>, FormatError> {
    if count.div_ceil(per_line) > b.left() {
        return Err(b.err(
            b.pos,
            format!("{count} values"),
            format!("{what}: more values than lines left in the dataset"),
        ));
    }
    let mut v = Vec::with_capacity(count);
    while v.len() < count {
        let r = b.reals(width, per_line.min(count - v.len()), what)?;
        if r.is_empty() {
            return Err(b.err(b.pos - 1, what, "empty line where values were expected"));
        }
        v.extend(r);
    }
    Ok(v)
}

fn read_55(mut b: Block<'_>) -> Result<Modal55, FormatError> {
    let ids = ids5(&mut b)?;
    let h = b.ints(
        &[10; 6],
        "record 6 (model type, analysis type, data characteristic, specific data type, data type, values per node)",
    )?;
    if h.len() < 6 {
        return Err(b.err(5, "record 6", "needs six integers"));
    }
    let header = [h[0], h[1], h[2], h[3], h[4], h[5]];
    if !(1..=12).contains(&header[5]) || !matches!(header[4], 2 | 5) {
        return Err(b.err(
            5,
            format!("data type {} with {} values per node", header[4], header[5]),
            "expected data type 2 (real) or 5 (complex) and 1..12 values per node",
        ));
    }
    let r7 = b.ints(&[10; 8], "record 7 (numbers of parameters, integer parameters)")?;
    let (nint, nreal) = (r7.first().copied().unwrap_or(0), r7.get(1).copied().unwrap_or(0));
    if !(0..=6).contains(&nint) || !(0..=12).contains(&nreal) {
        return Err(b.err(6, format!("{nint} integer, {nreal} real parameters"), "out of range"));
    }
    let ints: Vec<i64> = r7.iter().skip(2).take(nint as usize).copied().collect();
    let reals = reals_over_lines(&mut b, nreal as usize, 13, 6, "record 8 (real parameters)")?;
    let per = header[5] as usize * if header[4] == 5 { 2 } else { 1 };
    let mut nodes = Vec::new();
    let mut values = Vec::new();
    while b.left() > 0 {
        let k = b.pos;
        // The node label is alone on its line (I10), but writers put labels wider than ten
        // digits' field (`      60101`, 11 characters): read the whole line.
        let l = b.next("record 9 (node)")?;
        let Ok(id) = l.trim().parse::<i64>() else {
            return Err(b.err(
                k,
                format!("record 9 (node): `{}`", l.trim()),
                "not an integer node label",
            ));
        };
        nodes.push(id);
        values.extend(reals_over_lines(
            &mut b,
            per,
            13,
            6,
            &format!("record 10 (values of node {id})"),
        )?);
    }
    Ok(Modal55 {
        ids,
        header,
        ints,
        reals,
        nodes,
        values,
    })
}

fn read_58(mut b: Block<'_>, binary: Option<(&[u8], bool)>) -> Result<Function58, FormatError> {
    let ids = ids5(&mut b)?;
    let k = b.pos;
    let l = b.next("record 6")?;
    // 2(I5,I10),2(1X,10A1,I10,I4)
    let i1 = fixed_ints(l.get(..30.min(l.len())).unwrap_or(""), &[5, 10, 5, 10])
        .map_err(|(i, s)| b.err(k, format!("record 6 field {}: `{s}`", i + 1), "not an integer"))?;
    let field = |a: usize, w: usize| l.get(a..(a + w).min(l.len())).unwrap_or("").trim().to_string();
    let int_at = |a: usize, w: usize| -> i64 { field(a, w).parse().unwrap_or(0) };
    let rsp = (field(31, 10), int_at(41, 10), int_at(51, 4));
    let reference = (field(56, 10), int_at(66, 10), int_at(76, 4));
    let k7 = b.pos;
    let l7 = b.next("record 7")?;
    let i7 = fixed_ints(l7.get(..30.min(l7.len())).unwrap_or(""), &[10, 10, 10])
        .map_err(|(i, s)| b.err(k7, format!("record 7 field {}: `{s}`", i + 1), "not an integer"))?;
    let r7 = fixed_reals(l7.get(30..).unwrap_or(""), 13, 3)
        .map_err(|(i, s)| b.err(k7, format!("record 7 real {}: `{s}`", i + 1), "not a finite number"))?;
    if i7.len() < 3 || r7.len() < 2 {
        return Err(b.err(
            k7,
            "record 7",
            "needs data type, number of points, spacing, minimum and increment",
        ));
    }
    let (odt, npts, spacing) = (i7[0], i7[1], i7[2]);
    if !matches!(odt, 2 | 4 | 5 | 6) || npts < 0 || !matches!(spacing, 0 | 1) {
        return Err(b.err(
            k7,
            format!("data type {odt}, {npts} points, spacing {spacing}"),
            "expected data type 2, 4, 5 or 6, points ≥ 0, spacing 0 or 1",
        ));
    }
    let mut axes: [(String, String); 4] = Default::default();
    for ax in axes.iter_mut() {
        let l = b.next("axis record")?;
        *ax = (
            l.get(31..(31 + 20).min(l.len())).unwrap_or("").trim().to_string(),
            l.get(52..(52 + 20).min(l.len())).unwrap_or("").trim().to_string(),
        );
    }
    let n = npts as usize;
    let complex = matches!(odt, 5 | 6);
    let words_per_pt = if complex { 2 } else { 1 } + if spacing == 0 { 1 } else { 0 };
    let total = n
        .checked_mul(words_per_pt)
        .ok_or_else(|| b.err(k7, format!("{n} points"), "too many"))?;
    let values: Vec<f64> = match binary {
        Some((blob, big)) => {
            let single = matches!(odt, 2 | 5);
            let per = if single { 4 } else { 8 };
            // Uneven abscissa in binary: x single always? The fixtures hold even data;
            // the layout follows the ASCII one value by value.
            if total.checked_mul(per).is_none_or(|need| need > blob.len()) {
                return Err(b.err(
                    k7,
                    format!("{n} points ({total} values)"),
                    format!("the binary block has only {} bytes", blob.len()),
                ));
            }
            (0..total)
                .map(|i| {
                    let s = &blob[i * per..(i + 1) * per];
                    let v = if single {
                        let a: [u8; 4] = s.try_into().unwrap_or([0; 4]);
                        (if big {
                            f32::from_be_bytes(a)
                        } else {
                            f32::from_le_bytes(a)
                        }) as f64
                    } else {
                        let a: [u8; 8] = s.try_into().unwrap_or([0; 8]);
                        if big {
                            f64::from_be_bytes(a)
                        } else {
                            f64::from_le_bytes(a)
                        }
                    };
                    if v.is_finite() {
                        Ok(v)
                    } else {
                        Err(b.err(k7, format!("binary value {}", i + 1), "not finite"))
                    }
                })
                .collect::<Result<_, _>>()?
        }
        None => {
            // ASCII layouts: 6E13.5 (single), 4E20.12 (double, even), 2(E13.5,E20.12)
            // (double, uneven), E13.5,2E20.12 (complex double, uneven).
            let layout: &[usize] = match (odt, spacing) {
                (2 | 5, _) => &[13, 13, 13, 13, 13, 13],
                (4 | 6, 1) => &[20, 20, 20, 20],
                (4, 0) => &[13, 20, 13, 20],
                (6, 0) => &[13, 20, 20],
                _ => &[13],
            };
            if total.div_ceil(layout.len()) > b.left() {
                return Err(b.err(
                    b.pos,
                    format!("{n} points ({total} values)"),
                    "more values announced than lines left in the dataset (truncated?)",
                ));
            }
            let mut v = Vec::with_capacity(total);
            while v.len() < total {
                let k = b.pos;
                let l = b.next("data record")?;
                let mut a = 0;
                for &w in layout {
                    if v.len() >= total || a >= l.len() {
                        break;
                    }
                    let s = l.get(a..(a + w).min(l.len())).unwrap_or("");
                    if s.trim().is_empty() {
                        break;
                    }
                    v.push(
                        parse_real(s)
                            .ok_or_else(|| b.err(k, format!("value `{}`", s.trim()), "not a finite number"))?,
                    );
                    a += w;
                }
                if a == 0 {
                    return Err(b.err(k, "data record", "empty line where values were expected"));
                }
            }
            v
        }
    };
    let (abscissa_min, abscissa_inc) = (r7[0], r7[1]);
    let (x, data) = if spacing == 1 {
        let x: Vec<f64> = (0..n).map(|i| abscissa_min + i as f64 * abscissa_inc).collect();
        (x, values)
    } else {
        let step = words_per_pt;
        let x: Vec<f64> = values.iter().step_by(step).copied().collect();
        let data: Vec<f64> = values.chunks(step).flat_map(|c| c[1..].to_vec()).collect();
        (x, data)
    };
    Ok(Function58 {
        ids,
        func_type: i1.first().copied().unwrap_or(0),
        func_id: i1.get(1).copied().unwrap_or(0),
        rsp,
        reference,
        ord_data_type: odt,
        num_pts: n,
        abscissa_spacing: spacing,
        abscissa_min,
        abscissa_inc,
        axes,
        binary: binary.is_some(),
        x,
        data,
    })
}

fn read_2414(mut b: Block<'_>) -> Result<Results2414, FormatError> {
    let label = b
        .ints(&[10], "record 1 (analysis dataset label)")?
        .first()
        .copied()
        .unwrap_or(0);
    let name = b.text("record 2 (name)")?.trim().to_string();
    let location = b
        .ints(&[10], "record 3 (dataset location)")?
        .first()
        .copied()
        .unwrap_or(0);
    let ids = ids5(&mut b)?;
    let h = b.ints(
        &[10; 6],
        "record 9 (model type, analysis type, data characteristic, result type, data type, values per node)",
    )?;
    if h.len() < 6 {
        return Err(b.err(8, "record 9", "needs six integers"));
    }
    let header = [h[0], h[1], h[2], h[3], h[4], h[5]];
    if !(1..=1000).contains(&header[5]) {
        return Err(b.err(8, format!("{} values per node", header[5]), "out of range"));
    }
    let mut ints = b.ints(&[10; 8], "record 10")?;
    ints.extend(b.ints(&[10; 8], "record 11")?);
    let mut reals = b.reals(13, 6, "record 12")?;
    reals.extend(b.reals(13, 6, "record 13")?);
    let complex = header[4] == 5 || header[4] == 6;
    let per = header[5] as usize * if complex { 2 } else { 1 };
    let (mut nodes, mut values) = (Vec::new(), Vec::new());
    if location == 1 {
        while b.left() > 0 {
            let k = b.pos;
            let n = b.ints(&[10], "record 14 (node)")?;
            let Some(&id) = n.first() else {
                return Err(b.err(k, "record 14", "empty node line"));
            };
            nodes.push(id);
            values.extend(reals_over_lines(
                &mut b,
                per,
                13,
                6,
                &format!("record 15 (values of node {id})"),
            )?);
        }
    }
    Ok(Results2414 {
        label,
        name,
        location,
        ids,
        header,
        ints,
        reals,
        nodes,
        values,
    })
}

// ------------------------------------------------------------------------- writing

fn e13(v: f64) -> String {
    // E13.5: " -1.23456E+00"
    format!("{:>13}", super::op4::fortran_e(v, 5))
}

fn e20(v: f64) -> String {
    format!("{:>20}", super::op4::fortran_e(v, 12))
}

fn pad80(s: &str) -> String {
    let t: String = s.chars().take(80).collect();
    if t.is_empty() { "NONE".into() } else { t }
}

/// Dataset 15 (nodes, single-precision coordinates E13.5).
pub fn write_15(nodes: &[Node]) -> String {
    let mut s = String::from("    -1\n    15\n");
    for n in nodes {
        s.push_str(&format!(
            "{:>10}{:>10}{:>10}{:>10}{}{}{}\n",
            n.id,
            n.def_cs,
            n.disp_cs,
            n.color,
            e13(n.xyz[0]),
            e13(n.xyz[1]),
            e13(n.xyz[2])
        ));
    }
    s.push_str("    -1\n");
    s
}

/// Dataset 82 (a trace line; node 0 lifts the pen).
pub fn write_82(trace: i64, id: &str, nodes: &[i64]) -> String {
    let mut s = format!(
        "    -1\n    82\n{:>10}{:>10}{:>10}\n{}\n",
        trace,
        nodes.len(),
        1,
        pad80(id)
    );
    for ch in nodes.chunks(8) {
        for n in ch {
            s.push_str(&format!("{n:>10}"));
        }
        s.push('\n');
    }
    s.push_str("    -1\n");
    s
}

/// Dataset 55: a real normal mode (analysis type 2) with 1 value per node (data
/// characteristic 1, scalar), 3 (2, translations) or 6 (3, translations and rotations).
#[allow(clippy::too_many_arguments)] // one argument per field of records 1-8
pub fn write_55_normal_mode(
    ids: [&str; 5],
    mode: i64,
    freq_hz: f64,
    modal_mass: f64,
    viscous_damping: f64,
    nodes: &[i64],
    values: &[f64],
    per_node: usize,
) -> String {
    let mut s = String::from("    -1\n    55\n");
    for id in ids {
        s.push_str(&pad80(id));
        s.push('\n');
    }
    // Data characteristic: 1 scalar, 2 three translations, 3 six DOF.
    let data_ch = match per_node {
        1 => 1,
        6 => 3,
        _ => 2,
    };
    s.push_str(&format!(
        "{:>10}{:>10}{:>10}{:>10}{:>10}{:>10}\n",
        1, 2, data_ch, 8, 2, per_node
    ));
    s.push_str(&format!("{:>10}{:>10}{:>10}{:>10}\n", 2, 4, 1, mode));
    s.push_str(&format!(
        "{}{}{}{}\n",
        e13(freq_hz),
        e13(modal_mass),
        e13(viscous_damping),
        e13(0.0)
    ));
    for (k, n) in nodes.iter().enumerate() {
        s.push_str(&format!("{n:>10}\n"));
        for ch in values[k * per_node..(k + 1) * per_node].chunks(6) {
            for v in ch {
                s.push_str(&e13(*v));
            }
            s.push('\n');
        }
    }
    s.push_str("    -1\n");
    s
}

/// Dataset 58 (ASCII, real double precision, even abscissa: 4E20.12): a time history
/// (function type 1) or another real function.
#[allow(clippy::too_many_arguments)]
pub fn write_58_real(
    ids: [&str; 5],
    func_type: i64,
    rsp: (i64, i64),
    reference: (i64, i64),
    x0: f64,
    dx: f64,
    data: &[f64],
    axis_labels: [(&str, &str); 2],
) -> String {
    let mut s = String::from("    -1\n    58\n");
    for id in ids {
        s.push_str(&pad80(id));
        s.push('\n');
    }
    s.push_str(&format!(
        "{:>5}{:>10}{:>5}{:>10} {:<10}{:>10}{:>4} {:<10}{:>10}{:>4}\n",
        func_type, 1, 0, 0, "NONE", rsp.0, rsp.1, "NONE", reference.0, reference.1
    ));
    s.push_str(&format!(
        "{:>10}{:>10}{:>10}{}{}{}\n",
        4,
        data.len(),
        1,
        e13(x0),
        e13(dx),
        e13(0.0)
    ));
    let axis = |label: &str, units: &str, code: i64| {
        format!("{:>10}{:>5}{:>5}{:>5} {:<20} {:<20}\n", code, 0, 0, 0, label, units)
    };
    s.push_str(&axis(axis_labels[0].0, axis_labels[0].1, 17));
    s.push_str(&axis(axis_labels[1].0, axis_labels[1].1, 0));
    s.push_str(&axis("NONE", "NONE", 0));
    s.push_str(&axis("NONE", "NONE", 0));
    for ch in data.chunks(4) {
        for v in ch {
            s.push_str(&e20(*v));
        }
        s.push('\n');
    }
    s.push_str("    -1\n");
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fixed_width_fields_that_run_together() {
        let v = fixed_reals(
            "-1.111111E-01 4.111111E+01 4.111111E+03-3.111111E+03-1.111110E+05-2.111110E+05",
            13,
            6,
        )
        .unwrap();
        assert_eq!(v, vec![-0.1111111, 41.11111, 4111.111, -3111.111, -111111.0, -211111.0]);
        assert_eq!(parse_real(" 1.00000000000000000D+00"), Some(1.0));
    }

    #[test]
    fn writers_round_trip() {
        let nodes = vec![
            Node {
                id: 1,
                def_cs: 0,
                disp_cs: 0,
                color: 8,
                xyz: [0.0, 1.5, -2.0],
            },
            Node {
                id: 7,
                def_cs: 0,
                disp_cs: 0,
                color: 8,
                xyz: [3.25, 0.0, 1e-3],
            },
        ];
        let mut text = write_15(&nodes);
        text.push_str(&write_82(1, "line", &[1, 7, 0]));
        text.push_str(&write_55_normal_mode(
            ["m", "", "", "", ""],
            1,
            2.5,
            1.0,
            0.01,
            &[1, 7],
            &[0.1, 0.2, 0.3, -0.4, 0.5, 0.6],
            3,
        ));
        let d: Vec<f64> = (0..9).map(|k| (k as f64 * 0.7).sin()).collect();
        text.push_str(&write_58_real(
            ["rec", "", "", "", ""],
            1,
            (7, 3),
            (1, 3),
            0.0,
            0.01,
            &d,
            [("Time", "s"), ("Displacement", "m")],
        ));
        let f = read(text.as_bytes(), "w.uff").unwrap();
        assert_eq!(f.datasets.len(), 4);
        match &f.datasets[0] {
            Dataset::Nodes { nodes: n, .. } => assert_eq!(n, &nodes),
            other => panic!("{other:?}"),
        }
        match &f.datasets[2] {
            Dataset::Modal(m) => {
                assert_eq!(m.nodes, vec![1, 7]);
                assert_eq!(m.values, vec![0.1, 0.2, 0.3, -0.4, 0.5, 0.6]);
                assert_eq!(m.freq_hz(), Some(2.5));
            }
            other => panic!("{other:?}"),
        }
        match &f.datasets[3] {
            Dataset::Function(r) => {
                assert_eq!(r.num_pts, 9);
                for (a, b) in r.data.iter().zip(&d) {
                    assert!((a - b).abs() <= 1e-12 * b.abs().max(1.0));
                }
                assert_eq!(r.rsp.1, 7);
            }
            other => panic!("{other:?}"),
        }
        // Truncations never panic.
        for cut in (0..text.len()).step_by(37) {
            let _ = read(&text.as_bytes()[..cut], "cut.uff");
        }
    }
}
