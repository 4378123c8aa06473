//! Studies of seed 001 (the optimal-control model of the human operator): Tables 1–4 and
//! Figs. 5, 6 reproduced as far as the printed numbers allow, the identifiability the
//! paper does not examine, and the identification round trip on a seeded experiment.

use super::{FigureStudy, TableStudy, differs_md, opening};
use crate::fmt::short;
use crate::ocm::experiment::{self, Measured};
use crate::ocm::freq::describing_function;
use crate::ocm::gauss_newton::Fit;
use crate::ocm::ident::{CovarianceData, Match, MultiFit, ParamId, Problem, all_params, infer_gain};
use crate::ocm::model::{Conventions, OcmError, Params, RateWeight, solve, stationarity_identities};
use crate::ocm::tasks::{Plant, command_variances, input_frequencies, pursuit};
use crate::plot::{
    BarPanel, BarPlot, BarSeries, Curve, Dash, FigureData, Glyph, LinePanel, LinePlot, Part, PlaneCurve, PlanePanel,
    PlanePoint, PointSet, Quantity, Scale, SurfacePlot, SurfacePoint, Timeline, Tone,
};
use faer::Mat;
use serde::Deserialize;
use serde_json::{Value, json};

/// A printed parameter row of Tables 1/2.
#[derive(Debug, Clone, Deserialize)]
pub struct ParamRow {
    /// Parameter key.
    pub param: String,
    /// Label.
    pub label: String,
    /// Time-match value as printed.
    pub time: String,
    /// Its sensitivity.
    pub time_sens: String,
    /// Frequency-match value.
    pub freq: String,
    /// Its sensitivity.
    pub freq_sens: String,
    /// OCR note.
    #[serde(default)]
    pub note: String,
}

/// Table 1 or 2.
#[derive(Debug, Clone, Deserialize)]
pub struct ParamTable {
    /// Title.
    pub title: String,
    /// OCR lines.
    pub lines: String,
    /// Rows.
    pub rows: Vec<ParamRow>,
}

/// One printed covariance entry.
#[derive(Debug, Clone, Deserialize)]
pub struct CovEntry {
    /// (i, j), i ≤ j.
    pub ij: [usize; 2],
    /// Printed token(s).
    pub printed: String,
    /// Resolved value.
    pub value: f64,
    /// Whether the resolution is uncertain.
    #[serde(default)]
    pub uncertain: bool,
    /// Resolution note.
    #[serde(default)]
    pub note: String,
}

/// One printed matrix.
#[derive(Debug, Clone, Deserialize)]
pub struct CovMatrix {
    /// `simulation result`, `frequency domain match`, `time domain match`.
    pub name: String,
    /// Upper-triangle entries.
    pub entries: Vec<CovEntry>,
}

/// Table 3 or 4.
#[derive(Debug, Clone, Deserialize)]
pub struct CovTable {
    /// Title.
    pub title: String,
    /// OCR lines.
    pub lines: String,
    /// State names.
    pub states: Vec<String>,
    /// The three matrices.
    pub matrix: Vec<CovMatrix>,
}

/// The printed values of seed 001.
#[derive(Debug, Clone, Deserialize)]
pub struct OcmPrinted {
    /// Table 1 (K/s).
    pub table1: ParamTable,
    /// Table 2 (K/s²).
    pub table2: ParamTable,
    /// Table 3 (K/s).
    pub table3: CovTable,
    /// Table 4 (K/s²).
    pub table4: CovTable,
}

impl OcmPrinted {
    /// Parses `assets/printed/ocm.toml`.
    pub fn from_toml_str(s: &str) -> Result<Self, String> {
        toml::from_str(s).map_err(|e| e.to_string())
    }
    fn params(&self, plant: Plant) -> &ParamTable {
        match plant {
            Plant::Integrator => &self.table1,
            Plant::DoubleIntegrator => &self.table2,
        }
    }
    fn cov(&self, plant: Plant) -> &CovTable {
        match plant {
            Plant::Integrator => &self.table3,
            Plant::DoubleIntegrator => &self.table4,
        }
    }
}

fn num(s: &str) -> Option<f64> {
    let t: String = s.chars().filter(|c| !c.is_whitespace()).collect();
    t.parse::<f64>().ok()
}

/// Which match of Tables 1/2.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Which {
    /// Time-domain match.
    Time,
    /// Frequency-domain match.
    Frequency,
}

/// The printed parameters of one match as [`Params`]; a value not printed is taken from
/// the other match (said in the returned notes).
pub fn printed_params(pr: &OcmPrinted, plant: Plant, which: Which) -> (Params, Vec<String>) {
    let t = pr.params(plant);
    let mut notes = Vec::new();
    let get = |key: &str, notes: &mut Vec<String>| -> f64 {
        let r = t.rows.iter().find(|r| r.param == key).expect("printed table row");
        let (a, b) = match which {
            Which::Time => (&r.time, &r.freq),
            Which::Frequency => (&r.freq, &r.time),
        };
        match num(a) {
            Some(v) => v,
            None => {
                let v = num(b).unwrap_or(f64::NAN);
                notes.push(format!(
                    "{} of the {} match is not printed; the other match's {} is used",
                    r.label,
                    if which == Which::Time { "time" } else { "frequency" },
                    b
                ));
                v
            }
        }
    };
    let p = Params {
        tau_s: get("tau_s", &mut notes),
        tau_n_s: vec![get("tau_n_s", &mut notes)],
        q: vec![get("q_e", &mut notes), get("q_ed", &mut notes), 0.0, 0.0],
        obs_noise_db: vec![
            get("obs_e_db", &mut notes),
            get("obs_ed_db", &mut notes),
            get("obs_thc_db", &mut notes),
            get("obs_thcd_db", &mut notes),
        ],
        motor_noise_db: vec![get("motor_db", &mut notes)],
    };
    (p, notes)
}

fn printed_matrix(m: &CovMatrix, n: usize) -> Mat<f64> {
    let mut x = Mat::<f64>::zeros(n, n);
    for e in &m.entries {
        let [i, j] = e.ij;
        x[(i, j)] = e.value;
        x[(j, i)] = e.value;
    }
    x
}

/// The experiment acoss identifies from: 20 runs of 100 s, Δt = 0.5 ms, seed 1 (the paper
/// does not say how many runs it averaged). At Δt = 1 ms the zero-order holds of the
/// observation and the control add about a millisecond of loop latency, which biased the
/// K/s round trip by up to 4 Gauss–Newton σ. With 10 runs the σ of each statistic is itself
/// uncertain by about 24 %, which made single residuals of 3–6 σ; 20 runs halve that.
pub fn default_experiment() -> experiment::Settings {
    experiment::Settings {
        dt_s: 0.0005,
        record_s: 100.0,
        warmup_s: 20.0,
        runs: 20,
        seed: 1,
    }
}

/// The start of the round trips: every free parameter 25 % off the truth, alternately
/// above and below (the "started 20–30 % off").
pub fn offset_start(truth: &Params, free: &[ParamId]) -> Params {
    let mut start = truth.clone();
    for (k, id) in free.iter().enumerate() {
        id.set(&mut start, id.get(truth) * if k % 2 == 0 { 1.25 } else { 0.75 });
    }
    start
}

/// Plant gain used for the printed tables (inferred, see [`infer_k`]).
pub const K_PRINTED: f64 = 1.0;

/// K inferred from each printed matrix by the stationarity identities:
/// `(matrix name, K, rms identity residual at K, identities used)`.
pub fn infer_k(pr: &OcmPrinted, plant: Plant) -> Vec<(String, f64, f64, usize)> {
    let t = pr.cov(plant);
    let n = t.states.len();
    t.matrix
        .iter()
        .map(|m| {
            let x = printed_matrix(m, n);
            let (k, rms, used) = infer_gain(|k| pursuit(plant, k), &x);
            (m.name.clone(), k, rms, used)
        })
        .collect()
}

/// The free parameters of the searches: all but $q_\varepsilon$ (the cost depends on the
/// weights only relative to $g$, and $g$ is solved for τ_n, so one weight is fixed).
pub fn free_params(plant: Plant, p: &Params) -> Vec<ParamId> {
    let task = pursuit(plant, K_PRINTED);
    all_params(&task, p)
        .into_iter()
        .filter(|id| *id != ParamId::Q(0))
        .collect()
}

fn fmt_v(x: f64) -> String {
    if !x.is_finite() {
        return "—".into();
    }
    short(x, 3)
}

fn dev(a: f64, b: f64) -> String {
    if a.is_finite() && b.is_finite() {
        format!("{:+.3}", a - b)
    } else {
        "—".into()
    }
}

