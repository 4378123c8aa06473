//! NASTRAN OUTPUT4 (OP4) matrix files: ASCII and binary, little- and big-endian, 32- and
//! 64-bit integers, dense and sparse ("bigmat" and "nonbigmat"), real and complex, single
//! and double precision.
//!
//! # Format
//! A file is a sequence of matrices. Each starts with a header — columns, rows (negative
//! for "bigmat"), form, type (1 single real, 2 double real, 3 single complex, 4 double
//! complex) and an 8-character name, plus a Fortran number format in ASCII files — and
//! continues with one record per nonzero column: column, row and word count, then the
//! values. A column number beyond the last column ends the matrix. Dense columns give the
//! first row and the values from there; sparse columns are strings of consecutive
//! nonzeros, each introduced by its length and row (bigmat: two integers; nonbigmat: one,
//! `(L + 1)·65536 + row`). Binary files are Fortran unformatted records (a 4-byte length
//! before and after); the first record length tells the byte order (≤ 48 read
//! little-endian) and the integer width (24 bytes: 32-bit, else 64-bit). These are the
//! rules of pyyeti's reader (`pyyeti.nastran.op4`), whose readings of the fixtures the
//! tests compare with.
//!
//! # Safety
//! Values are stored as the nonzero entries actually present (column-major triplets), so
//! memory follows the file's size, never the header's dimensions: a header claiming
//! 10⁷ × 10⁷ costs nothing until values arrive. Every count read from the file is checked
//! against what is left of the file before anything is allocated. Errors name the matrix,
//! the record (ASCII: the line) and the field.

use super::FormatError;

/// Precision and field of an OP4 matrix (the NASTRAN type code).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub enum Op4Type {
    /// 1: single-precision real.
    RealSingle,
    /// 2: double-precision real.
    RealDouble,
    /// 3: single-precision complex.
    ComplexSingle,
    /// 4: double-precision complex.
    ComplexDouble,
}

impl Op4Type {
    fn from_code(t: i64) -> Option<Self> {
        match t {
            1 => Some(Op4Type::RealSingle),
            2 => Some(Op4Type::RealDouble),
            3 => Some(Op4Type::ComplexSingle),
            4 => Some(Op4Type::ComplexDouble),
            _ => None,
        }
    }
    /// Whether the entries are complex.
    pub fn is_complex(self) -> bool {
        matches!(self, Op4Type::ComplexSingle | Op4Type::ComplexDouble)
    }
    /// Whether the values are single precision in the file.
    pub fn is_single(self) -> bool {
        matches!(self, Op4Type::RealSingle | Op4Type::ComplexSingle)
    }
}

/// How the matrix was stored.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Op4Storage {
    /// Dense columns.
    Dense,
    /// Sparse, two integers per string (rows ≥ 65536 or negative in the header).
    Bigmat,
    /// Sparse, one packed integer per string.
    Nonbigmat,
}

/// One matrix of an OP4 file.
#[derive(Debug, Clone, PartialEq)]
pub struct Op4Matrix {
    /// Lower-case name (blanks and NULs removed).
    pub name: String,
    /// Rows.
    pub rows: usize,
    /// Columns.
    pub cols: usize,
    /// NASTRAN form (1 square, 2 rectangular, 6 symmetric, …).
    pub form: i64,
    /// Type.
    pub kind: Op4Type,
    /// Storage.
    pub storage: Op4Storage,
    /// Nonzero entries as (column, row, re, im), sorted column-major.
    pub entries: Vec<(usize, usize, f64, f64)>,
}

/// Largest dense matrix acoss builds from an OP4 matrix (entries; 400 MB of f64).
pub const MAX_DENSE: usize = 50_000_000;

impl Op4Matrix {
    /// A matrix from its entries in file order: sorted column-major, a repeated position
    /// keeping its first value.
    fn sorted(
        name: String,
        rows: usize,
        cols: usize,
        form: i64,
        kind: Op4Type,
        storage: Op4Storage,
        mut entries: Vec<(usize, usize, f64, f64)>,
    ) -> Self {
        entries.sort_by_key(|e| (e.0, e.1));
        entries.dedup_by(|a, b| (a.0, a.1) == (b.0, b.1));
        Op4Matrix {
            name,
            rows,
            cols,
            form,
            kind,
            storage,
            entries,
        }
    }

