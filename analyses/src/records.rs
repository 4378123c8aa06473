//! Measured records as CSV text: a time column and one column per channel.
//!
//! # Purpose
//! The user's own test data (free decays, impulse responses, identification records)
//! reaches the analyses through this reader. It takes text, not paths: the app reads the
//! file and passes its name for the messages.
//!
//! # Format
//! * Lines starting with `#` are comments; blank lines are skipped.
//! * The first other line is the header. A cell is `name`, `name (unit)` or `name [unit]`.
//! * The separator is `,` (or `;` or a tab, detected from the header).
//! * If the first column is named `t`, `time`, `t_s` or `time_s` (any case), it is the time
//!   in seconds (unit `s`, or `ms` which is converted); the samples must be uniformly
//!   spaced (to 10⁻⁶ of the step, the rounding of a printed time column). Otherwise every
//!   column is a channel and the sample time must be given.
//! * Every other cell is a finite number.
//!
//! # Errors
//! [`RecordError`] names the source, the line, the column and the value. Records larger
//! than [`MAX_CELLS`] are refused before they are stored.

use serde::Serialize;

/// Largest number of numeric cells in one record (8·10⁷ bytes as f64).
pub const MAX_CELLS: usize = 10_000_000;

/// A channel of a record.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Channel {
    /// Name from the header.
    pub name: String,
    /// Unit from the header (may be empty).
    pub unit: String,
}

/// A uniformly sampled multichannel record.
#[derive(Debug, Clone, PartialEq)]
pub struct Record {
    /// Where it came from (file name), for messages and the recording.
    pub source: String,
    /// Sample time (s).
    pub dt_s: f64,
    /// Time of the first sample (s).
    pub t0_s: f64,
    /// The channels.
    pub channels: Vec<Channel>,
    /// Samples, row-major: `data[k * channels.len() + j]` is channel `j` at sample `k`.
    pub data: Vec<f64>,
}

impl Record {
    /// Number of samples.
    pub fn n_samples(&self) -> usize {
        self.data.len() / self.channels.len().max(1)
    }

    /// Channel `j` as a vector.
    pub fn column(&self, j: usize) -> Vec<f64> {
        let p = self.channels.len();
        (0..self.n_samples()).map(|k| self.data[k * p + j]).collect()
    }

    /// The times of the samples.
    pub fn times(&self) -> Vec<f64> {
        (0..self.n_samples())
            .map(|k| self.t0_s + k as f64 * self.dt_s)
            .collect()
    }
}

/// Why a record was rejected.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RecordError {
    /// A problem at a place in the text.
    #[error("{file}: {place}: {reason}")]
    At {
        /// Source (file) name.
        file: String,
        /// `line 4, column 2 (y1)` or `header`.
        place: String,
        /// What is wrong.
        reason: String,
    },
}

fn err(source: &str, place: impl Into<String>, reason: impl Into<String>) -> RecordError {
    RecordError::At {
        file: source.into(),
        place: place.into(),
        reason: reason.into(),
    }
}

fn header_cell(cell: &str) -> Channel {
    let c = cell.trim().trim_matches('"').trim();
    for (open, close) in [('(', ')'), ('[', ']')] {
        if let Some(i) = c.rfind(open)
            && c.ends_with(close)
            && i > 0
        {
            return Channel {
                name: c[..i].trim().to_string(),
                unit: c[i + 1..c.len() - 1].trim().to_string(),
            };
        }
    }
    Channel {
        name: c.to_string(),
        unit: String::new(),
    }
}

fn is_time(ch: &Channel) -> bool {
    matches!(
        ch.name.to_ascii_lowercase().as_str(),
        "t" | "time" | "t_s" | "time_s" | "t_ms" | "time_ms"
    )
}