/// σ_ij = half a unit of the last printed digit (the print's resolution).
fn print_resolution(token: &str) -> f64 {
    let t: String = token
        .split(" (")
        .next()
        .unwrap_or(token)
        .chars()
        .filter(|c| !c.is_whitespace())
        .collect();
    let decimals = t
        .split('.')
        .nth(1)
        .map_or(0, |d| d.chars().filter(|c| c.is_ascii_digit()).count());
    let unit = 10f64.powi(-(decimals as i32));
    0.5 * unit.max(0.01)
}

/// Identification by $M_T$ from a covariance: the identifiable subset (greedy pivoting on
/// the Jacobian at `base`) is searched, the rest kept at `base`.
pub fn fit_covariance(
    plant: Plant,
    base: &Params,
    data: &CovarianceData,
) -> Result<(Fit, Vec<ParamId>, usize), OcmError> {
    let task = pursuit(plant, K_PRINTED);
    let conv = Conventions::default();
    let free = free_params(plant, base);
    let pr = Problem {
        task: &task,
        conv: &conv,
        base: base.clone(),
        free: free.clone(),
        cov: Some(data),
        freq: None,
        what: Match::Time,
    };
    let (_, rank) = pr.rank()?;
    let subset = pr.identifiable(rank)?;
    let sub = Problem {
        free: subset.clone(),
        ..pr
    };
    Ok((sub.fit()?, subset, rank))
}

/// Tables 1 / 2: printed parameters and sensitivities beside what acoss can compute from
/// the printed numbers.
pub fn table_params(pr: &OcmPrinted, plant: Plant) -> Result<TableStudy<Value>, OcmError> {
    let task = pursuit(plant, K_PRINTED);
    let conv = Conventions::default();
    let t = pr.params(plant);
    let (p_time, notes_t) = printed_params(pr, plant, Which::Time);
    let (p_freq, notes_f) = printed_params(pr, plant, Which::Frequency);
    let om = input_frequencies(100.0);
    // Sensitivities at the printed parameters, with the σ of the seeded experiment there.
    let sol_t = solve(&task, &p_time, &conv)?;
    let ex_t = experiment::run(&task, &sol_t, &default_experiment(), &om)?;
    let sol_f = solve(&task, &p_freq, &conv)?;
    let ex_f = experiment::run(&task, &sol_f, &default_experiment(), &om)?;
    let free = free_params(plant, &p_time);
    let sens = |base: &Params, ex: &Measured, what: Match| -> Result<Fit, OcmError> {
        // The data are the model's own statistics (the printed parameters are the optimum),
        // with the experiment's σ: the search stops at once and reports ΔM_i there.
        let sol = solve(&task, base, &conv)?;
        let n = task.n();
        let cov = CovarianceData {
            mean: (0..n).map(|i| (0..n).map(|j| sol.x[(i, j)]).collect()).collect(),
            sigma: ex.cov.sigma.clone(),
        };
        let df = describing_function(&task, &sol, &om);
        let mut fr = ex.freq.clone();
        fr.gain = df.iter().map(|d| d.gain()).collect();
        fr.phase_deg = df.iter().map(|d| d.phase_deg()).collect();
        fr.remnant = df.iter().map(|d| d.remnant).collect();
        Problem {
            task: &task,
            conv: &conv,
            base: base.clone(),
            free: free.clone(),
            cov: Some(&cov),
            freq: Some(&fr),
            what,
        }
        .fit()
    };
    let fit_t = sens(&p_time, &ex_t, Match::Time)?;
    let fit_f = sens(&p_freq, &ex_f, Match::Frequency)?;
    // Gauss–Newton on the printed simulation covariance, σ_ij of the seeded experiment.
    let ct = pr.cov(plant);
    let n = task.n();
    let sim = ct
        .matrix
        .iter()
        .find(|m| m.name == "simulation result")
        .expect("simulation matrix");
    let xs = printed_matrix(sim, n);
    let data = CovarianceData {
        mean: (0..n).map(|i| (0..n).map(|j| xs[(i, j)]).collect()).collect(),
        sigma: ex_t.cov.sigma.clone(),
    };
    let (fit_sim, subset, rank) = fit_covariance(plant, &p_time, &data)?;
    let est = |id: ParamId| -> f64 {
        subset
            .iter()
            .position(|s| *s == id)
            .map_or(f64::NAN, |k| fit_sim.params[k])
    };
    let key_id = |key: &str| -> Option<ParamId> {
        Some(match key {
            "tau_s" => ParamId::Tau,
            "q_e" => ParamId::Q(0),
            "q_ed" => ParamId::Q(1),
            "motor_db" => ParamId::MotorNoise(0),
            "obs_e_db" => ParamId::ObsNoise(0),
            "obs_ed_db" => ParamId::ObsNoise(1),
            "obs_thc_db" => ParamId::ObsNoise(2),
            "obs_thcd_db" => ParamId::ObsNoise(3),
            "tau_n_s" => ParamId::TauN(0),
            _ => return None,
        })
    };
    let header = [
        "parameter",
        "printed_time",
        "printed_time_sens",
        "printed_freq",
        "printed_freq_sens",
        "acoss_sens_M_T",
        "acoss_sens_M_F",
        "acoss_fit_printed_sim",
        "fit_minus_printed_time",
    ];
    let mut rows = Vec::new();
    let mut comparison = Vec::new();
    for r in &t.rows {
        let id = key_id(&r.param);
        let k = id.and_then(|id| free.iter().position(|f| *f == id));
        // Below 1e-9 of the largest: round-off in a null direction, shown as 0.
        let tiny = |v: &[f64], x: f64| {
            let m = v.iter().copied().fold(0.0, f64::max);
            if x.abs() < 1e-9 * m { 0.0 } else { x }
        };
        let st = k.map_or(f64::NAN, |k| tiny(&fit_t.sensitivity, fit_t.sensitivity[k]));
        let sf = k.map_or(f64::NAN, |k| tiny(&fit_f.sensitivity, fit_f.sensitivity[k]));
        let e = id.map_or(f64::NAN, est);
        let pt = num(&r.time);
        rows.push(vec![
            r.label.clone(),
            r.time.clone(),
            r.time_sens.clone(),
            r.freq.clone(),
            r.freq_sens.clone(),
            fmt_v(st),
            fmt_v(sf),
            if e.is_finite() { fmt_v(e) } else { "fixed".into() },
            dev(e, pt.unwrap_or(f64::NAN)),
        ]);
        comparison.push(json!({
            "parameter": r.param, "printed_time": r.time, "printed_freq": r.freq,
            "printed_time_sensitivity": r.time_sens, "printed_freq_sensitivity": r.freq_sens,
            "acoss_sensitivity_time": st, "acoss_sensitivity_freq": sf,
            "acoss_fit_to_printed_simulation": if e.is_finite() { json!(e) } else { Value::Null },
        }));
    }
    // τ_n as an output of the cost with g fixed.
    let g1 = solve(
        &task,
        &p_time,
        &Conventions {
            rate_weight: RateWeight::Given(vec![1.0]),
            ..Conventions::default()
        },
    )?;
    let sub_names: Vec<String> = subset.iter().map(|s| s.name(&task)).collect();
    let mut notes = String::new();
    notes.push_str(&format!(
        "Printed: seed 001 {} (OCR lines {}); every printed token is kept as printed. ",
        t.title, t.lines
    ));
    for s in notes_t.iter().chain(&notes_f) {
        notes.push_str(&format!("{s}. "));
    }
    notes.push_str(&format!(
        "\n\n- **Sensitivities** `acoss_sens_*`: the paper's ΔM_i = V^TQ^TWQV(Δp_i)² for a 10 % change of p_i with the other parameters re-optimised, at the printed parameters, with the σ_ij, σ_G, σ_ψ, σ_R of acoss's seeded experiment there ({} runs of {} s). The paper does not state Δp_i, N or its σ, so only the ranking is comparable, not the scale. Under M_T the Jacobian has rank {} of {} (the covariance identities leave only {} independent numbers), so most M_T sensitivities are zero: those parameters can be moved without changing the covariance at all. The paper's non-zero time-match sensitivities for all nine parameters are not possible in the default formulation.\n",
        default_experiment().runs,
        default_experiment().record_s,
        fit_t.rank,
        free.len(),
        fit_t.rank
    ));
    notes.push_str(&format!(
        "- **Fit to the printed simulation covariance** (`acoss_fit_printed_sim`): Gauss–Newton on M_T, σ_ij of acoss's experiment at the printed time-match parameters; the Jacobian there has rank {rank}, so the identifiable subset {} is searched (greedy column pivoting) and the rest kept at the printed time-match values. Stop: {}; M = {}.\n",
        sub_names.join(", "),
        fit_sim.stop,
        short(fit_sim.cost, 4)
    ));
    let (_, sim_rms, _) = infer_gain(|k| pursuit(plant, k), &xs);
    let sim_ids = stationarity_identities(&pursuit(plant, K_PRINTED), &xs);
    let sim_worst = sim_ids.iter().map(|r| r.2.abs()).fold(0.0, f64::max);
    if fit_sim.cost > 4.0 {
        notes.push_str(&format!(
            "- The fit does not reach the printed simulation matrix (M = {} >> 1): that matrix violates the stationarity identities every stationary covariance obeys (largest residual {} at K = {}, rms {} at its own best K), so no operator model can match it within the experiment's σ.{}\n",
            short(fit_sim.cost, 3),
            short(sim_worst, 3),
            K_PRINTED,
            short(sim_rms, 3),
            if fit_sim.at_bound.is_empty() {
                String::new()
            } else {
                format!(" On a bound of its domain: {}.", fit_sim.at_bound.join(", "))
            }
        ));
    }
    notes.push_str(&format!(
        "- **τ_n** is printed once and without a sensitivity, which suggests it was an output of the cost with g fixed rather than a searched parameter. acoss solves g for τ_n (default formulation): g = {} at the printed time-match weights; with g = 1 those weights would give τ_n = {} s. The paper's g is not stated.\n",
        short(fit_t_g(&task, &p_time, &conv)?, 4),
        short(g1.t_n[(0, 0)], 3)
    ));
    let record = json!({
        "plant": plant.label(),
        "plant_gain_k": K_PRINTED,
        "conventions": conv.describe(),
        "experiment": default_experiment(),
        "comparison": comparison,
        "fit_to_printed_simulation": {"subset": sub_names, "params": fit_sim.params, "cost": fit_sim.cost, "stop": fit_sim.stop, "rank": rank},
        "jacobian_rank_time": fit_t.rank, "jacobian_rank_freq": fit_f.rank,
        "tau_n_with_g_1_s": g1.t_n[(0, 0)],
        "headline": {"rows": rows.len(), "rank_M_T": fit_t.rank, "rank_M_F": fit_f.rank},
    });
    Ok(TableStudy {
        title: format!("{} — printed vs acoss", t.title),
        header: header.iter().map(|s| s.to_string()).collect(),
        rows,
        notes_md: notes,
        record,
    })
}