    /// Whether complex.
    pub fn is_complex(&self) -> bool {
        self.kind.is_complex()
    }

    /// The real parts as a dense column-major array, or an error for matrices beyond
    /// [`MAX_DENSE`] entries.
    pub fn dense_re(&self) -> Result<Vec<f64>, FormatError> {
        let n = self
            .rows
            .checked_mul(self.cols)
            .filter(|n| *n <= MAX_DENSE)
            .ok_or_else(|| {
                FormatError::new(
                    format!("matrix {}", self.name),
                    "size",
                    format!("{}×{}", self.rows, self.cols),
                    format!("more than {MAX_DENSE} entries: too large to use as a dense matrix"),
                )
            })?;
        let mut v = vec![0.0; n];
        for &(c, r, re, _) in &self.entries {
            v[c * self.rows + r] = re;
        }
        Ok(v)
    }

    /// The entry at column-major position `k` (zero if not stored).
    pub fn at(&self, k: usize) -> (f64, f64) {
        let (c, r) = (k / self.rows.max(1), k % self.rows.max(1));
        match self.entries.binary_search_by(|e| (e.0, e.1).cmp(&(c, r))) {
            Ok(i) => (self.entries[i].2, self.entries[i].3),
            Err(_) => (0.0, 0.0),
        }
    }
}

/// Reads every matrix of an OP4 file (`source` names it in errors).
pub fn read(bytes: &[u8], source: &str) -> Result<Vec<Op4Matrix>, FormatError> {
    if bytes.len() < 16 {
        return Err(FormatError::new(
            source,
            "header",
            format!("{} bytes", bytes.len()),
            "the file is empty or truncated (an OP4 header needs at least 16 bytes)",
        ));
    }
    if bytes[..4].contains(&0) {
        read_binary(bytes, source)
    } else {
        let text = std::str::from_utf8(bytes).map_err(|e| {
            FormatError::new(
                source,
                format!("byte {}", e.valid_up_to()),
                "invalid UTF-8",
                "an ASCII OP4 file must be text (a binary file starts with a record length with zero bytes)",
            )
        })?;
        read_ascii(text, source)
    }
}

fn check_name(raw: &str, count: usize) -> String {
    let n: String = raw
        .chars()
        .filter(|c| *c != ' ' && *c != '\0')
        .collect::<String>()
        .to_lowercase();
    let ok = n.chars().next().is_some_and(|c| c.is_alphabetic() || c == '_')
        && n.chars().all(|c| c.is_alphanumeric() || c == '_');
    if ok { n } else { format!("m{count}") }
}

// ------------------------------------------------------------------------------ ASCII

struct Lines<'a> {
    lines: Vec<&'a str>,
    pos: usize,
    source: &'a str,
}

impl<'a> Lines<'a> {
    fn next(&mut self, what: &str) -> Result<&'a str, FormatError> {
        let l = self.lines.get(self.pos).copied().ok_or_else(|| {
            FormatError::new(
                self.source,
                format!("line {}", self.pos + 1),
                "end of file",
                format!("truncated: expected {what}"),
            )
        })?;
        self.pos += 1;
        Ok(l)
    }
    fn place(&self) -> String {
        format!("line {}", self.pos)
    }
}

fn field_i(line: &str, a: usize, b: usize, place: &str, source: &str, what: &str) -> Result<i64, FormatError> {
    let s = line.get(a..b.min(line.len())).unwrap_or("").trim();
    s.parse::<i64>().map_err(|_| {
        FormatError::new(
            source,
            place,
            format!("`{s}`"),
            format!("{what}: not an integer (columns {}..{})", a + 1, b),
        )
    })
}