/// Parses a CSV record. `dt_s` is the sample time when the text has no time column; with
/// a time column it must agree with it (or be `None`).
pub fn parse_csv(text: &str, source: &str, dt_s: Option<f64>) -> Result<Record, RecordError> {
    if let Some(dt) = dt_s
        && !(dt.is_finite() && dt > 0.0)
    {
        return Err(err(
            source,
            "sample time",
            format!("dt = {dt}: must be finite and > 0 s"),
        ));
    }
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty() && !l.trim_start().starts_with('#'));
    let Some((_, header)) = lines.next() else {
        return Err(err(
            source,
            "header",
            "no header line (the file is empty or all comments)",
        ));
    };
    let sep = [',', ';', '\t']
        .into_iter()
        .max_by_key(|c| header.matches(*c).count())
        .unwrap_or(',');
    let cols: Vec<Channel> = header.split(sep).map(header_cell).collect();
    for (j, c) in cols.iter().enumerate() {
        if c.name.is_empty() {
            return Err(err(source, format!("header, column {}", j + 1), "empty column name"));
        }
        if c.name.parse::<f64>().is_ok() {
            return Err(err(
                source,
                format!("header, column {}", j + 1),
                format!("`{}` is a number: the first line must name the columns", c.name),
            ));
        }
    }
    let has_time = is_time(&cols[0]);
    let lname = cols[0].name.to_ascii_lowercase();
    let time_scale = if !has_time {
        1.0
    } else if lname.ends_with("_ms") || cols[0].unit == "ms" {
        1e-3
    } else if cols[0].unit.is_empty() || cols[0].unit == "s" {
        1.0
    } else {
        return Err(err(
            source,
            format!("header, column 1 ({})", cols[0].name),
            format!("time unit `{}`: expected s or ms", cols[0].unit),
        ));
    };
    let channels: Vec<Channel> = if has_time { cols[1..].to_vec() } else { cols.clone() };
    if channels.is_empty() {
        return Err(err(source, "header", "a time column but no channel columns"));
    }
    if !has_time && dt_s.is_none() {
        return Err(err(
            source,
            format!("header, column 1 ({})", cols[0].name),
            "no time column (first column named t, time, t_s or time_s): give the sample time",
        ));
    }
    let width = cols.len();
    let mut t = Vec::new();
    let mut data = Vec::new();
    for (ln, line) in lines {
        let cells: Vec<&str> = line.split(sep).collect();
        if cells.len() != width {
            return Err(err(
                source,
                format!("line {}", ln + 1),
                format!("{} cells, the header has {width}", cells.len()),
            ));
        }
        if data.len() + width > MAX_CELLS {
            return Err(err(
                source,
                format!("line {}", ln + 1),
                format!("more than {MAX_CELLS} values: split the record"),
            ));
        }
        for (j, cell) in cells.iter().enumerate() {
            let c = cell.trim().trim_matches('"');
            let v: f64 = c.parse().map_err(|_| {
                err(
                    source,
                    format!("line {}, column {} ({})", ln + 1, j + 1, cols[j].name),
                    format!("`{c}` is not a number"),
                )
            })?;
            if !v.is_finite() {
                return Err(err(
                    source,
                    format!("line {}, column {} ({})", ln + 1, j + 1, cols[j].name),
                    format!("`{c}` is not finite"),
                ));
            }
            if has_time && j == 0 {
                t.push(v * time_scale);
            } else {
                data.push(v);
            }
        }
    }
    let n = data.len() / channels.len();
    if n < 2 {
        return Err(err(source, "data", format!("{n} samples: a record needs at least 2")));
    }
    let (t0, dt) = if has_time {
        let dt = (t[n - 1] - t[0]) / (n - 1) as f64;
        if !(dt > 0.0 && dt.is_finite()) {
            return Err(err(
                source,
                "time column",
                format!("times from {} to {} s: must increase", t[0], t[n - 1]),
            ));
        }
        for (k, tk) in t.iter().enumerate() {
            let expect = t[0] + k as f64 * dt;
            if (tk - expect).abs() > 1e-6 * dt.max(1e-300) + 1e-9 * t[n - 1].abs().max(t[0].abs()) {
                return Err(err(
                    source,
                    format!("time column, sample {}", k + 1),
                    format!(
                        "t = {tk} s where uniform sampling at dt = {dt} s gives {expect} s: the samples must be uniformly spaced"
                    ),
                ));
            }
        }
        if let Some(given) = dt_s
            && (given - dt).abs() > 1e-6 * dt
        {
            return Err(err(
                source,
                "time column",
                format!("sample time {dt} s differs from the given dt = {given} s"),
            ));
        }
        (t[0], dt)
    } else {
        (0.0, dt_s.unwrap_or(1.0))
    };
    Ok(Record {
        source: source.into(),
        dt_s: dt,
        t0_s: t0,
        channels,
        data,
    })
}

