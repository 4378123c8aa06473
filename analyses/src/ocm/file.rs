//! The user's tracking task as a file (schema `acoss-ocm-task/1`) and the measured
//! statistics as CSV.
//!
//! # Task file (TOML)
//! ```toml
//! schema = "acoss-ocm-task/1"
//! name = "my pursuit task"
//! preset = "pursuit-k-s"        # or "pursuit-k-s2", or give [command], [plant] and [[observation]]
//! k = 1.0                       # plant gain of a preset
//!
//! [operator]                    # the parameters (starting values of the search)
//! tau_s = 0.13
//! tau_n_s = [0.09]
//! motor_noise_db = [-18.0]
//! q = [2380.0, 377.0, 0.0, 0.0]          # presets: one per observation [ε, dε/dt, θ_c, dθ_c/dt]
//! obs_noise_db = [-11.0, -10.0, -7.0, -10.0]
//!
//! [identify]
//! free = ["tau_s", "tau_n_s[0]", "q[1]", "motor_noise_db[0]", "obs_noise_db[0]"]
//!
//! [conventions]                 # optional; these are the defaults
//! pi_factor = true
//! motor_reference = "commanded" # or "control"
//! # g = [1.0]                   # give g instead of solving it for τ_n
//! # delay = "pade1"             # first-order Padé delay instead of the exact one
//! ```
//! A general task gives the command filter (`[command] a, d, w`), the plant
//! (`[plant] a, b, states, controls`), one `[[observation]]` per observed variable
//! (`name`, `row` on χ = [y_c; x; u_p], and `q`, `noise_db`), and `commands`/`errors`
//! (rows on χ of the tracked commands and their errors).
//!
//! # CSV
//! * Covariance and σ: an n×n matrix in the task's state order, optionally with a header
//!   row of state names.
//! * Describing function: header `omega_rad_per_s,gain,gain_sigma,phase_deg,phase_sigma_deg,remnant,remnant_sigma`,
//!   optionally an eighth column `remnant_omegas_rad_per_s`: the frequencies (separated by
//!   `;`) whose periodogram was averaged for the remnant; the model is then averaged over
//!   them too (`acoss ocm simulate` writes it).

use super::ident::{CovarianceData, FrequencyData, ParamId};
use super::model::{Conventions, MotorReference, Params, RateWeight, Task};
use super::tasks::{Plant, pursuit};
use faer::Mat;
use serde::Deserialize;

/// Why a task or statistics file was refused: the file, the field and the value.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{source_name}: {field}: {message}")]
pub struct FileError {
    /// File name.
    pub source_name: String,
    /// Field or line.
    pub field: String,
    /// What is wrong.
    pub message: String,
}