fn parse_num(s: &str) -> Option<f64> {
    let t = s.trim();
    if t.is_empty() {
        return None;
    }
    let t = t.replace(['D', 'd'], "E");
    t.parse::<f64>().ok().filter(|v| v.is_finite())
}

fn read_ascii(text: &str, source: &str) -> Result<Vec<Op4Matrix>, FormatError> {
    let mut lines = Lines {
        lines: text.lines().collect(),
        pos: 0,
        source,
    };
    let mut out = Vec::new();
    loop {
        // Skip blank lines between matrices; stop at the end.
        while lines.pos < lines.lines.len() && lines.lines[lines.pos].trim().is_empty() {
            lines.pos += 1;
        }
        if lines.pos >= lines.lines.len() {
            break;
        }
        let header = lines.next("a matrix header")?.trim_end();
        let place = lines.place();
        let (header, w) = match header.strip_suffix("|I16") {
            Some(h) => (h, 16),
            None => (header, 8),
        };
        let cols = field_i(header, 0, w, &place, source, "columns")?;
        let rows = field_i(header, w, 2 * w, &place, source, "rows")?;
        let form = field_i(header, 2 * w, 3 * w, &place, source, "form")?;
        let tcode = field_i(header, 3 * w, 4 * w, &place, source, "type")?;
        let name = check_name(header.get(4 * w..5 * w).unwrap_or(""), out.len());
        let kind = Op4Type::from_code(tcode).ok_or_else(|| {
            FormatError::new(
                source,
                &place,
                format!("type {tcode}"),
                "expected 1, 2, 3 or 4 (real/complex, single/double)",
            )
        })?;
        if cols < 0 {
            return Err(FormatError::new(
                source,
                &place,
                format!("columns {cols}"),
                "must be ≥ 0",
            ));
        }
        let (mut perline, mut numlen) = (5usize, 16usize);
        if let Some(fmt) = header.get(5 * w..) {
            let f = fmt.trim().to_uppercase();
            let f = f.strip_prefix("1P,").unwrap_or(&f).replace('D', "E");
            if let Some(p) = f.find('E')
                && p > 0
            {
                perline = f[..p].parse().unwrap_or(5);
                numlen = f[p + 1..].split('.').next().and_then(|x| x.parse().ok()).unwrap_or(16);
            }
        }
        if perline == 0 || numlen == 0 || numlen > 64 {
            return Err(FormatError::new(
                source,
                &place,
                format!("{perline}E{numlen}"),
                "invalid number format",
            ));
        }
        let (cols, nrows) = (cols as usize, rows.unsigned_abs() as usize);
        let complex = kind.is_complex();
        let wper = if kind.is_single() { 1 } else { 2 };
        let mut entries: Vec<(usize, usize, f64, f64)> = Vec::new();
        let mut storage = Op4Storage::Dense;
        // Reads `count` numbers laid out `perline` per line in fields of `numlen`.
        let read_numbers = |lines: &mut Lines<'_>, count: usize, name: &str| -> Result<Vec<f64>, FormatError> {
            // Each line holds at most `perline` numbers: the count cannot exceed what is
            // left of the file.
            let left = lines.lines.len().saturating_sub(lines.pos);
            if count.div_ceil(perline) > left {
                return Err(FormatError::new(
                    source,
                    lines.place(),
                    format!("{count} values"),
                    format!("matrix {name}: more values announced than the file holds (truncated?)"),
                ));
            }
            let mut v = Vec::with_capacity(count);
            while v.len() < count {
                let l = lines.next("matrix values")?;
                for k in 0..perline.min(count - v.len()) {
                    let s = l.get(k * numlen..((k + 1) * numlen).min(l.len())).unwrap_or("");
                    let x = parse_num(s).ok_or_else(|| {
                        FormatError::new(
                            source,
                            lines.place(),
                            format!("`{}`", s.trim()),
                            format!("matrix {name}: value {} of the line is not a finite number", k + 1),
                        )
                    })?;
                    v.push(x);
                }
            }
            Ok(v)
        };
        let push = |entries: &mut Vec<(usize, usize, f64, f64)>,
                    c: usize,
                    r0: usize,
                    vals: &[f64],
                    place: &str|
         -> Result<(), FormatError> {
            let step = if complex { 2 } else { 1 };
            for (i, chunk) in vals.chunks(step).enumerate() {
                let r = r0 + i;
                if r >= nrows || c >= cols {
                    return Err(FormatError::new(
                        source,
                        place,
                        format!("row {} column {}", r + 1, c + 1),
                        format!("matrix {name}: outside its {nrows}×{cols} size"),
                    ));
                }
                let (re, im) = (chunk[0], chunk.get(1).copied().unwrap_or(0.0));
                if re != 0.0 || im != 0.0 {
                    entries.push((c, r, re, im));
                }
            }
            Ok(())
        };
        // First column header.
        let line = lines.next("a column header")?;
        let mut place = lines.place();
        let mut c = field_i(line, 0, 8, &place, source, "column")? - 1;
        let mut r = field_i(line, 8, 16, &place, source, "row")?;
        let mut nw = field_i(line, 16, 24, &place, source, "word count")?;
        let dense = r > 0 && !(c >= cols as i64 && rows < 0);
        let bigmat = rows < 0 || nrows >= 65536;
        if !dense {
            storage = if bigmat {
                Op4Storage::Bigmat
            } else {
                Op4Storage::Nonbigmat
            };
        }
        while c < cols as i64 {
            if c < 0 || nw < 0 {
                return Err(FormatError::new(
                    source,
                    &place,
                    format!("column {} words {nw}", c + 1),
                    format!("matrix {name}: invalid column header"),
                ));
            }
            if dense {
                if r < 1 {
                    return Err(FormatError::new(
                        source,
                        &place,
                        format!("row {r}"),
                        format!("matrix {name}: a dense column starts at row ≥ 1"),
                    ));
                }
                let vals = read_numbers(&mut lines, nw as usize, &name)?;
                push(&mut entries, c as usize, (r - 1) as usize, &vals, &place)?;
            } else {
                let mut left = nw;
                while left > 0 {
                    let l = lines.next("a sparse string header")?;
                    let sp = lines.place();
                    let (len, row) = if bigmat {
                        let l1 = field_i(l, 0, 8, &sp, source, "string length")? - 1;
                        let r1 = field_i(l, 8, 16, &sp, source, "string row")? - 1;
                        left -= l1 + 2;
                        (l1, r1)
                    } else {
                        let is = l.trim().parse::<i64>().map_err(|_| {
                            FormatError::new(
                                source,
                                &sp,
                                format!("`{}`", l.trim()),
                                format!("matrix {name}: packed string header is not an integer"),
                            )
                        })?;
                        let l1 = (is >> 16) - 1;
                        let r1 = is - ((l1 + 1) << 16) - 1;
                        left -= l1 + 1;
                        (l1, r1)
                    };
                    if len < 0 || row < 0 {
                        return Err(FormatError::new(
                            source,
                            &sp,
                            format!("length {len} row {}", row + 1),
                            format!("matrix {name}: invalid sparse string"),
                        ));
                    }
                    let count = len as usize / wper;
                    let vals = read_numbers(&mut lines, count, &name)?;
                    push(&mut entries, c as usize, row as usize, &vals, &sp)?;
                }
            }
            let line = lines.next("a column header")?;
            place = lines.place();
            c = field_i(line, 0, 8, &place, source, "column")? - 1;
            r = field_i(line, 8, 16, &place, source, "row")?;
            nw = field_i(line, 16, 24, &place, source, "word count")?;
        }
        // The terminating column carries one value line.
        if lines.pos < lines.lines.len() {
            lines.pos += 1;
        }
        let _ = (r, nw);
        out.push(Op4Matrix::sorted(name, nrows, cols, form, kind, storage, entries));
    }
    Ok(out)
}