/// The `# key = value` comment lines of a record (the design `acoss simulate` writes),
/// in file order; other comments are skipped.
pub fn comment_values(text: &str) -> Vec<(String, String)> {
    text.lines()
        .filter_map(|l| l.trim().strip_prefix('#'))
        .filter_map(|l| {
            let (k, v) = l.split_once('=')?;
            let k = k.trim();
            (!k.is_empty() && k.chars().all(|c| c.is_ascii_alphanumeric() || c == '_'))
                .then(|| (k.to_string(), v.trim().to_string()))
        })
        .collect()
}

/// The record as CSV text with a `time (s)` column (read back by [`parse_csv`]).
pub fn to_csv(r: &Record) -> String {
    let mut s = String::from("time (s)");
    for c in &r.channels {
        if c.unit.is_empty() {
            s.push_str(&format!(",{}", c.name));
        } else {
            s.push_str(&format!(",{} ({})", c.name, c.unit));
        }
    }
    s.push('\n');
    let p = r.channels.len();
    for k in 0..r.n_samples() {
        s.push_str(&format!("{:e}", r.t0_s + k as f64 * r.dt_s));
        for j in 0..p {
            s.push_str(&format!(",{:e}", r.data[k * p + j]));
        }
        s.push('\n');
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_time_units_and_channels() {
        let r = parse_csv(
            "# test\ntime (s),y1 (m),y2 [m/s]\n0,1,2\n0.5,3,4\n1.0,5,6\n",
            "a.csv",
            None,
        )
        .unwrap();
        assert_eq!(r.dt_s, 0.5);
        assert_eq!(r.channels[1].unit, "m/s");
        assert_eq!(r.column(1), vec![2.0, 4.0, 6.0]);
        let back = parse_csv(&to_csv(&r), "b.csv", None).unwrap();
        assert_eq!(back.data, r.data);
        let ms = parse_csv("t_ms;y\n0;1\n10;2\n", "c.csv", None).unwrap();
        assert!((ms.dt_s - 0.01).abs() < 1e-15);
        let nt = parse_csv("y1,y2\n1,2\n3,4\n", "d.csv", Some(0.1)).unwrap();
        assert_eq!((nt.n_samples(), nt.dt_s), (2, 0.1));
    }

    #[test]
    fn errors_name_line_column_and_value() {
        let e = parse_csv("t,y\n0,1\n1,abc\n", "a.csv", None).unwrap_err().to_string();
        assert!(e.contains("a.csv: line 3, column 2 (y): `abc` is not a number"), "{e}");
        let e = parse_csv("t,y\n0,1\n1,2\n3,4\n", "a.csv", None)
            .unwrap_err()
            .to_string();
        assert!(e.contains("uniformly spaced"), "{e}");
        let e = parse_csv("y1,y2\n1,2\n", "a.csv", None).unwrap_err().to_string();
        assert!(e.contains("give the sample time"), "{e}");
        let e = parse_csv("t,y\n0,1\n1,nan\n", "a.csv", None).unwrap_err().to_string();
        assert!(e.contains("not finite"), "{e}");
        let e = parse_csv("t,y\n0,1,2\n", "a.csv", None).unwrap_err().to_string();
        assert!(e.contains("3 cells"), "{e}");
        assert!(parse_csv("", "a.csv", None).is_err());
        assert!(parse_csv("1,2\n3,4\n", "a.csv", Some(1.0)).is_err());
    }
}