fn err(src: &str, field: impl Into<String>, message: impl Into<String>) -> FileError {
    FileError {
        source_name: src.into(),
        field: field.into(),
        message: message.into(),
    }
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawTask {
    schema: String,
    #[serde(default)]
    name: Option<String>,
    #[serde(default)]
    preset: Option<String>,
    #[serde(default)]
    k: Option<f64>,
    #[serde(default)]
    command: Option<RawCommand>,
    #[serde(default)]
    plant: Option<RawPlant>,
    #[serde(default)]
    observation: Vec<RawObs>,
    #[serde(default)]
    commands: Option<Vec<Vec<f64>>>,
    #[serde(default)]
    errors: Option<Vec<Vec<f64>>>,
    operator: RawOperator,
    identify: RawIdentify,
    #[serde(default)]
    conventions: Option<RawConventions>,
    /// Where an identified task came from (written by `acoss ocm identify`; not used).
    #[serde(default)]
    #[allow(dead_code)]
    provenance: Option<toml::Value>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCommand {
    a: Vec<Vec<f64>>,
    d: Vec<Vec<f64>>,
    w: Vec<Vec<f64>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawPlant {
    a: Vec<Vec<f64>>,
    b: Vec<Vec<f64>>,
    states: Vec<String>,
    controls: Vec<String>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawObs {
    name: String,
    row: Vec<f64>,
    q: f64,
    noise_db: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawOperator {
    tau_s: f64,
    tau_n_s: Vec<f64>,
    motor_noise_db: Vec<f64>,
    #[serde(default)]
    q: Option<Vec<f64>>,
    #[serde(default)]
    obs_noise_db: Option<Vec<f64>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawIdentify {
    free: Vec<String>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawConventions {
    #[serde(default)]
    pi_factor: Option<bool>,
    #[serde(default)]
    motor_reference: Option<String>,
    #[serde(default)]
    g: Option<Vec<f64>>,
    #[serde(default)]
    delay: Option<String>,
}

/// A parsed task file.
#[derive(Debug, Clone)]
pub struct TaskFile {
    /// The task.
    pub task: Task,
    /// Starting parameters.
    pub start: Params,
    /// Parameters to identify.
    pub free: Vec<ParamId>,
    /// Conventions.
    pub conventions: Conventions,
    /// The preset it names, if any.
    pub preset: Option<String>,
    /// The plant gain of a preset.
    pub k: Option<f64>,
}

fn matrix(src: &str, field: &str, rows: &[Vec<f64>]) -> Result<Mat<f64>, FileError> {
    let r = rows.len();
    let c = rows.first().map_or(0, Vec::len);
    if r == 0 || c == 0 {
        return Err(err(src, field, "must be a non-empty matrix (a list of rows)"));
    }
    for (i, row) in rows.iter().enumerate() {
        if row.len() != c {
            return Err(err(
                src,
                format!("{field}[{i}]"),
                format!("has {} entries, the first row {c}", row.len()),
            ));
        }
        if let Some(v) = row.iter().find(|v| !v.is_finite()) {
            return Err(err(src, format!("{field}[{i}]"), format!("entry {v} is not finite")));
        }
        if let Some(v) = row.iter().find(|v| v.abs() > 1e12) {
            return Err(err(
                src,
                format!("{field}[{i}]"),
                format!("entry {v} is larger than 1e12"),
            ));
        }
    }
    Ok(Mat::from_fn(r, c, |i, j| rows[i][j]))
}

/// Parses a free-parameter name: `tau_s`, `tau_n_s[k]`, `q[i]`, `obs_noise_db[i]`,
/// `motor_noise_db[k]`.
pub fn parse_param(s: &str) -> Option<ParamId> {
    let s = s.trim();
    if s == "tau_s" {
        return Some(ParamId::Tau);
    }
    let (name, rest) = s.split_once('[')?;
    let idx: usize = rest.strip_suffix(']')?.trim().parse().ok()?;
    Some(match name.trim() {
        "tau_n_s" => ParamId::TauN(idx),
        "q" => ParamId::Q(idx),
        "obs_noise_db" => ParamId::ObsNoise(idx),
        "motor_noise_db" => ParamId::MotorNoise(idx),
        _ => return None,
    })
}

/// The file name of a parameter (inverse of [`parse_param`]).
pub fn param_key(id: ParamId) -> String {
    match id {
        ParamId::Tau => "tau_s".into(),
        ParamId::TauN(k) => format!("tau_n_s[{k}]"),
        ParamId::Q(i) => format!("q[{i}]"),
        ParamId::ObsNoise(i) => format!("obs_noise_db[{i}]"),
        ParamId::MotorNoise(k) => format!("motor_noise_db[{k}]"),
    }
}

/// Parses a task file.
pub fn parse_task(text: &str, src: &str) -> Result<TaskFile, FileError> {
    let raw: RawTask = toml::from_str(text).map_err(|e| {
        let span = e.span().map(|s| format!(" (byte {})", s.start)).unwrap_or_default();
        err(src, format!("TOML{span}"), e.message().to_string())
    })?;
    if raw.schema != "acoss-ocm-task/1" {
        return Err(err(
            src,
            "schema",
            format!("\"{}\": expected \"acoss-ocm-task/1\"", raw.schema),
        ));
    }
    let (task, q, noise) = match raw.preset.as_deref() {
        Some(p) => {
            let plant = match p {
                "pursuit-k-s" => Plant::Integrator,
                "pursuit-k-s2" => Plant::DoubleIntegrator,
                other => {
                    return Err(err(
                        src,
                        "preset",
                        format!("\"{other}\": expected \"pursuit-k-s\" or \"pursuit-k-s2\""),
                    ));
                }
            };
            if raw.command.is_some() || raw.plant.is_some() || !raw.observation.is_empty() {
                return Err(err(
                    src,
                    "preset",
                    "a preset task takes no [command], [plant] or [[observation]] sections",
                ));
            }
            let k = raw.k.unwrap_or(1.0);
            if !(k.is_finite() && k > 0.0 && k <= 1e6) {
                return Err(err(src, "k", format!("{k}: the plant gain must be in (0, 1e6]")));
            }
            let q = raw.operator.q.clone().ok_or_else(|| {
                err(
                    src,
                    "operator.q",
                    "missing: one weight per observation [ε, dε/dt, θ_c, dθ_c/dt]",
                )
            })?;
            let n = raw.operator.obs_noise_db.clone().ok_or_else(|| {
                err(
                    src,
                    "operator.obs_noise_db",
                    "missing: one ratio per observation [ε, dε/dt, θ_c, dθ_c/dt]",
                )
            })?;
            let mut t = pursuit(plant, k);
            if let Some(name) = &raw.name {
                t.name = name.clone();
            }
            (t, q, n)
        }
        None => {
            let c = raw
                .command
                .as_ref()
                .ok_or_else(|| err(src, "command", "missing (give a preset or [command] a, d, w)"))?;
            let p = raw.plant.as_ref().ok_or_else(|| {
                err(
                    src,
                    "plant",
                    "missing (give a preset or [plant] a, b, states, controls)",
                )
            })?;
            if raw.observation.is_empty() {
                return Err(err(src, "observation", "at least one [[observation]] is needed"));
            }
            let a_c = matrix(src, "command.a", &c.a)?;
            let nc = a_c.nrows();
            let a_p = matrix(src, "plant.a", &p.a)?;
            let np = a_p.nrows();
            let b_p = matrix(src, "plant.b", &p.b)?;
            let m = b_p.ncols();
            let rows: Vec<Vec<f64>> = raw.observation.iter().map(|o| o.row.clone()).collect();
            let t = Task {
                name: raw.name.clone().unwrap_or_else(|| "task".into()),
                a_c,
                d_c: matrix(src, "command.d", &c.d)?,
                w_c: matrix(src, "command.w", &c.w)?,
                a_p,
                b_p,
                c_obs: matrix(src, "observation.row", &rows)?,
                c_cmd: matrix(
                    src,
                    "commands",
                    raw.commands
                        .as_deref()
                        .ok_or_else(|| err(src, "commands", "missing: rows on χ of the tracked commands"))?,
                )?,
                c_err: matrix(
                    src,
                    "errors",
                    raw.errors
                        .as_deref()
                        .ok_or_else(|| err(src, "errors", "missing: rows on χ of the tracking errors"))?,
                )?,
                state_names: {
                    if p.states.len() != nc + np + m {
                        return Err(err(
                            src,
                            "plant.states",
                            format!(
                                "{} names: need {} (χ = [y_c ({nc}); x ({np}); u_p ({m})])",
                                p.states.len(),
                                nc + np + m
                            ),
                        ));
                    }
                    p.states.clone()
                },
                obs_names: raw.observation.iter().map(|o| o.name.clone()).collect(),
                control_names: p.controls.clone(),
            };
            (
                t,
                raw.observation.iter().map(|o| o.q).collect(),
                raw.observation.iter().map(|o| o.noise_db).collect(),
            )
        }
    };
    task.validate().map_err(|e| err(src, "task", e.to_string()))?;
    let start = Params {
        tau_s: raw.operator.tau_s,
        tau_n_s: raw.operator.tau_n_s.clone(),
        q,
        obs_noise_db: noise,
        motor_noise_db: raw.operator.motor_noise_db.clone(),
    };
    super::model::check_params(&task, &start).map_err(|e| err(src, "operator", e.to_string()))?;
    let mut free = Vec::new();
    for (i, f) in raw.identify.free.iter().enumerate() {
        let id = parse_param(f).ok_or_else(|| {
            err(
                src,
                format!("identify.free[{i}]"),
                format!("\"{f}\": expected tau_s, tau_n_s[k], q[i], obs_noise_db[i] or motor_noise_db[k]"),
            )
        })?;
        let ok = match id {
            ParamId::Tau => true,
            ParamId::TauN(k) | ParamId::MotorNoise(k) => k < task.m(),
            ParamId::Q(i) | ParamId::ObsNoise(i) => i < task.n_y(),
        };
        if !ok {
            return Err(err(
                src,
                format!("identify.free[{i}]"),
                format!("\"{f}\": index out of range"),
            ));
        }
        if matches!(id, ParamId::Q(i) if start.q[i] == 0.0) {
            return Err(err(
                src,
                format!("identify.free[{i}]"),
                format!(
                    "\"{f}\": a weight that starts at 0 cannot be searched in relative steps; give it a positive start"
                ),
            ));
        }
        if free.contains(&id) {
            return Err(err(
                src,
                format!("identify.free[{i}]"),
                format!("\"{f}\" is listed twice"),
            ));
        }
        free.push(id);
    }
    if free.is_empty() {
        return Err(err(src, "identify.free", "lists no parameter"));
    }
    let mut conventions = Conventions::default();
    if let Some(c) = &raw.conventions {
        if let Some(p) = c.pi_factor {
            conventions.pi_factor = p;
        }
        if let Some(m) = &c.motor_reference {
            conventions.motor_reference = match m.as_str() {
                "commanded" => MotorReference::Commanded,
                "control" => MotorReference::Control,
                other => {
                    return Err(err(
                        src,
                        "conventions.motor_reference",
                        format!("\"{other}\": expected \"commanded\" or \"control\""),
                    ));
                }
            };
        }
        if let Some(d) = &c.delay {
            conventions.delay = match d.as_str() {
                "exact" => super::model::DelayModel::Exact,
                "pade1" => super::model::DelayModel::Pade1,
                other => {
                    return Err(err(
                        src,
                        "conventions.delay",
                        format!("\"{other}\": expected \"exact\" or \"pade1\""),
                    ));
                }
            };
        }
        if let Some(g) = &c.g {
            if g.len() != task.m() || g.iter().any(|v| !(v.is_finite() && *v > 0.0)) {
                return Err(err(
                    src,
                    "conventions.g",
                    format!("{g:?}: needs {} positive rate weights", task.m()),
                ));
            }
            if free.iter().any(|f| matches!(f, ParamId::TauN(_))) {
                return Err(err(
                    src,
                    "conventions.g",
                    "with g given, τ_n follows from the cost: remove tau_n_s[k] from identify.free",
                ));
            }
            conventions.rate_weight = RateWeight::Given(g.clone());
        }
    }
    Ok(TaskFile {
        task,
        start,
        free,
        conventions,
        preset: raw.preset,
        k: raw.k,
    })
}

fn csv_rows(text: &str) -> Vec<(usize, Vec<String>)> {
    text.lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty() && !l.trim_start().starts_with('#'))
        .map(|(i, l)| (i + 1, l.split(',').map(|c| c.trim().to_string()).collect()))
        .collect()
}

/// Reads an n×n matrix (covariance or σ), optionally with a header row.
pub fn parse_matrix_csv(text: &str, src: &str, n: usize) -> Result<Vec<Vec<f64>>, FileError> {
    let mut rows = csv_rows(text);
    if let Some((_, first)) = rows.first()
        && first.iter().any(|c| c.parse::<f64>().is_err())
    {
        rows.remove(0);
    }
    if rows.len() != n {
        return Err(err(
            src,
            "rows",
            format!(
                "{} numeric rows: the task's state χ has {n} entries, so an {n}×{n} matrix is needed",
                rows.len()
            ),
        ));
    }
    let mut out = Vec::with_capacity(n);
    for (line, r) in rows {
        if r.len() != n {
            return Err(err(
                src,
                format!("line {line}"),
                format!("{} columns, expected {n}", r.len()),
            ));
        }
        let mut v = Vec::with_capacity(n);
        for (j, c) in r.iter().enumerate() {
            let x: f64 = c.parse().map_err(|_| {
                err(
                    src,
                    format!("line {line}, column {}", j + 1),
                    format!("\"{c}\" is not a number"),
                )
            })?;
            if !x.is_finite() {
                return Err(err(
                    src,
                    format!("line {line}, column {}", j + 1),
                    format!("{x} is not finite"),
                ));
            }
            v.push(x);
        }
        out.push(v);
    }
    for (i, row) in out.iter().enumerate() {
        for (j, other) in out.iter().enumerate().take(i) {
            let (a, b) = (row[j], other[i]);
            if (a - b).abs() > 1e-9 * a.abs().max(b.abs()).max(1e-300) {
                return Err(err(
                    src,
                    format!("entries ({}, {}) and ({}, {})", i + 1, j + 1, j + 1, i + 1),
                    format!("{a} and {b}: a covariance matrix (and its σ) must be symmetric"),
                ));
            }
        }
    }
    Ok(out)
}

/// Covariance data from its CSV and (optionally) the σ CSV; without σ, σ_ij =
/// 0.05·√(X_ii X_jj) (returned flag `true`).
pub fn covariance_data(
    cov_text: &str,
    cov_src: &str,
    sigma: Option<(&str, &str)>,
    n: usize,
) -> Result<(CovarianceData, bool), FileError> {
    let mean = parse_matrix_csv(cov_text, cov_src, n)?;
    for (i, row) in mean.iter().enumerate() {
        if row[i] < 0.0 {
            return Err(err(
                cov_src,
                format!("entry ({}, {})", i + 1, i + 1),
                format!("{}: a variance cannot be negative", row[i]),
            ));
        }
    }
    match sigma {
        Some((t, s)) => {
            let sig = parse_matrix_csv(t, s, n)?;
            for (i, row) in sig.iter().enumerate() {
                for (j, v) in row.iter().enumerate() {
                    if *v < 0.0 {
                        return Err(err(
                            s,
                            format!("entry ({}, {})", i + 1, j + 1),
                            format!("{v}: σ cannot be negative"),
                        ));
                    }
                }
            }
            Ok((CovarianceData { mean, sigma: sig }, false))
        }
        None => {
            let sig = (0..n)
                .map(|i| (0..n).map(|j| 0.05 * (mean[i][i] * mean[j][j]).sqrt()).collect())
                .collect();
            Ok((CovarianceData { mean, sigma: sig }, true))
        }
    }
}

/// The describing-function CSV header.
pub const DF_HEADER: &str = "omega_rad_per_s,gain,gain_sigma,phase_deg,phase_sigma_deg,remnant,remnant_sigma";

/// Reads the describing-function CSV.
pub fn parse_df_csv(text: &str, src: &str) -> Result<FrequencyData, FileError> {
    let rows = csv_rows(text);
    let Some((hline, header)) = rows.first() else {
        return Err(err(
            src,
            "header",
            format!("the file is empty; expected the header `{DF_HEADER}`"),
        ));
    };
    let want: Vec<&str> = DF_HEADER.split(',').collect();
    let got: Vec<&str> = header.iter().map(String::as_str).collect();
    let with_bins = got.len() == 8 && got[7] == "remnant_omegas_rad_per_s";
    if got[..got.len().min(7)] != want[..] || !(got.len() == 7 || with_bins) {
        return Err(err(
            src,
            format!("line {hline}"),
            format!("header must be `{DF_HEADER}` (and optionally `,remnant_omegas_rad_per_s`)"),
        ));
    }
    let ncol = if with_bins { 8 } else { 7 };
    let mut f = FrequencyData {
        omega: Vec::new(),
        gain: Vec::new(),
        gain_sigma: Vec::new(),
        phase_deg: Vec::new(),
        phase_sigma: Vec::new(),
        remnant: Vec::new(),
        remnant_sigma: Vec::new(),
        remnant_omega: Vec::new(),
    };
    for (line, r) in rows.iter().skip(1) {
        if r.len() != ncol {
            return Err(err(
                src,
                format!("line {line}"),
                format!("{} columns, expected {ncol}", r.len()),
            ));
        }
        if with_bins {
            let mut ws = Vec::new();
            for c in r[7].split(';').filter(|c| !c.trim().is_empty()) {
                let w: f64 = c
                    .trim()
                    .parse()
                    .ok()
                    .filter(|w: &f64| w.is_finite() && *w > 0.0)
                    .ok_or_else(|| {
                        err(
                            src,
                            format!("line {line}, column remnant_omegas_rad_per_s"),
                            format!("\"{c}\" is not a positive frequency"),
                        )
                    })?;
                ws.push(w);
            }
            f.remnant_omega.push(ws);
        }
        let mut v = [0.0; 7];
        for (j, c) in r.iter().take(7).enumerate() {
            v[j] = c.parse().ok().filter(|x: &f64| x.is_finite()).ok_or_else(|| {
                err(
                    src,
                    format!("line {line}, column {}", want[j]),
                    format!("\"{c}\" is not a finite number"),
                )
            })?;
        }
        if !(v[0] > 0.0 && v[0] <= 1e4) {
            return Err(err(
                src,
                format!("line {line}, omega_rad_per_s"),
                format!("{}: must be in (0, 1e4]", v[0]),
            ));
        }
        for (j, name) in [(1, "gain"), (5, "remnant")] {
            if v[j] <= 0.0 {
                return Err(err(
                    src,
                    format!("line {line}, {name}"),
                    format!("{}: must be positive", v[j]),
                ));
            }
        }
        for (j, name) in [(2, "gain_sigma"), (4, "phase_sigma_deg"), (6, "remnant_sigma")] {
            if v[j] <= 0.0 {
                return Err(err(
                    src,
                    format!("line {line}, {name}"),
                    format!("{}: a σ must be positive", v[j]),
                ));
            }
        }
        f.omega.push(v[0]);
        f.gain.push(v[1]);
        f.gain_sigma.push(v[2]);
        f.phase_deg.push(v[3]);
        f.phase_sigma.push(v[4]);
        f.remnant.push(v[5]);
        f.remnant_sigma.push(v[6]);
    }
    if f.omega.is_empty() {
        return Err(err(src, "rows", "no data rows after the header"));
    }
    Ok(f)
}

/// CSV of a matrix with a header of state names.
pub fn matrix_csv(names: &[String], m: &[Vec<f64>]) -> String {
    let mut s = names.iter().map(|n| n.replace(',', ";")).collect::<Vec<_>>().join(",");
    s.push('\n');
    for r in m {
        s.push_str(&r.iter().map(|v| format!("{v:e}")).collect::<Vec<_>>().join(","));
        s.push('\n');
    }
    s
}

/// CSV of the describing function.
pub fn df_csv(f: &FrequencyData) -> String {
    let bins = f.remnant_omega.len() == f.omega.len();
    let mut s = format!("{DF_HEADER}{}\n", if bins { ",remnant_omegas_rad_per_s" } else { "" });
    for k in 0..f.omega.len() {
        s.push_str(&format!(
            "{:e},{:e},{:e},{:e},{:e},{:e},{:e}",
            f.omega[k], f.gain[k], f.gain_sigma[k], f.phase_deg[k], f.phase_sigma[k], f.remnant[k], f.remnant_sigma[k]
        ));
        if bins {
            s.push(',');
            s.push_str(
                &f.remnant_omega[k]
                    .iter()
                    .map(|w| format!("{w:e}"))
                    .collect::<Vec<_>>()
                    .join(";"),
            );
        }
        s.push('\n');
    }
    s
}

/// The task file with the `[operator]` values replaced by `p` and a `[provenance]` table
/// naming where they came from (comments of the original are not kept).
pub fn updated_task_toml(
    original: &str,
    src: &str,
    p: &Params,
    provenance: &[(&str, String)],
) -> Result<String, FileError> {
    let mut v: toml::Table = toml::from_str(original).map_err(|e| err(src, "TOML", e.message().to_string()))?;
    let mut op = toml::Table::new();
    op.insert("tau_s".into(), toml::Value::Float(p.tau_s));
    let arr = |x: &[f64]| toml::Value::Array(x.iter().map(|v| toml::Value::Float(*v)).collect());
    op.insert("tau_n_s".into(), arr(&p.tau_n_s));
    op.insert("motor_noise_db".into(), arr(&p.motor_noise_db));
    let preset = v.contains_key("preset");
    if preset {
        op.insert("q".into(), arr(&p.q));
        op.insert("obs_noise_db".into(), arr(&p.obs_noise_db));
    } else if let Some(toml::Value::Array(obs)) = v.get_mut("observation") {
        for (i, o) in obs.iter_mut().enumerate() {
            if let toml::Value::Table(t) = o {
                t.insert("q".into(), toml::Value::Float(p.q[i]));
                t.insert("noise_db".into(), toml::Value::Float(p.obs_noise_db[i]));
            }
        }
    }
    v.insert("operator".into(), toml::Value::Table(op));
    let mut pv = toml::Table::new();
    for (k, val) in provenance {
        pv.insert((*k).into(), toml::Value::String(val.clone()));
    }
    v.insert("provenance".into(), toml::Value::Table(pv));
    toml::to_string(&v).map_err(|e| err(src, "TOML", e.to_string()))
}