// ----------------------------------------------------------------------------- binary

struct Bin<'a> {
    b: &'a [u8],
    pos: usize,
    big: bool,
    i64: bool,
    source: &'a str,
}

impl Bin<'_> {
    fn take(&mut self, n: usize, what: &str) -> Result<&[u8], FormatError> {
        if self.b.len() - self.pos < n {
            return Err(FormatError::new(
                self.source,
                format!("byte {}", self.pos),
                format!("{} bytes left", self.b.len() - self.pos),
                format!("truncated: {what} needs {n}"),
            ));
        }
        let s = &self.b[self.pos..self.pos + n];
        self.pos += n;
        Ok(s)
    }
    fn i4(&mut self, what: &str) -> Result<i64, FormatError> {
        let s: [u8; 4] = self.take(4, what)?.try_into().unwrap_or([0; 4]);
        Ok(if self.big {
            i32::from_be_bytes(s)
        } else {
            i32::from_le_bytes(s)
        } as i64)
    }
    fn int(&mut self, what: &str) -> Result<i64, FormatError> {
        if self.i64 {
            let s: [u8; 8] = self.take(8, what)?.try_into().unwrap_or([0; 8]);
            Ok(if self.big {
                i64::from_be_bytes(s)
            } else {
                i64::from_le_bytes(s)
            })
        } else {
            self.i4(what)
        }
    }
    fn f8(&mut self, what: &str) -> Result<f64, FormatError> {
        let s: [u8; 8] = self.take(8, what)?.try_into().unwrap_or([0; 8]);
        Ok(if self.big {
            f64::from_be_bytes(s)
        } else {
            f64::from_le_bytes(s)
        })
    }
    fn f4(&mut self, what: &str) -> Result<f64, FormatError> {
        let s: [u8; 4] = self.take(4, what)?.try_into().unwrap_or([0; 4]);
        Ok(if self.big {
            f32::from_be_bytes(s)
        } else {
            f32::from_le_bytes(s)
        } as f64)
    }
}