fn fit_t_g(task: &crate::ocm::model::Task, p: &Params, conv: &Conventions) -> Result<f64, OcmError> {
    Ok(solve(task, p, conv)?.g[0])
}

/// Tables 3 / 4: every printed covariance entry beside the model at the printed
/// parameters, and the parameters that would reproduce the printed time-match matrix.
pub fn table_cov(pr: &OcmPrinted, plant: Plant) -> Result<TableStudy<Value>, OcmError> {
    let task = pursuit(plant, K_PRINTED);
    let conv = Conventions::default();
    let t = pr.cov(plant);
    let n = task.n();
    let (p_time, _) = printed_params(pr, plant, Which::Time);
    let (p_freq, _) = printed_params(pr, plant, Which::Frequency);
    let x_time = solve(&task, &p_time, &conv)?.x;
    let x_freq = solve(&task, &p_freq, &conv)?.x;
    let get = |name: &str| t.matrix.iter().find(|m| m.name == name).expect("printed matrix");
    let (sim, fm, tm) = (
        get("simulation result"),
        get("frequency domain match"),
        get("time domain match"),
    );
    // Which parameters reproduce the printed time-match matrix (σ = print resolution).
    let xt = printed_matrix(tm, n);
    let mut sigma = vec![vec![0.0; n]; n];
    for e in &tm.entries {
        let [i, j] = e.ij;
        let s = print_resolution(&e.printed);
        sigma[i][j] = s;
        sigma[j][i] = s;
    }
    let data = CovarianceData {
        mean: (0..n).map(|i| (0..n).map(|j| xt[(i, j)]).collect()).collect(),
        sigma,
    };
    let (fit, subset, rank) = fit_covariance(plant, &p_time, &data)?;
    let mut p_fit = p_time.clone();
    for (id, v) in subset.iter().zip(&fit.params) {
        id.set(&mut p_fit, *v);
    }
    let x_fit = solve(&task, &p_fit, &conv)?.x;
    let header = [
        "entry",
        "printed_simulation",
        "printed_freq_match",
        "acoss_at_printed_freq_params",
        "dev_freq",
        "printed_time_match",
        "acoss_at_printed_time_params",
        "dev_time",
        "acoss_fit_to_printed_time_match",
        "ocr",
    ];
    let names: Vec<String> = task
        .state_names
        .iter()
        .map(|s| s.split(" (").next().unwrap_or(s).to_string())
        .collect();
    let mut rows = Vec::new();
    let mut comparison = Vec::new();
    let mut max_dev: f64 = 0.0;
    for (k, e) in tm.entries.iter().enumerate() {
        let [i, j] = e.ij;
        let ps = sim.entries.get(k).map_or(f64::NAN, |x| x.value);
        let pf = fm.entries.get(k).map_or(f64::NAN, |x| x.value);
        let mut ocr: Vec<String> = Vec::new();
        for (m, en) in [(sim, sim.entries.get(k)), (fm, fm.entries.get(k)), (tm, Some(e))] {
            if let Some(en) = en
                && !en.note.is_empty()
            {
                ocr.push(format!(
                    "{}: printed `{}` → {}{} ({})",
                    m.name,
                    en.printed,
                    en.value,
                    if en.uncertain { "?" } else { "" },
                    en.note
                ));
            }
        }
        max_dev = max_dev
            .max((x_freq[(i, j)] - pf).abs())
            .max((x_time[(i, j)] - e.value).abs());
        rows.push(vec![
            format!("E{{{} {}}}", names[i], names[j]),
            fmt_v(ps),
            fmt_v(pf),
            fmt_v(x_freq[(i, j)]),
            dev(x_freq[(i, j)], pf),
            fmt_v(e.value),
            fmt_v(x_time[(i, j)]),
            dev(x_time[(i, j)], e.value),
            fmt_v(x_fit[(i, j)]),
            ocr.join("; "),
        ]);
        comparison.push(json!({
            "i": i, "j": j, "printed_simulation": ps, "printed_freq_match": pf, "printed_time_match": e.value,
            "acoss_at_printed_freq_params": x_freq[(i, j)], "acoss_at_printed_time_params": x_time[(i, j)],
            "acoss_fit": x_fit[(i, j)],
        }));
    }
    let ks = infer_k(pr, plant);
    let mut notes = format!(
        "Printed: seed 001 {} (OCR lines {}), states in the paper's order. acoss: the default formulation ({}) with K = {} at the printed Table {} parameters.\n\n",
        t.title,
        t.lines,
        conv.describe(),
        K_PRINTED,
        if plant == Plant::Integrator { 1 } else { 2 }
    );
    notes.push_str("- **K inferred** from each printed matrix by the stationarity identities (least squares; rms residual of all identities at that K):");
    for (name, k, rms, used) in &ks {
        notes.push_str(&format!(
            " {name}: K = {} (rms {}, {used} identities);",
            short(*k, 3),
            short(*rms, 2)
        ));
    }
    notes.push_str(" K = 1 is used: the two matched matrices give it to about 3 %.\n");
    let (cv, cdv) = command_variances(3.0, 2.25, 13.5);
    notes.push_str(&format!(
        "- The command filter gives Var θ_c = {} and Var dθ_c/dt = {} in closed form, the printed 1.0 and 2.25 (the paper's consistency check).\n",
        cv, cdv
    ));
    notes.push_str(&format!(
        "- **Not reproduced from the printed parameters**: the largest deviation is {} (δ_p variance and the θ correlations). The default formulation at the printed parameters tracks less well (larger E{{ε²}}) and with a smaller control variance than the printed matrices. Conventions were not tuned to close the gap. Instead, the column `acoss_fit_to_printed_time_match` shows the parameters that do reproduce the printed time-match matrix (Gauss–Newton on M_T, σ_ij half a unit of the last printed digit, identifiable subset of rank {rank}): ",
        short(max_dev, 3)
    ));
    for (id, v) in subset.iter().zip(&fit.params) {
        notes.push_str(&format!(
            "{} = {} (printed {}); ",
            id.name(&task),
            short(*v, 4),
            short(id.get(&p_time), 3)
        ));
    }
    notes.push_str(&format!("M = {} ({}).", short(fit.cost, 3), fit.stop));
    if !fit.at_bound.is_empty() {
        notes.push_str(&format!(" On a bound of its domain: {}.", fit.at_bound.join(", ")));
    }
    let mut implied = Vec::new();
    for (id, v) in subset.iter().zip(&fit.params) {
        if matches!(id, ParamId::Tau | ParamId::TauN(_)) {
            implied.push(format!(
                "{} of {} s instead of the printed {} s",
                id.name(&task),
                short(*v, 3),
                short(id.get(&p_time), 3)
            ));
        }
    }
    if !implied.is_empty() {
        notes.push_str(&format!(
            " In the default formulation the printed matrix needs {}: the printed parameters and the printed matrices are not consistent with each other under it, so the paper's unstated choices (the noise and cost conventions, the fixed g, K) must differ from the default ones.",
            implied.join(" and ")
        ));
    }
    notes.push('\n');
    // The options, evaluated (not tuned) at the printed time-match parameters.
    let u = task.u0();
    let mut alts = Vec::new();
    for (label, c) in [
        ("default", Conventions::default()),
        (
            "no π in the noise ratios",
            Conventions {
                pi_factor: false,
                ..Conventions::default()
            },
        ),
        (
            "motor noise relative to E{δ_p²}",
            Conventions {
                motor_reference: crate::ocm::model::MotorReference::Control,
                ..Conventions::default()
            },
        ),
        (
            "g = 1 given (τ_n from the cost)",
            Conventions {
                rate_weight: RateWeight::Given(vec![1.0]),
                ..Conventions::default()
            },
        ),
        (
            "first-order Padé delay",
            Conventions {
                delay: crate::ocm::model::DelayModel::Pade1,
                ..Conventions::default()
            },
        ),
    ] {
        if let Ok(so) = solve(&task, &p_time, &c) {
            let e2 = so.x[(0, 0)] - 2.0 * so.x[(0, 2)] + so.x[(2, 2)];
            alts.push(json!({"conventions": label, "var_delta_p": so.x[(u, u)], "e_theta_c_theta": so.x[(0, 2)], "var_error": e2}));
            notes.push_str(&format!(
                "- Option *{label}* at the printed time-match parameters: Var δ_p = {}, E{{θ_c θ}} = {}, E{{ε²}} = {} (printed time match: {}, {}, {}).\n",
                short(so.x[(u, u)], 3),
                short(so.x[(0, 2)], 3),
                short(e2, 3),
                short(xt[(u, u)], 3),
                short(xt[(0, 2)], 3),
                short(xt[(0, 0)] - 2.0 * xt[(0, 2)] + xt[(2, 2)], 3)
            ));
        }
    }
    let idr: Vec<Value> = stationarity_identities(&task, &xt)
        .iter()
        .map(|(i, j, r)| json!({"i": i, "j": j, "residual": r}))
        .collect();
    let record = json!({
        "plant": plant.label(),
        "plant_gain_k": K_PRINTED,
        "conventions": conv.describe(),
        "k_inferred": ks.iter().map(|(n, k, r, u)| json!({"matrix": n, "k": k, "rms_residual": r, "identities": u})).collect::<Vec<_>>(),
        "identities_printed_time_match": idr,
        "conventions_at_printed_time_params": alts,
        "comparison": comparison,
        "fit_to_printed_time_match": {"params": subset.iter().zip(&fit.params).map(|(id, v)| json!({"name": id.name(&task), "value": v})).collect::<Vec<_>>(), "cost": fit.cost, "stop": fit.stop, "rank": rank},
        "headline": {"entries": rows.len(), "max_abs_deviation_at_printed_params": max_dev},
    });
    Ok(TableStudy {
        title: format!("{} — printed vs acoss", t.title),
        header: header.iter().map(|s| s.to_string()).collect(),
        rows,
        notes_md: notes,
        record,
    })
}

