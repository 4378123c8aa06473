//! `acoss ocm identify` and `acoss ocm simulate`: the optimal-control model of the human
//! operator on the user's own tracking task (seed 001's method beyond its two pursuit
//! tasks).

use crate::catalog::figure_product;
use crate::cli::{OcmArgs, OcmCommand, OcmIdentifyArgs, OcmSimulateArgs};
use crate::cmd::run::outputs;
use crate::context::read_text;
use crate::error::{BadInput, bad_input};
use acoss_analyses::ocm::experiment;
use acoss_analyses::ocm::file::{self as of, TaskFile};
use acoss_analyses::ocm::model::{OcmError, solve};
use acoss_analyses::ocm::tasks::input_frequencies;
use acoss_analyses::studies::ocm::{UserData, identify_user};
use std::io::Write;
use std::path::Path;

/// Runs `acoss ocm …`.
pub fn run(a: OcmArgs, out: &mut dyn Write) -> anyhow::Result<()> {
    match a.command {
        OcmCommand::Identify(a) => identify(a, out),
        OcmCommand::Simulate(a) => simulate(a, out),
    }
}

fn load_task(path: &Path) -> anyhow::Result<(TaskFile, String, String)> {
    let shown = path.display().to_string();
    let text = read_text(path, "task file")?;
    let tf = of::parse_task(&text, &shown).map_err(|e| BadInput(e.to_string()))?;
    Ok((tf, text, shown))
}

/// A failure of the model on the user's task is the task's fault (exit 2), named with it.
fn task_err(src: &str) -> impl Fn(OcmError) -> anyhow::Error + '_ {
    move |e| anyhow::Error::new(BadInput(format!("{src}: {e}")))
}

fn identify(a: OcmIdentifyArgs, out: &mut dyn Write) -> anyhow::Result<()> {
    let super::verbs::Dest { dir, name, started } = super::verbs::dest(&a.out, "ocm-identify")?;
    if a.covariance.is_none() && a.describing_function.is_none() {
        return bad_input("acoss ocm identify: give --covariance, --describing-function or both");
    }
    let (tf, text, shown) = load_task(&a.task)?;
    let n = tf.task.n();
    let cov = match &a.covariance {
        Some(p) => {
            let cs = p.display().to_string();
            let ct = read_text(p, "covariance CSV")?;
            let sig = match &a.sigma {
                Some(sp) => Some((read_text(sp, "sigma CSV")?, sp.display().to_string())),
                None => None,
            };
            let (c, defaulted) = of::covariance_data(&ct, &cs, sig.as_ref().map(|(t, s)| (t.as_str(), s.as_str())), n)
                .map_err(|e| BadInput(e.to_string()))?;
            let label = match &a.sigma {
                Some(sp) => format!("{cs} (σ {})", sp.display()),
                None => cs,
            };
            Some((c, label, defaulted))
        }
        None => None,
    };
    let freq = match &a.describing_function {
        Some(p) => {
            let fs = p.display().to_string();
            let ft = read_text(p, "describing-function CSV")?;
            Some((of::parse_df_csv(&ft, &fs).map_err(|e| BadInput(e.to_string()))?, fs))
        }
        None => None,
    };
    let d = UserData {
        task: &tf,
        task_source: &shown,
        cov: cov.as_ref().map(|(c, l, _)| (c, l.clone())),
        sigma_defaulted: cov.as_ref().is_some_and(|c| c.2),
        freq: freq.as_ref().map(|(f, s)| (f, s.clone())),
    };
    let (st, est) = identify_user(&d).map_err(task_err(&shown))?;
    let prov = [
        (
            "written_by",
            format!("acoss {} ocm identify", env!("CARGO_PKG_VERSION")),
        ),
        ("task_file", shown.clone()),
        (
            "data",
            [
                d.cov.as_ref().map(|c| c.1.clone()),
                d.freq.as_ref().map(|f| f.1.clone()),
            ]
            .into_iter()
            .flatten()
            .collect::<Vec<_>>()
            .join(", "),
        ),
        ("fit", st.record["stop"].as_str().unwrap_or("").to_string()),
    ];
    let toml_text = of::updated_task_toml(&text, &shown, &est, &prov).map_err(|e| BadInput(e.to_string()))?;
    let mut files = outputs(&dir, &figure_product(&name, "", st)?, &started.read())?;
    files.add(dir.join(format!("{name}-task.toml")), toml_text.into_bytes());
    for p in files.commit().map_err(crate::error::output_error)? {
        writeln!(out, "{}", p.display())?;
    }
    Ok(())
}

fn simulate(a: OcmSimulateArgs, out: &mut dyn Write) -> anyhow::Result<()> {
    let (tf, _, shown) = load_task(&a.task)?;
    let sol = solve(&tf.task, &tf.start, &tf.conventions).map_err(task_err(&shown))?;
    let st = experiment::Settings {
        dt_s: a.dt,
        record_s: a.record_s,
        warmup_s: 20.0,
        runs: a.runs as usize,
        seed: a.seed,
    };
    let om = input_frequencies(a.record_s);
    let bar = indicatif::ProgressBar::new_spinner();
    bar.set_message(format!(
        "OCM experiment: {} runs of {} s at Δt = {} s (seed {})",
        a.runs, a.record_s, a.dt, a.seed
    ));
    bar.enable_steady_tick(std::time::Duration::from_millis(120));
    let ex = experiment::run(&tf.task, &sol, &st, &om).map_err(task_err(&shown));
    bar.finish_and_clear();
    let ex = ex?;
    let names = &tf.task.state_names;
    let mut files = acoss_viz::files::Outputs::new();
    files.add(
        a.out.join("covariance.csv"),
        of::matrix_csv(names, &ex.cov.mean).into_bytes(),
    );
    files.add(
        a.out.join("sigma.csv"),
        of::matrix_csv(names, &ex.cov.sigma).into_bytes(),
    );
    files.add(a.out.join("describing-function.csv"), of::df_csv(&ex.freq).into_bytes());
    let j = serde_json::json!({
        "generator": format!("acoss {} ocm simulate", env!("CARGO_PKG_VERSION")),
        "task_file": shown, "task": tf.task.name, "operator": tf.start,
        "conventions": tf.conventions.describe(), "settings": ex.settings,
        "tau_simulated_s": ex.tau_simulated_s, "sine_amplitudes": ex.amplitudes,
        "input_frequencies_rad_per_s": om,
        "sigma_is": "standard deviation of the mean over the runs",
    });
    files.add(a.out.join("experiment.json"), serde_json::to_vec_pretty(&j)?);
    for p in files.commit().map_err(crate::error::output_error)? {
        writeln!(out, "{}", p.display())?;
    }
    Ok(())
}