fn read_binary(bytes: &[u8], source: &str) -> Result<Vec<Op4Matrix>, FormatError> {
    let le = u32::from_le_bytes([bytes[0], bytes[1], bytes[2], bytes[3]]);
    let (big, reclen) = if le <= 48 {
        (false, le)
    } else {
        (true, u32::from_be_bytes([bytes[0], bytes[1], bytes[2], bytes[3]]))
    };
    let mut f = Bin {
        b: bytes,
        pos: 0,
        big,
        i64: reclen != 24,
        source,
    };
    let bi = if f.i64 { 8 } else { 4 };
    let mut out = Vec::new();
    while f.pos < bytes.len() {
        let start = f.pos;
        let rl = f.i4("a header record length")?;
        if rl != (4 * bi + 2 * bi) as i64 {
            return Err(FormatError::new(
                source,
                format!("byte {start}"),
                format!("record length {rl}"),
                format!("matrix {}: a header record has {} bytes", out.len() + 1, 6 * bi),
            ));
        }
        let cols = f.int("columns")?;
        let rows = f.int("rows")?;
        let form = f.int("form")?;
        let tcode = f.int("type")?;
        let raw = f.take(2 * bi, "the name")?;
        let name = check_name(&String::from_utf8_lossy(raw), out.len());
        f.i4("the header's closing record length")?;
        let kind = Op4Type::from_code(tcode).ok_or_else(|| {
            FormatError::new(
                source,
                format!("matrix {name}"),
                format!("type {tcode}"),
                "expected 1, 2, 3 or 4",
            )
        })?;
        if cols < 0 {
            return Err(FormatError::new(
                source,
                format!("matrix {name}"),
                format!("columns {cols}"),
                "must be ≥ 0",
            ));
        }
        let (cols, nrows) = (cols as usize, rows.unsigned_abs() as usize);
        let complex = kind.is_complex();
        // Words per value: single precision reals are one word; doubles two words with
        // 32-bit integers, one with 64-bit.
        let (wper, single) = if kind.is_single() {
            (1, !f.i64)
        } else {
            (if f.i64 { 1 } else { 2 }, false)
        };
        let mut entries: Vec<(usize, usize, f64, f64)> = Vec::new();
        let mut rec = f.i4("a column record length")?;
        let mut c = f.int("column")? - 1;
        let mut r = f.int("row")?;
        let mut nw = f.int("word count")?;
        let dense = r > 0 && !(c >= cols as i64 && rows < 0);
        let bigmat = rows < 0 || nrows >= 65536;
        let storage = if dense {
            Op4Storage::Dense
        } else if bigmat {
            Op4Storage::Bigmat
        } else {
            Op4Storage::Nonbigmat
        };
        let read_vals = |f: &mut Bin<'_>, count: usize, name: &str| -> Result<Vec<f64>, FormatError> {
            let per = if single { 4 } else { 8 };
            if count.checked_mul(per).is_none_or(|n| n > f.b.len() - f.pos) {
                return Err(FormatError::new(
                    source,
                    format!("matrix {name}, byte {}", f.pos),
                    format!("{count} values"),
                    "more values announced than the file holds (truncated or corrupt)",
                ));
            }
            (0..count)
                .map(|_| {
                    let v = if single { f.f4("a value")? } else { f.f8("a value")? };
                    if v.is_finite() {
                        Ok(v)
                    } else {
                        Err(FormatError::new(
                            source,
                            format!("matrix {name}, byte {}", f.pos - per),
                            format!("{v}"),
                            "a value is not finite",
                        ))
                    }
                })
                .collect()
        };
        let push = |entries: &mut Vec<(usize, usize, f64, f64)>,
                    c: usize,
                    r0: usize,
                    vals: &[f64],
                    name: &str,
                    pos: usize|
         -> Result<(), FormatError> {
            let step = if complex { 2 } else { 1 };
            for (i, ch) in vals.chunks(step).enumerate() {
                let r = r0 + i;
                if r >= nrows || c >= cols {
                    return Err(FormatError::new(
                        source,
                        format!("matrix {name}, byte {pos}"),
                        format!("row {} column {}", r + 1, c + 1),
                        format!("outside its {nrows}×{cols} size"),
                    ));
                }
                let (re, im) = (ch[0], ch.get(1).copied().unwrap_or(0.0));
                if re != 0.0 || im != 0.0 {
                    entries.push((c, r, re, im));
                }
            }
            Ok(())
        };
        while c < cols as i64 {
            let pos = f.pos;
            if c < 0 || nw < 0 || rec < 0 {
                return Err(FormatError::new(
                    source,
                    format!("matrix {name}, byte {pos}"),
                    format!("column {} words {nw}", c + 1),
                    "invalid column header",
                ));
            }
            if dense {
                if r < 1 {
                    return Err(FormatError::new(
                        source,
                        format!("matrix {name}, byte {pos}"),
                        format!("row {r}"),
                        "a dense column starts at row ≥ 1",
                    ));
                }
                let count = nw as usize / wper;
                let vals = read_vals(&mut f, count, &name)?;
                push(&mut entries, c as usize, (r - 1) as usize, &vals, &name, pos)?;
            } else {
                let mut left = nw;
                while left > 0 {
                    let sp = f.pos;
                    let (len, row) = if bigmat {
                        let l1 = f.int("string length")?;
                        let r1 = f.int("string row")?;
                        left -= l1 + 1;
                        ((l1 - 1) / wper as i64, r1 - 1)
                    } else {
                        let is = f.int("packed string header")?;
                        let l1 = (is >> 16) - 1;
                        let r1 = is - ((l1 + 1) << 16) - 1;
                        left -= l1 + 1;
                        (l1 / wper as i64, r1)
                    };
                    if len < 0 || row < 0 {
                        return Err(FormatError::new(
                            source,
                            format!("matrix {name}, byte {sp}"),
                            format!("length {len} row {}", row + 1),
                            "invalid sparse string",
                        ));
                    }
                    let vals = read_vals(&mut f, len as usize, &name)?;
                    push(&mut entries, c as usize, row as usize, &vals, &name, sp)?;
                }
            }
            f.i4("a column's closing record length")?;
            rec = f.i4("a column record length")?;
            c = f.int("column")? - 1;
            r = f.int("row")?;
            nw = f.int("word count")?;
        }
        // The rest of the terminating record and its closing length.
        let rest = rec - 3 * bi as i64;
        if rest < 0 {
            return Err(FormatError::new(
                source,
                format!("matrix {name}, byte {}", f.pos),
                format!("record length {rec}"),
                "the terminating record is shorter than its header",
            ));
        }
        f.take(rest as usize, "the terminating record")?;
        f.i4("the terminating record's closing length")?;
        let _ = r;
        out.push(Op4Matrix::sorted(name, nrows, cols, form, kind, storage, entries));
    }
    Ok(out)
}