fn db(x: f64) -> f64 {
    10.0 * x.log10()
}

/// Figs. 5 / 6: effective describing function (gain, phase) and remnant spectrum, model
/// curves at the printed time- and frequency-match parameters, measured points (±1σ)
/// from acoss's seeded experiment at the frequency-match parameters.
pub fn figure_df(pr: &OcmPrinted, plant: Plant, reproduces: &str) -> Result<FigureStudy<Value>, OcmError> {
    let task = pursuit(plant, K_PRINTED);
    let conv = Conventions::default();
    let (p_time, _) = printed_params(pr, plant, Which::Time);
    let (p_freq, _) = printed_params(pr, plant, Which::Frequency);
    let grid = crate::freq::log_grid(0.2, 20.0, 241);
    let sol_t = solve(&task, &p_time, &conv)?;
    let sol_f = solve(&task, &p_freq, &conv)?;
    let dt = describing_function(&task, &sol_t, &grid);
    let df = describing_function(&task, &sol_f, &grid);
    let om = input_frequencies(100.0);
    let ex = experiment::run(&task, &sol_f, &default_experiment(), &om)?;
    let lx = |w: f64| w.log10();
    let curve =
        |name: &str, csv: &str, tone: Tone, dash: Dash, pts: Vec<(f64, f64)>, what: &str, unit: &str| PlaneCurve {
            name: name.into(),
            csv: csv.into(),
            tone,
            dash,
            hover: pts
                .iter()
                .map(|(x, y)| {
                    format!(
                        "ω = {} rad/s: {what} = {} {unit}",
                        short(10f64.powf(*x), 4),
                        short(*y, 4)
                    )
                })
                .collect(),
            points: pts,
        };
    let measured = |vals: &[(f64, f64)], what: &str, unit: &str| -> (PointSet, PlaneCurve) {
        let mut bars = Vec::new();
        let mut pts = Vec::new();
        for (k, (y, s)) in vals.iter().enumerate() {
            let x = lx(om[k]);
            bars.push((x, y - s));
            bars.push((x, y + s));
            bars.push((f64::NAN, f64::NAN));
            pts.push(PlanePoint {
                x,
                y: *y,
                hover: format!(
                    "ω = {} rad/s: measured {what} = {} ± {} {unit} (±1σ of the mean of {} runs)",
                    short(om[k], 4),
                    short(*y, 4),
                    short(*s, 2),
                    ex.settings.runs
                ),
            });
        }
        (
            PointSet {
                name: "measured (acoss experiment)".into(),
                csv: "measured".into(),
                glyph: Glyph::Dot,
                tone: Tone::Ink,
                points: pts,
            },
            PlaneCurve {
                name: "±1σ".into(),
                csv: "measured_1sigma".into(),
                tone: Tone::Muted,
                dash: Dash::Solid,
                points: bars,
                hover: Vec::new(),
            },
        )
    };
    let gain_m: Vec<(f64, f64)> = (0..om.len())
        .map(|k| {
            let g = ex.freq.gain[k];
            (
                20.0 * g.log10(),
                20.0 / std::f64::consts::LN_10 * ex.freq.gain_sigma[k] / g,
            )
        })
        .collect();
    let phase_m: Vec<(f64, f64)> = (0..om.len())
        .map(|k| (ex.freq.phase_deg[k], ex.freq.phase_sigma[k]))
        .collect();
    let rem_m: Vec<(f64, f64)> = (0..om.len())
        .map(|k| {
            let r = ex.freq.remnant[k];
            (db(r), 10.0 / std::f64::consts::LN_10 * ex.freq.remnant_sigma[k] / r)
        })
        .collect();
    let panel = |name: &str,
                 title: &str,
                 yq: Quantity,
                 ft: Vec<(f64, f64)>,
                 ff: Vec<(f64, f64)>,
                 m: &[(f64, f64)],
                 what: &str,
                 unit: &str| {
        let (set, bars) = measured(m, what, unit);
        let ys: Vec<f64> = ft
            .iter()
            .chain(&ff)
            .map(|p| p.1)
            .chain(m.iter().flat_map(|(y, s)| [y - s, y + s]))
            .collect();
        let lo = ys.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = ys.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let pad = 0.08 * (hi - lo).max(1e-6);
        PlanePanel {
            name: name.into(),
            title: title.into(),
            x: Quantity::new("log₁₀ ω", "ω in rad/s", "log10_omega"),
            y: yq,
            equal_aspect: false,
            window_hint: Some(((lx(0.2), lx(20.0)), (lo - pad, hi + pad))),
            curves: vec![
                curve(
                    "time-match model",
                    "model_time",
                    Tone::Series(0),
                    Dash::Solid,
                    ft,
                    what,
                    unit,
                ),
                curve(
                    "frequency-match model",
                    "model_freq",
                    Tone::Series(1),
                    Dash::Dashed,
                    ff,
                    what,
                    unit,
                ),
                bars,
            ],
            sets: vec![set],
            marks: Vec::new(),
            animation: None,
        }
    };
    let pts = |d: &[crate::ocm::freq::DfPoint], f: &dyn Fn(&crate::ocm::freq::DfPoint) -> f64| -> Vec<(f64, f64)> {
        d.iter().map(|p| (lx(p.omega), f(p))).collect()
    };
    // Unwrap the model phase continuously so the curve does not jump at ±180°.
    let unwrap = |v: Vec<(f64, f64)>| -> Vec<(f64, f64)> {
        let mut out: Vec<(f64, f64)> = Vec::with_capacity(v.len());
        for (x, y) in v {
            let mut y = y;
            if let Some((_, prev)) = out.last() {
                while y - prev > 180.0 {
                    y -= 360.0;
                }
                while y - prev < -180.0 {
                    y += 360.0;
                }
            }
            out.push((x, y));
        }
        out
    };
    let phase_m_u: Vec<(f64, f64)> = phase_m
        .iter()
        .enumerate()
        .map(|(k, (y, s))| {
            let model = sol_phase_at(&df, &grid, om[k]);
            let mut y = *y;
            while y - model > 180.0 {
                y -= 360.0;
            }
            while y - model < -180.0 {
                y += 360.0;
            }
            (y, *s)
        })
        .collect();
    let parts = vec![
        Part::Plane(panel(
            "gain",
            "|Y_p,eff| = |T_uc/T_εc|",
            Quantity::new("|Y_p,eff|", "dB (in/deg)", "gain_db"),
            pts(&dt, &|p| p.gain_db()),
            pts(&df, &|p| p.gain_db()),
            &gain_m,
            "|Y_p,eff|",
            "dB",
        )),
        Part::Plane(panel(
            "phase",
            "arg Y_p,eff",
            Quantity::new("arg Y_p,eff", "deg", "phase_deg"),
            unwrap(pts(&dt, &|p| p.phase_deg())),
            unwrap(pts(&df, &|p| p.phase_deg())),
            &phase_m_u,
            "arg Y_p,eff",
            "deg",
        )),
        Part::Plane(panel(
            "remnant",
            "remnant spectrum Φ_rr of δ_p (two-sided)",
            Quantity::new("Φ_rr", "dB (in²·s/rad)", "remnant_db"),
            pts(&dt, &|p| db(p.remnant)),
            pts(&df, &|p| db(p.remnant)),
            &rem_m,
            "Φ_rr",
            "dB",
        )),
    ];
    let fig_no = if plant == Plant::Integrator { 5 } else { 6 };
    let about = format!(
        "{}\n\nCurves: the default OCM ({}) at the printed Table {} parameters, time match (solid) and frequency match (dashed), K = {}. Points: acoss's seeded experiment with the frequency-match operator ({} runs of {} s, sum of ten sines at the input frequencies {}… rad/s), Y_p,eff = Φ_cδ/Φ_cε from the cross-spectra summed over runs, the remnant from the periodogram at the four nearest bins without input; bars ±1σ of the mean. The paper's measured points are not printed (only the caption survived), so the figure reproduces the kind, not the data.\n{}",
        opening(
            reproduces,
            &format!(
                ": the describing function and remnant of the pursuit task with {} plant.",
                plant.label()
            ),
            "Describing function and remnant."
        ),
        conv.describe(),
        if plant == Plant::Integrator { 1 } else { 2 },
        K_PRINTED,
        ex.settings.runs,
        ex.settings.record_s,
        om.iter().take(3).map(|w| short(*w, 3)).collect::<Vec<_>>().join(", "),
        differs_md(
            reproduces,
            &format!(
                "the measured data of Fig. {fig_no} are not printed; acoss's points come from its own seeded simulation of the model. The OCR caption of Fig. 6 says k/s; the text (Figs. 5 and 6 for the two plants) makes it K/s²."
            )
        )
    );
    let record = json!({
        "plant": plant.label(), "conventions": conv.describe(), "plant_gain_k": K_PRINTED,
        "experiment": ex.settings, "input_frequencies_rad_per_s": om,
        "measured": {"gain": ex.freq.gain, "gain_sigma": ex.freq.gain_sigma, "phase_deg": ex.freq.phase_deg, "phase_sigma_deg": ex.freq.phase_sigma, "remnant": ex.freq.remnant, "remnant_sigma": ex.freq.remnant_sigma},
        "headline": {"max_gain_db_time_match": dt.iter().map(|p| p.gain_db()).fold(f64::NEG_INFINITY, f64::max)},
    });
    Ok(FigureStudy {
        caption: format!(
            "Human describing function and remnant, pursuit task with {} plant",
            plant.label()
        ),
        about_md: about,
        record,
        figure: FigureData { parts },
    })
}

fn sol_phase_at(d: &[crate::ocm::freq::DfPoint], grid: &[f64], w: f64) -> f64 {
    let k = grid.iter().position(|g| *g >= w).unwrap_or(grid.len() - 1);
    let mut prev = d[0].phase_deg();
    for p in d.iter().take(k + 1) {
        let mut y = p.phase_deg();
        while y - prev > 180.0 {
            y -= 360.0;
        }
        while y - prev < -180.0 {
            y += 360.0;
        }
        prev = y;
    }
    prev
}

/// χ² quantile by the Wilson–Hilferty approximation (within 1 % for k ≥ 3 at the tails used here).
pub fn chi2_quantile(k: usize, z: f64) -> f64 {
    let k = k as f64;
    let a = 2.0 / (9.0 * k);
    k * (1.0 - a + z * a.sqrt()).powi(3)
}

/// Extra random starts of every OCM search (besides the given start).
pub const EXTRA_STARTS: usize = 8;

/// Markdown lines for the distinct minima of a multi-start search, and whether another
/// minimum lies inside the best one's 95 % likelihood-ratio region (Δχ² < χ²_k(0.95)).
pub fn minima_md(task: &crate::ocm::model::Task, free: &[ParamId], mf: &MultiFit) -> (String, bool) {
    let best = mf.minima[0].chi2;
    let limit = chi2_quantile(free.len(), 1.645);
    let mut s = format!(
        "{} starts found {} distinct minima (χ² = N·M; the 95 % joint region of {} parameters is Δχ² < {}):\n",
        mf.starts,
        mf.minima.len(),
        free.len(),
        short(limit, 3)
    );
    let mut ambiguous = false;
    for (i, m) in mf.minima.iter().enumerate() {
        let d = m.chi2 - best;
        if i > 0 && d < limit {
            ambiguous = true;
        }
        s.push_str(&format!(
            "- χ² = {} (Δ {}): {}{}\n",
            short(m.chi2, 4),
            short(d, 3),
            free.iter()
                .zip(&m.params)
                .map(|(id, v)| format!("{} = {}", id.name(task), short(*v, 4)))
                .collect::<Vec<_>>()
                .join(", "),
            if m.at_bound.is_empty() {
                String::new()
            } else {
                format!(" — on a bound: {}", m.at_bound.join(", "))
            }
        ));
    }
    if ambiguous {
        s.push_str("\nAnother minimum lies inside the best one's 95 % region: the data do not single out one operator, and the Gauss–Newton σ (a local curvature) understates the uncertainty along the valley between them.\n");
    }
    (s, ambiguous)
}

/// The round trip that shows the method works: a seeded experiment with known
/// parameters (the printed frequency-match operator), identified by M_T + M_F from a
/// start 25 % off and [`EXTRA_STARTS`] random starts; convergence per iteration of the
/// best, every distinct minimum, and the likelihood-ratio position of the truth.
pub fn identify_roundtrip(pr: &OcmPrinted, plant: Plant) -> Result<FigureStudy<Value>, OcmError> {
    let task = pursuit(plant, K_PRINTED);
    let conv = Conventions::default();
    let (truth, _) = printed_params(pr, plant, Which::Frequency);
    let sol = solve(&task, &truth, &conv)?;
    let om = input_frequencies(100.0);
    let ex = experiment::run(&task, &sol, &default_experiment(), &om)?;
    let free = free_params(plant, &truth);
    let start = offset_start(&truth, &free);
    let problem = Problem {
        task: &task,
        conv: &conv,
        base: start,
        free: free.clone(),
        cov: Some(&ex.cov),
        freq: Some(&ex.freq),
        what: Match::Both,
    };
    let mf = problem.fit_multistart(EXTRA_STARTS, default_experiment().seed)?;
    let fit = &mf.best;
    let chi2_truth: f64 = problem.residuals(&problem.values(&truth))?.iter().map(|e| e * e).sum();
    let chi2_best = fit.cost * fit.n_residuals as f64;
    let lr = chi2_truth - chi2_best;
    let limit = chi2_quantile(free.len(), 1.645);
    let figure = fit_figure(&task, &free, fit, Some(&truth));
    let std = fit.std.clone().unwrap_or_else(|| vec![f64::NAN; free.len()]);
    let table: Vec<Value> = free
        .iter()
        .enumerate()
        .map(|(k, id)| json!({"name": id.name(&task), "unit": id.unit(), "truth": id.get(&truth), "estimate": fit.params[k], "std": std[k], "z": (fit.params[k] - id.get(&truth)) / std[k], "sensitivity": fit.sensitivity[k]}))
        .collect();
    let max_z = table
        .iter()
        .filter_map(|t| t["z"].as_f64())
        .map(f64::abs)
        .fold(0.0, f64::max);
    let (minima, ambiguous) = minima_md(&task, &free, &mf);
    let about = format!(
        "Identification round trip for the pursuit task with {} plant: acoss's seeded experiment with the printed frequency-match operator ({} runs of {} s; covariance from random-command runs, describing function and remnant from sum-of-sines runs) is identified by Gauss–Newton on M_T + M_F, all parameters but q_ε free (q_ε fixes the scale of the cost), from a start 25 % off and {} random starts. The best minimum: {}; χ² = {} for {} residuals, largest |estimate − truth| = {} Gauss–Newton σ. The truth has χ² = {}: Δχ² = {} against the 95 % joint limit {} ({}).\n\n{}\nThe cost and every parameter per iteration of the best search are on the `iteration` timeline.",
        plant.label(),
        ex.settings.runs,
        ex.settings.record_s,
        EXTRA_STARTS,
        fit.stop,
        short(chi2_best, 4),
        fit.n_residuals,
        short(max_z, 3),
        short(chi2_truth, 4),
        short(lr, 3),
        short(limit, 3),
        if lr < limit { "inside the region" } else { "outside" },
        minima
    );
    let record = json!({
        "plant": plant.label(), "conventions": conv.describe(), "experiment": ex.settings,
        "tau_simulated_s": ex.tau_simulated_s,
        "parameters": table, "stop": fit.stop, "converged": fit.converged, "rank": fit.rank,
        "singular_values": fit.singular_values, "iterations": fit.iterations.len() - 1,
        "minima": mf.minima, "starts": mf.starts, "ambiguous": ambiguous,
        "chi2_best": chi2_best, "chi2_truth": chi2_truth, "chi2_limit_95": limit,
        "headline": {"max_abs_z": max_z, "chi2_truth_minus_best": lr, "chi2_limit_95": limit, "minima": mf.minima.len(), "rank": fit.rank},
    });
    Ok(FigureStudy {
        caption: format!("Gauss–Newton identification round trip, {} plant", plant.label()),
        about_md: about,
        record,
        figure,
    })
}