/// Writes matrices as an ASCII OP4 file (dense, double precision, `1P,3E24.16`), which
/// [`read`] and NASTRAN/pyyeti read back.
pub fn write_ascii(mats: &[(&str, usize, usize, &[f64])]) -> String {
    let mut s = String::new();
    for &(name, rows, cols, data) in mats {
        let form = if rows == cols { 1 } else { 2 };
        let nm: String = name.to_uppercase().chars().take(8).collect();
        s.push_str(&format!("{cols:>8}{rows:>8}{form:>8}{:>8}{nm:<8}1P,3E24.16\n", 2));
        for c in 0..cols {
            let col = &data[c * rows..(c + 1) * rows];
            let (Some(first), Some(last)) = (col.iter().position(|v| *v != 0.0), col.iter().rposition(|v| *v != 0.0))
            else {
                continue;
            };
            s.push_str(&format!("{:>8}{:>8}{:>8}\n", c + 1, first + 1, last - first + 1));
            for chunk in col[first..=last].chunks(3) {
                for v in chunk {
                    s.push_str(&format!("{:>24}", fortran_e(*v, 16)));
                }
                s.push('\n');
            }
        }
        s.push_str(&format!("{:>8}{:>8}{:>8}\n", cols + 1, 1, 1));
        s.push_str(&format!("{:>24}\n", fortran_e(0.0, 16)));
    }
    s
}