/// Per seed of the Monte Carlo: best estimate, its Gauss–Newton σ, Δχ² of the truth,
/// whether another minimum is inside the 95 % region, number of minima.
type SeedResult = (Vec<f64>, Vec<f64>, f64, bool, usize);

/// One seed of [`identify_monte_carlo`].
fn monte_carlo_seed(
    task: &crate::ocm::model::Task,
    conv: &Conventions,
    sol: &crate::ocm::model::Solution,
    truth: &Params,
    free: &[ParamId],
    om: &[f64],
    seed: u64,
) -> Result<SeedResult, OcmError> {
    let free = free.to_vec();
    let ex = experiment::run(
        task,
        sol,
        &experiment::Settings {
            seed,
            ..default_experiment()
        },
        om,
    )?;
    let problem = Problem {
        task,
        conv,
        base: truth.clone(),
        free: free.clone(),
        cov: Some(&ex.cov),
        freq: Some(&ex.freq),
        what: Match::Both,
    };
    let mf = problem.fit_multistart(EXTRA_STARTS, seed)?;
    let chi2_truth: f64 = problem.residuals(&problem.values(truth))?.iter().map(|e| e * e).sum();
    let lr = chi2_truth - mf.minima[0].chi2;
    let (_, ambiguous) = minima_md(task, &free, &mf);
    let std = mf.best.std.clone().unwrap_or_else(|| vec![f64::NAN; free.len()]);
    Ok((mf.best.params.clone(), std, lr, ambiguous, mf.minima.len()))
}

/// Monte Carlo of the identification: `seeds` experiments of the same design (seeds
/// 1..=seeds), each identified with multi-start; the empirical mean and standard deviation
/// of every parameter beside the truth and the median Gauss–Newton σ.
pub fn identify_monte_carlo(pr: &OcmPrinted, plant: Plant, seeds: usize) -> Result<FigureStudy<Value>, OcmError> {
    use rayon::prelude::*;
    let task = pursuit(plant, K_PRINTED);
    let conv = Conventions::default();
    let (truth, _) = printed_params(pr, plant, Which::Frequency);
    let sol = solve(&task, &truth, &conv)?;
    let om = input_frequencies(100.0);
    let free = free_params(plant, &truth);
    let per_seed: Vec<Result<SeedResult, OcmError>> = (1..=seeds as u64)
        .into_par_iter()
        .map(|seed| {
            // One seed's experiment and identification, once per process (the acceptance
            // test's six seeds are the first six of the catalogue item's twelve).
            let key = format!(
                "ocm monte carlo seed {seed} {truth:?} {task:?} {conv:?} {:?} {EXTRA_STARTS}",
                default_experiment()
            );
            crate::memo::once(key, || monte_carlo_seed(&task, &conv, &sol, &truth, &free, &om, seed))
        })
        .collect();
    let mut est = Vec::new();
    for r in per_seed {
        est.push(r?);
    }
    let n = est.len() as f64;
    let k = free.len();
    let mean: Vec<f64> = (0..k).map(|j| est.iter().map(|e| e.0[j]).sum::<f64>() / n).collect();
    let sd: Vec<f64> = (0..k)
        .map(|j| (est.iter().map(|e| (e.0[j] - mean[j]).powi(2)).sum::<f64>() / (n - 1.0)).sqrt())
        .collect();
    let med_gn: Vec<f64> = (0..k)
        .map(|j| {
            let mut v: Vec<f64> = est.iter().map(|e| e.1[j]).filter(|x| x.is_finite()).collect();
            v.sort_by(f64::total_cmp);
            if v.is_empty() { f64::NAN } else { v[v.len() / 2] }
        })
        .collect();
    let limit = chi2_quantile(k, 1.645);
    let inside = est.iter().filter(|e| e.2 < limit).count();
    let ambiguous = est.iter().filter(|e| e.3).count();
    let names: Vec<String> = free.iter().map(|id| id.name(&task)).collect();
    let ratio: Vec<f64> = (0..k).map(|j| sd[j] / med_gn[j]).collect();
    let bias_se: Vec<f64> = (0..k)
        .map(|j| (mean[j] - free[j].get(&truth)) / (sd[j] / n.sqrt()))
        .collect();
    let bars = BarPlot {
        category: Quantity::new("parameter", "", "parameter"),
        categories: names.clone(),
        panels: vec![
            BarPanel {
                name: "spread".into(),
                title: "empirical standard deviation over the seeds ÷ median Gauss–Newton σ".into(),
                value: Quantity::new("sd / σ_GN", "", "sd_over_gn"),
                scale: Scale::Log10,
                series: vec![BarSeries {
                    name: "sd / σ_GN".into(),
                    csv: "sd_over_gn".into(),
                    tone: Tone::Series(0),
                    values: ratio.clone(),
                }],
                guides: vec![crate::plot::Guide {
                    at: 1.0,
                    label: "Gauss–Newton prediction".into(),
                }],
            },
            BarPanel {
                name: "bias".into(),
                title: "mean − truth in Monte-Carlo standard errors".into(),
                value: Quantity::new("(mean − truth)/(sd/√N)", "", "bias_se"),
                scale: Scale::Linear,
                series: vec![BarSeries {
                    name: "bias".into(),
                    csv: "bias_se".into(),
                    tone: Tone::Series(1),
                    values: bias_se.clone(),
                }],
                guides: Vec::new(),
            },
        ],
    };
    let table: Vec<Value> = (0..k)
        .map(|j| json!({"name": names[j], "unit": free[j].unit(), "truth": free[j].get(&truth), "mean": mean[j], "sd": sd[j], "median_gn_sigma": med_gn[j], "sd_over_gn": ratio[j], "bias_in_se": bias_se[j]}))
        .collect();
    let mut lines = String::new();
    for j in 0..k {
        lines.push_str(&format!(
            "- {}: truth {}, mean {} (bias {} standard errors), sd {} vs Gauss–Newton σ {} (ratio {})\n",
            names[j],
            short(free[j].get(&truth), 4),
            short(mean[j], 4),
            short(bias_se[j], 2),
            short(sd[j], 3),
            short(med_gn[j], 3),
            short(ratio[j], 3)
        ));
    }
    let about = format!(
        "Monte Carlo of the OCM identification, pursuit task with {} plant: {} seeded experiments of the same design ({} runs of {} s each), each identified by M_T + M_F from the truth and {} random starts (the best minimum kept). The truth lies inside the best fit's 95 % likelihood-ratio region in {} of {} experiments; another minimum lies inside that region in {} of {}.\n\n{}\nA ratio sd/σ_GN well above 1 marks parameters whose Gauss–Newton σ — a local curvature — understates the spread: the valley of near-equal cost that joins a fast operator (small τ_n, q_dε/dt, quiet motor) to a slow one (large τ_n, q_dε/dt, noisy motor).",
        plant.label(),
        seeds,
        default_experiment().runs,
        default_experiment().record_s,
        EXTRA_STARTS,
        inside,
        seeds,
        ambiguous,
        seeds,
        lines
    );
    let record = json!({
        "plant": plant.label(), "conventions": conv.describe(), "experiment": default_experiment(), "seeds": seeds,
        "parameters": table, "truth_inside_95": inside, "ambiguous": ambiguous,
        "estimates": est.iter().map(|e| json!({"params": e.0, "gn_sigma": e.1, "chi2_truth_minus_best": e.2, "ambiguous": e.3, "minima": e.4})).collect::<Vec<_>>(),
        "headline": {"truth_inside_95": inside, "seeds": seeds, "max_sd_over_gn": ratio.iter().copied().fold(0.0, f64::max)},
    });
    Ok(FigureStudy {
        caption: format!(
            "Monte Carlo of the Gauss–Newton identification, {} plant",
            plant.label()
        ),
        about_md: about,
        record,
        figure: FigureData {
            parts: vec![Part::Bars(bars)],
        },
    })
}

/// The view of a Gauss–Newton search: the cost and every parameter per iteration (on the
/// `iteration` timeline), the sensitivities, and the errors in σ (with a truth) or the
/// relative σ (without).
pub fn fit_figure(task: &crate::ocm::model::Task, free: &[ParamId], fit: &Fit, truth: Option<&Params>) -> FigureData {
    let its: Vec<f64> = fit.iterations.iter().map(|i| i.iteration as f64).collect();
    let mut cost = LinePanel::new("cost", "matching cost M per iteration", Quantity::new("M", "", "cost"));
    cost.y_scale = Scale::Log10;
    cost.curves.push(Curve::series(
        0,
        "M",
        "cost",
        fit.iterations.iter().map(|i| i.cost).collect(),
    ));
    let mut rel = LinePanel::new(
        "params",
        if truth.is_some() {
            "parameters relative to the truth (p / p_true)"
        } else {
            "parameters relative to the start (p / p_start)"
        },
        Quantity::new(if truth.is_some() { "p / p_true" } else { "p / p_start" }, "", "rel"),
    );
    for (k, id) in free.iter().enumerate() {
        let tv = match truth {
            Some(t) => id.get(t),
            None => fit.iterations[0].params[k],
        };
        rel.curves.push(Curve::series(
            k,
            id.name(task),
            format!("p{k}"),
            fit.iterations.iter().map(|i| i.params[k] / tv).collect(),
        ));
    }
    let lines = LinePlot {
        x: Quantity::new("iteration", "", "iteration"),
        x_scale: Scale::Linear,
        x_range_hint: None,
        xs: its,
        panels: vec![cost, rel],
        timeline: Timeline::Sequence("iteration".into()),
    };
    let std = fit.std.clone().unwrap_or_else(|| vec![f64::NAN; free.len()]);
    let mut panels = vec![BarPanel {
        name: "sensitivity".into(),
        title: "sensitivity ΔM_i for a 10 % change (others re-optimised)".into(),
        value: Quantity::new("ΔM_i", "", "sensitivity"),
        scale: Scale::Log10,
        series: vec![BarSeries {
            name: "ΔM_i".into(),
            csv: "sensitivity".into(),
            tone: Tone::Series(0),
            values: fit.sensitivity.clone(),
        }],
        guides: Vec::new(),
    }];
    if let Some(truth) = truth {
        panels.push(BarPanel {
            name: "error".into(),
            title: "estimate − truth in units of the Gauss–Newton σ".into(),
            value: Quantity::new("(p_est − p)/σ", "", "z"),
            scale: Scale::Linear,
            series: vec![BarSeries {
                name: "z".into(),
                csv: "z".into(),
                tone: Tone::Series(1),
                values: free
                    .iter()
                    .enumerate()
                    .map(|(k, id)| (fit.params[k] - id.get(truth)) / std[k])
                    .collect(),
            }],
            guides: Vec::new(),
        });
    } else {
        panels.push(BarPanel {
            name: "relative_sigma".into(),
            title: "Gauss–Newton standard deviation relative to the estimate".into(),
            value: Quantity::new("σ / |p_est|", "", "rel_sigma"),
            scale: Scale::Log10,
            series: vec![BarSeries {
                name: "σ/|p_est|".into(),
                csv: "rel_sigma".into(),
                tone: Tone::Series(1),
                values: (0..free.len()).map(|k| std[k] / fit.params[k].abs()).collect(),
            }],
            guides: Vec::new(),
        });
    }
    let bars = BarPlot {
        category: Quantity::new("parameter", "", "parameter"),
        categories: free.iter().map(|id| id.name(task)).collect(),
        panels,
    };
    FigureData {
        parts: vec![Part::Lines(lines), Part::Bars(bars)],
    }
}