/// `1.2345678901234567E+00` style (mantissa with `digits` decimals, signed 2-digit
/// exponent at least).
pub fn fortran_e(v: f64, digits: usize) -> String {
    let s = format!("{:.*e}", digits, v);
    match s.split_once('e') {
        Some((m, e)) => {
            let ei: i32 = e.parse().unwrap_or(0);
            format!("{m}E{}{:02}", if ei < 0 { '-' } else { '+' }, ei.abs())
        }
        None => s,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ascii_round_trip_and_guards() {
        let a = [1.5, 0.0, -2.25, 1e-300, 0.0, 3.0];
        let text = write_ascii(&[("kaa", 3, 2, &a)]);
        let m = read(text.as_bytes(), "t.op4").unwrap();
        assert_eq!((m[0].name.as_str(), m[0].rows, m[0].cols), ("kaa", 3, 2));
        assert_eq!(m[0].dense_re().unwrap(), a.to_vec());
        // A header claiming 10⁷ × 10⁷ with one value allocates one entry.
        // Bigmat: a column of 4 words = one string header (L + 1 = 3: one double, two
        // words) + the value.
        let huge = "10000000-9999999       2       2HUGE    1P,3E24.16\n       1       0       4\n       3       1\n 1.0000000000000000E+00\n10000001       1       1\n 0.0000000000000000E+00\n";
        let m = read(huge.as_bytes(), "h.op4").unwrap();
        assert_eq!((m[0].rows, m[0].entries.len()), (9_999_999, 1));
        assert!(m[0].dense_re().is_err());
        // Truncated and corrupt files are errors, not panics.
        for cut in [10, 40, 70, text.len() - 30] {
            let _ = read(&text.as_bytes()[..cut], "cut.op4");
        }
        let bad = text.replacen("1.5000000000000000E+00", "1.5000000000000000X+00", 1);
        let e = read(bad.as_bytes(), "bad.op4").unwrap_err().to_string();
        assert!(e.contains("bad.op4") && e.contains("line 3"), "{e}");
    }
}