/// Which parameters the covariance, the describing function and both identify, per plant.
pub fn identifiability(pr: &OcmPrinted) -> Result<TableStudy<Value>, OcmError> {
    let conv = Conventions::default();
    let mut rows = Vec::new();
    let mut rec = Vec::new();
    for plant in [Plant::Integrator, Plant::DoubleIntegrator] {
        let task = pursuit(plant, K_PRINTED);
        let (p, _) = printed_params(pr, plant, Which::Frequency);
        let om = input_frequencies(100.0);
        let (cov, fr) = crate::ocm::ident::exact_statistics(&task, &p, &conv, &om, (0.05, 0.05, 5.0, 0.1))?;
        let all = all_params(&task, &p);
        for what in [Match::Time, Match::Frequency, Match::Both] {
            for (label, free) in [
                ("all 9 (q_ε free)", all.clone()),
                ("8 (q_ε fixed)", free_params(plant, &p)),
            ] {
                let pb = Problem {
                    task: &task,
                    conv: &conv,
                    base: p.clone(),
                    free: free.clone(),
                    cov: Some(&cov),
                    freq: Some(&fr),
                    what,
                };
                let (sv, rank) = pb.rank()?;
                let subset = pb.identifiable(rank)?;
                let smax = sv.first().copied().unwrap_or(0.0);
                rows.push(vec![
                    plant.label().to_string(),
                    what.label().to_string(),
                    label.to_string(),
                    format!("{rank} of {}", free.len()),
                    sv.iter().map(|s| short(s / smax, 2)).collect::<Vec<_>>().join(" "),
                    subset.iter().map(|s| s.name(&task)).collect::<Vec<_>>().join(", "),
                ]);
                rec.push(json!({"plant": plant.label(), "data": what.label(), "free": label, "rank": rank, "n": free.len(), "singular_values": sv, "subset": subset.iter().map(|s| s.name(&task)).collect::<Vec<_>>()}));
            }
        }
    }
    let notes = "The rank of the scaled Gauss–Newton Jacobian (σ > 1e-7 σ_max) at the printed frequency-match parameters, with noise-free model statistics (σ_ij = 5 % of √(X_ii X_jj), σ_G = 5 % of G, σ_ψ = 5°, σ_R = 10 % of R). \
Why: a stationary covariance obeys d/dt E{χ_i χ_j} = 0 for every pair of states with known dynamics (command and plant), so for K/s only 4 of the 10 entries are independent of the command statistics and of each other (E{θ δ_p} = 0, E{dθ_c/dt θ} = −K E{θ_c δ_p}, −2.25 E{θ_c θ} − 3 E{dθ_c/dt θ} + K E{dθ_c/dt δ_p} = 0), for K/s² 5 of 15. \
The cost depends on q_ε, q_dε/dt only relative to g, and g is solved for τ_n, so with both weights free one direction is exactly null (rank 8 of 9 even with all data). \
The paper's time-domain match (Tables 1, 2: nine parameters from one covariance matrix) is therefore not identifiable in this formulation; its frequency-domain match is, once one weight is fixed.\n".to_string();
    Ok(TableStudy {
        title: "OCM identifiability — rank of the Gauss–Newton Jacobian per data set".into(),
        header: [
            "plant",
            "data",
            "free parameters",
            "rank",
            "singular values / σ_max",
            "identifiable subset (greedy pivoting)",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect(),
        rows,
        notes_md: notes,
        record: json!({"ranks": rec, "conventions": conv.describe(), "headline": {"cases": rec.len()}}),
    })
}

/// What `acoss ocm identify` was given.
#[derive(Debug, Clone)]
pub struct UserData<'a> {
    /// The parsed task file.
    pub task: &'a crate::ocm::file::TaskFile,
    /// Task file name.
    pub task_source: &'a str,
    /// Covariance (and its σ) with the file names.
    pub cov: Option<(&'a CovarianceData, String)>,
    /// Whether σ_ij was defaulted (no σ file).
    pub sigma_defaulted: bool,
    /// Describing function and remnant with the file name.
    pub freq: Option<(&'a crate::ocm::ident::FrequencyData, String)>,
}

/// Identification of the user's task from the user's statistics: Gauss–Newton on M_T,
/// M_F or both (whichever data are given) over the task file's free parameters, with the
/// Jacobian's rank stated. Returns the figure study and the identified parameters.
pub fn identify_user(d: &UserData<'_>) -> Result<(FigureStudy<Value>, Params), OcmError> {
    let tf = d.task;
    let what = match (&d.cov, &d.freq) {
        (Some(_), Some(_)) => Match::Both,
        (Some(_), None) => Match::Time,
        (None, Some(_)) => Match::Frequency,
        (None, None) => {
            return Err(OcmError::Domain {
                field: "data".into(),
                value: "none".into(),
                why: "give --covariance, --describing-function or both".into(),
            });
        }
    };
    let problem = Problem {
        task: &tf.task,
        conv: &tf.conventions,
        base: tf.start.clone(),
        free: tf.free.clone(),
        cov: d.cov.as_ref().map(|c| c.0),
        freq: d.freq.as_ref().map(|f| f.0),
        what,
    };
    let mf = problem.fit_multistart(EXTRA_STARTS, 1)?;
    let (minima, ambiguous) = minima_md(&tf.task, &tf.free, &mf);
    let fit = &mf.best;
    let est = problem.params(&fit.params);
    let figure = fit_figure(&tf.task, &tf.free, fit, None);
    let std = fit.std.clone().unwrap_or_else(|| vec![f64::NAN; tf.free.len()]);
    let table: Vec<Value> = tf
        .free
        .iter()
        .enumerate()
        .map(|(k, id)| {
            json!({"name": id.name(&tf.task), "key": crate::ocm::file::param_key(*id), "unit": id.unit(),
                   "start": id.get(&tf.start), "estimate": fit.params[k],
                   "std": if std[k].is_finite() { json!(std[k]) } else { Value::Null },
                   "sensitivity": fit.sensitivity[k]})
        })
        .collect();
    let mut lines = String::new();
    for (k, id) in tf.free.iter().enumerate() {
        lines.push_str(&format!(
            "- {} = {}{} {} (start {})\n",
            id.name(&tf.task),
            short(fit.params[k], 5),
            if std[k].is_finite() {
                format!(" ± {}", short(std[k], 2))
            } else {
                String::new()
            },
            id.unit(),
            short(id.get(&tf.start), 4)
        ));
    }
    let sources: Vec<String> = d
        .cov
        .iter()
        .map(|c| c.1.clone())
        .chain(d.freq.iter().map(|f| f.1.clone()))
        .collect();
    let about = format!(
        "Identification of the operator parameters of **{}** (task file `{}`, {}) from {} by Gauss–Newton on {} ({} residuals), from the task file's start and {} seeded random starts. Best minimum: Jacobian rank {} of {}{}. Stop: {}. M = {}.{}\n\n{}\n{}",
        tf.task.name,
        d.task_source,
        tf.conventions.describe(),
        sources.join(" and "),
        what.label(),
        fit.n_residuals,
        EXTRA_STARTS,
        fit.rank,
        tf.free.len(),
        if fit.rank < tf.free.len() {
            " — not every listed parameter is identifiable from these data; the estimates of the unidentifiable directions are the start's minimum-norm continuation, and no σ is given"
        } else {
            ""
        },
        fit.stop,
        short(fit.cost, 4),
        if d.sigma_defaulted {
            " No σ file was given: σ_ij = 5 % of √(X_ii X_jj) is assumed, so the ± values scale with that assumption."
        } else {
            ""
        },
        lines,
        minima
    );
    let record = json!({
        "minima": mf.minima, "starts": mf.starts, "ambiguous": ambiguous,
        "task": tf.task.name, "task_file": d.task_source, "data": sources, "match": what.label(),
        "conventions": tf.conventions.describe(), "sigma_defaulted": d.sigma_defaulted,
        "parameters": table, "stop": fit.stop, "converged": fit.converged, "rank": fit.rank,
        "singular_values": fit.singular_values, "cost": fit.cost, "covariance": fit.covariance,
        "iterations": fit.iterations,
        "headline": {"cost": fit.cost, "rank": fit.rank, "free": tf.free.len(), "converged": fit.converged},
    });
    Ok((
        FigureStudy {
            caption: format!("OCM identification of {}", tf.task.name),
            about_md: about,
            record,
            figure,
        },
        est,
    ))
}

/// Tables 3 / 4 as heat maps: the printed time-match matrix, the model at the printed
/// time-match parameters, their difference and the printed simulation matrix, every cell
/// labelled with its value (hover: the entry's name and value).
pub fn figure_covariance(pr: &OcmPrinted, plant: Plant, reproduces: &str) -> Result<FigureStudy<Value>, OcmError> {
    let task = pursuit(plant, K_PRINTED);
    let conv = Conventions::default();
    let t = pr.cov(plant);
    let n = task.n();
    let (p_time, _) = printed_params(pr, plant, Which::Time);
    let x_model = solve(&task, &p_time, &conv)?.x;
    let get = |name: &str| printed_matrix(t.matrix.iter().find(|m| m.name == name).expect("printed matrix"), n);
    let x_time = get("time domain match");
    let x_sim = get("simulation result");
    let names: Vec<String> = task
        .state_names
        .iter()
        .map(|s| s.split(" (").next().unwrap_or(s).to_string())
        .collect();
    // Round-off (|x| < 1e-12 of the largest variance) shown as the exact 0 it is.
    let scale = (0..n).map(|i| x_model[(i, i)].abs()).fold(1.0, f64::max);
    let clean = |m: Mat<f64>| {
        Mat::from_fn(n, n, |i, j| {
            if m[(i, j)].abs() < 1e-12 * scale {
                0.0
            } else {
                m[(i, j)]
            }
        })
    };
    let x_model = clean(x_model);
    let order = names
        .iter()
        .enumerate()
        .map(|(i, s)| format!("{} {s}", i + 1))
        .collect::<Vec<_>>()
        .join(", ");
    let idx: Vec<f64> = (1..=n).map(|i| i as f64).collect();
    let map = |name: &str, title: &str, m: &Mat<f64>, what: &str| SurfacePlot {
        name: name.into(),
        title: title.into(),
        x: Quantity::new(format!("column ({order})"), "", "column"),
        x_scale: Scale::Linear,
        y: Quantity::new("row", "", "row"),
        xs: idx.clone(),
        ys: idx.clone(),
        value: Quantity::new(what, "state units", name),
        values: (0..n).map(|j| (0..n).map(|i| m[(i, j)]).collect()).collect(),
        shown: None,
        points: (0..n)
            .flat_map(|i| (0..n).map(move |j| (i, j)))
            .map(|(i, j)| SurfacePoint {
                x: (j + 1) as f64,
                y: (i + 1) as f64,
                label: short(m[(i, j)], 2),
                hover: format!("{what}: E{{{} {}}} = {}", names[i], names[j], short(m[(i, j)], 4)),
                tone: Tone::Ink,
            })
            .collect(),
        heat_only: true,
    };
    let diff = clean(&x_model - &x_time);
    let parts = vec![
        Part::Surface(map(
            "printed_time",
            "printed time-domain match",
            &x_time,
            "printed time match",
        )),
        Part::Surface(map(
            "model",
            "acoss at the printed time-match parameters",
            &x_model,
            "acoss",
        )),
        Part::Surface(map(
            "difference",
            "acoss − printed time match",
            &diff,
            "acoss − printed",
        )),
        Part::Surface(map(
            "printed_simulation",
            "printed simulation result",
            &x_sim,
            "printed simulation",
        )),
    ];
    let table_no = if plant == Plant::Integrator { 3 } else { 4 };
    let max_dev = (0..n)
        .flat_map(|i| (0..n).map(move |j| (i, j)))
        .map(|(i, j)| diff[(i, j)].abs())
        .fold(0.0, f64::max);
    let about = format!(
        "{}\n\nHeat maps of the augmented covariance E{{χχ^T}} in the paper's state order ({order}); every cell carries its value. acoss: the default OCM ({}) at the printed Table {} time-match parameters with K = {}; the largest |acoss − printed| is {}. The entries, their OCR resolutions and the fit that does reproduce the printed matrix are in `ocm-table-{table_no}`.\n{}",
        opening(
            reproduces,
            &format!(" as heat maps: the augmented covariance, {} plant.", plant.label()),
            "Augmented covariance."
        ),
        conv.describe(),
        if plant == Plant::Integrator { 1 } else { 2 },
        K_PRINTED,
        short(max_dev, 3),
        differs_md(
            reproduces,
            "the default formulation at the printed parameters does not reproduce the printed matrices (see the table's notes)."
        )
    );
    let mat_json = |m: &Mat<f64>| -> Vec<Vec<f64>> { (0..n).map(|i| (0..n).map(|j| m[(i, j)]).collect()).collect() };
    let record = json!({
        "plant": plant.label(), "conventions": conv.describe(), "plant_gain_k": K_PRINTED, "states": task.state_names,
        "printed_time_match": mat_json(&x_time), "acoss_at_printed_time_params": mat_json(&x_model),
        "printed_simulation": mat_json(&x_sim),
        "headline": {"max_abs_deviation": max_dev},
    });
    Ok(FigureStudy {
        caption: format!("Augmented covariance, printed vs acoss, {} plant", plant.label()),
        about_md: about,
        record,
        figure: FigureData { parts },
    })
}
