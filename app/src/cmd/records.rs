//! `acoss simulate` and `acoss identify`: the identification experiment and the
//! maximum-likelihood identification from a record (issue 14).

use crate::catalog::figure_product;
use crate::cli::{FilterArg, FreeArg, IdentifyArgs, MethodArg, SimulateArgs};
use crate::cmd::run::outputs;
use crate::context::{OutputArg, TestSignalArg, load_spec};
use crate::error::{BadInput, bad_input};
use acoss_analyses::fmt::short;
use acoss_analyses::ident::exact::FreeKind;
use acoss_analyses::mle::MleError;
use acoss_analyses::mle::criterion::Filter;
use acoss_analyses::mle::experiment::{Design, Experiment, simulate as run_experiment};
use acoss_analyses::mle::procedure::{ADD_TOGETHER_FACTOR, IdentifyOptions, Method, identify as run_identify};
use acoss_analyses::model::{ModalModel, OutputKind};
use acoss_analyses::records::{Channel, Record, comment_values, parse_csv, to_csv};
use acoss_analyses::section3::{Intensities, TestSignal};
use acoss_analyses::studies::records::{identification_study, record_header, simulation_study};
use std::io::Write;

fn kind(o: OutputArg) -> OutputKind {
    match o {
        OutputArg::Position => OutputKind::Position,
        OutputArg::Rate => OutputKind::Rate,
        OutputArg::Acceleration => OutputKind::Acceleration,
    }
}

/// A failure caused by the user's model or record: exit 2 naming it.
fn user_err(src: &str) -> impl Fn(MleError) -> anyhow::Error + '_ {
    move |e| match e {
        MleError::InvalidOption { field, value, reason } => {
            anyhow::Error::new(BadInput(crate::error::option_message(field, &value, &reason)))
        }
        other => anyhow::Error::new(BadInput(format!("{src}: {other}"))),
    }
}

/// Runs `acoss simulate`.
pub fn simulate(a: SimulateArgs, out: &mut dyn Write) -> anyhow::Result<()> {
    let d = super::verbs::dest(&a.out, "simulate")?;
    let lm = load_spec(&a.model)?;
    let ts = match a.test_signal {
        TestSignalArg::Ts1 => TestSignal::Ts1,
        TestSignalArg::Ts2 => TestSignal::Ts2,
    };
    let output = kind(a.output);
    let int = Intensities::table_3_2();
    let u0 = a.u0.unwrap_or(int.u(ts));
    let w0 = a.w0.unwrap_or_else(|| a.actuator_error.unwrap_or(0.1).powi(2) * u0);
    let design = Design {
        test_signal: ts,
        output,
        sample_time_s: 1.0 / a.sample_rate_hz,
        duration_s: a.duration,
        u0,
        w0,
        r0: a.r0.unwrap_or(int.r(output)),
        quantization: a.quantization,
        seed: a.seed,
    };
    let bar = indicatif::ProgressBar::new_spinner();
    bar.set_message(format!(
        "simulating {} s of {} at {} Hz",
        short(a.duration, 6),
        lm.source,
        short(a.sample_rate_hz, 6)
    ));
    bar.enable_steady_tick(std::time::Duration::from_millis(120));
    let exp = run_experiment(&lm.model, &design).map_err(user_err(&lm.source));
    bar.finish_and_clear();
    let exp = exp?;
    let hdr = record_header(&lm.model, output);
    let comments = format!(
        "# acoss-record/1 written by acoss {} simulate\n# truth = {}\n# test_signal = {}\n# output = {}\n# sample_rate_hz = {}\n# duration_s = {}\n# u0 = {:e}\n# w0 = {:e}\n# r0 = {:e}\n# quantization = {:e}\n# seed = {}\n# The structure is at rest at t = 0; u is the commanded test signal, w (actuator error) and v (sensor noise) are not in the record.\n",
        env!("CARGO_PKG_VERSION"),
        lm.source,
        ts.as_str(),
        output.as_str(),
        a.sample_rate_hz,
        a.duration,
        u0,
        w0,
        design.r0,
        a.quantization,
        a.seed
    );
    let rec = to_record(&exp, &hdr, &lm.source);
    let csv = comments + &to_csv(&rec);
    let uff = record_uff(&exp, &hdr, &lm.source);
    let st = simulation_study(&lm.model, &lm.source, &design, &exp);
    let mut files = outputs(&d.dir, &figure_product(&d.name, "", st)?, &d.started.read())?;
    files.add(d.dir.join("record.csv"), csv.into_bytes());
    files.add(d.dir.join("record.uff"), uff.into_bytes());
    for p in files.commit().map_err(crate::error::output_error)? {
        writeln!(out, "{}", p.display())?;
    }
    Ok(())
}

fn to_record(exp: &Experiment, hdr: &[(String, String)], source: &str) -> Record {
    let (ni, no) = (exp.n_in, exp.n_out);
    let n = exp.n_samples();
    let mut data = Vec::with_capacity(n * (ni + no));
    for k in 0..n {
        data.extend_from_slice(&exp.u[k * ni..(k + 1) * ni]);
        data.extend_from_slice(&exp.y[k * no..(k + 1) * no]);
    }
    Record {
        source: source.to_string(),
        dt_s: exp.sample_time_s,
        t0_s: 0.0,
        channels: hdr[1..]
            .iter()
            .map(|(name, unit)| Channel {
                name: name.clone(),
                unit: unit.clone(),
            })
            .collect(),
        data,
    }
}

/// One universal dataset 58 (time response, real) per channel: inputs at "node" 1..n_in,
/// outputs at n_in+1.., all with reference 1 (one record).
fn record_uff(exp: &Experiment, hdr: &[(String, String)], source: &str) -> String {
    let (ni, no) = (exp.n_in, exp.n_out);
    let n = exp.n_samples();
    let mut text = String::new();
    for (c, (name, unit)) in hdr[1..].iter().enumerate() {
        let data: Vec<f64> = if c < ni {
            (0..n).map(|k| exp.u[k * ni + c]).collect()
        } else {
            (0..n).map(|k| exp.y[k * no + c - ni]).collect()
        };
        // ID line 1 is the channel name (what readers, ours included, name the channel by).
        let id2 = format!("{} ({unit}) of {source}", if c < ni { "input" } else { "output" });
        text.push_str(&acoss_analyses::formats::uff::write_58_real(
            [name, &id2, "written by acoss simulate", "NONE", "NONE"],
            1,
            (c as i64 + 1, 1),
            (1, 1),
            0.0,
            exp.sample_time_s,
            &data,
            [("Time", "s"), (name.as_str(), unit.as_str())],
        ));
    }
    text
}

/// Runs `acoss identify`.
pub fn identify(a: IdentifyArgs, out: &mut dyn Write) -> anyhow::Result<()> {
    let d = super::verbs::dest(&a.out, "identify")?;
    let shown = a.record.display().to_string();
    let bytes = super::files::read_bytes(&a.record, "record")?;
    // A universal file (datasets 58, one reference) or a CSV record with the design comments.
    let (rec, text) = if super::files::kind_of(&a.record, &bytes) == Some(super::files::FileKind::Uff) {
        let u = acoss_analyses::formats::uff::read(&bytes, &shown).map_err(|e| BadInput(e.to_string()))?;
        let mut recs = acoss_analyses::formats::import::uff_records(&u, &shown).map_err(|e| BadInput(e.to_string()))?;
        if recs.len() != 1 {
            return bad_input(format!(
                "{shown}: {} records (references) of time responses: identify takes one record, inputs and outputs together",
                recs.len()
            ));
        }
        (recs.remove(0), String::new())
    } else {
        let text = String::from_utf8(bytes)
            .map_err(|_| BadInput(format!("{shown}: not a text (CSV) record or a universal file")))?;
        (
            parse_csv(&text, &shown, None).map_err(|e| BadInput(e.to_string()))?,
            text,
        )
    };
    let notes = comment_values(&text);
    let note = |k: &str| notes.iter().find(|(a, _)| a == k).map(|(_, v)| v.clone());
    let lm = load_spec(&a.model)?;
    let truth = match &a.truth {
        Some(t) => Some(load_spec(t)?),
        None => None,
    };
    // The sensors: the record's `# output` comment, else the model's.
    let output = match note("output") {
        Some(v) => v
            .parse::<OutputKind>()
            .map_err(|e| BadInput(format!("{shown}: comment `# output = {v}`: {e}")))?,
        None => lm.model.outputs.first().map_or(OutputKind::Position, |o| o.kind),
    };
    let start = lm.model.with_output_kind(output);
    let exp = experiment_of(&rec, &start, &shown, output)?;
    let number = |k: &str| -> anyhow::Result<Option<f64>> {
        match note(k) {
            Some(v) => v
                .parse::<f64>()
                .ok()
                .filter(|x| x.is_finite() && *x >= 0.0)
                .map(Some)
                .ok_or_else(|| BadInput(format!("{shown}: comment `# {k} = {v}`: not a finite number ≥ 0")).into()),
            None => Ok(None),
        }
    };
    let r0 = a.r0.or(number("r0")?.filter(|r| *r > 0.0));
    let filter = match a.filter {
        FilterArg::None => Filter::None,
        FilterArg::Kalman | FilterArg::KalmanFromRest => {
            let w0 = match a.w0.or(number("w0")?) {
                Some(w) => w,
                None => {
                    return bad_input(format!(
                        "option --w0: the Kalman filter needs the process-noise intensity the filter assumes ({shown} has no `# w0` comment)"
                    ));
                }
            };
            if r0.is_none() {
                return bad_input(format!(
                    "option --r0: the Kalman filter needs the measurement-noise intensity ({shown} has no `# r0` comment > 0)"
                ));
            }
            Filter::Kalman {
                w0,
                from_rest: a.filter == FilterArg::KalmanFromRest,
            }
        }
    };
    if let Some(ids) = &a.modes {
        for id in ids {
            if start.mode(*id).is_none() {
                return bad_input(format!("option --modes: {}: the model has no mode {id}", lm.source));
            }
        }
    }
    if a.add_together.is_some() && !matches!(a.method, MethodArg::AddOneMode) {
        return bad_input("option --add-together: applies to `--method add-one-mode` only".to_string());
    }
    let opts = IdentifyOptions {
        filter,
        method: match a.method {
            MethodArg::All => Method::All,
            MethodArg::OneMode => Method::OneMode,
            MethodArg::AddOneMode => Method::AddOneMode,
        },
        free: a.free.as_ref().map(|v| {
            v.iter()
                .map(|f| match f {
                    FreeArg::W2 => FreeKind::Omega2,
                    FreeArg::TwoZetaOmega => FreeKind::TwoZetaOmega,
                    FreeArg::Influence => FreeKind::Influence,
                })
                .collect()
        }),
        modes: a.modes.clone(),
        r0,
        scan: a.scan,
        add_together: a.add_together.unwrap_or(ADD_TOGETHER_FACTOR),
        ..IdentifyOptions::output_error()
    };
    let bar = indicatif::ProgressBar::new_spinner();
    bar.set_message(format!(
        "identifying {} modes of {} from {shown}",
        opts.modes.as_ref().map_or(start.n_modes(), |m| m.len()),
        lm.source
    ));
    bar.enable_steady_tick(std::time::Duration::from_millis(120));
    let id = run_identify(&exp, &start, &opts).map_err(user_err(&lm.source));
    bar.finish_and_clear();
    let id = id?;
    let settings = serde_json::json!({
        "filter": match filter { Filter::None => "no filter (output error)".to_string(), Filter::Kalman { w0, from_rest: false } => format!("steady-state Kalman filter, W = {w0:e}"), Filter::Kalman { w0, from_rest: true } => format!("Kalman filter from rest (time-varying until steady), W = {w0:e}") },
        "method": opts.method, "free": a.free.as_ref().map(|v| v.iter().map(|f| format!("{f:?}")).collect::<Vec<_>>()),
        "modes": opts.modes, "r0": r0, "output": output.as_str(), "start_model": lm.source,
        "truth": truth.as_ref().map(|t| t.source.clone()), "minimize": opts.minimize, "scan": opts.scan,
        "add_together": (opts.method == Method::AddOneMode).then_some(opts.add_together),
    });
    let truth_model = truth.as_ref().map(|t| t.model.with_output_kind(output));
    // The model as given (its output units at their own level) for the figure.
    let st = identification_study(&id, &lm.model, truth_model.as_ref(), &exp, &shown, settings);
    let mut model = id.model.clone();
    // The sensors the record measured, their units at that level.
    for (o, orig) in model.outputs.iter_mut().zip(&lm.model.outputs) {
        o.unit = acoss_analyses::studies::records::unit_at(&orig.unit, orig.kind, output);
    }
    model.name = format!("{}-identified", start.name);
    model.title = format!("{} identified from {shown}", start.title);
    model.provenance.notes.push(format!(
        "identified by acoss {} identify from the record {shown} ({} samples at {} Hz), start model {}; I = {}; the parameter standard deviations are in identify.json",
        env!("CARGO_PKG_VERSION"),
        exp.n_samples(),
        short(1.0 / exp.sample_time_s, 6),
        lm.source,
        short(id.value, 8)
    ));
    let toml_text = model.to_toml_string();
    let mut files = outputs(&d.dir, &figure_product(&d.name, "", st)?, &d.started.read())?;
    files.add(d.dir.join("identified.toml"), toml_text.into_bytes());
    for p in files.commit().map_err(crate::error::output_error)? {
        writeln!(out, "{}", p.display())?;
    }
    Ok(())
}

/// The record's columns named as the model's inputs and outputs.
fn experiment_of(rec: &Record, model: &ModalModel, shown: &str, output: OutputKind) -> anyhow::Result<Experiment> {
    let find = |name: &str, what: &str, k: usize| -> anyhow::Result<usize> {
        rec.channels.iter().position(|c| c.name == name).ok_or_else(|| {
            BadInput(format!(
                "{shown}: no column `{name}` (the model's {what} {}); the record has {}",
                k + 1,
                rec.channels
                    .iter()
                    .map(|c| format!("`{}`", c.name))
                    .collect::<Vec<_>>()
                    .join(", ")
            ))
            .into()
        })
    };
    let ins: Vec<usize> = model
        .inputs
        .iter()
        .enumerate()
        .map(|(k, c)| find(&c.name, "input", k))
        .collect::<anyhow::Result<_>>()?;
    let outs: Vec<usize> = model
        .outputs
        .iter()
        .enumerate()
        .map(|(k, c)| find(&c.name, "output", k))
        .collect::<anyhow::Result<_>>()?;
    let n = rec.n_samples();
    if n < 10 {
        return bad_input(format!("{shown}: {n} samples: an identification needs at least 10"));
    }
    let p = rec.channels.len();
    Ok(Experiment {
        sample_time_s: rec.dt_s,
        n_in: ins.len(),
        n_out: outs.len(),
        u: (0..n)
            .flat_map(|k| ins.iter().map(move |&j| rec.data[k * p + j]))
            .collect(),
        y: (0..n)
            .flat_map(|k| outs.iter().map(move |&j| rec.data[k * p + j]))
            .collect(),
        output,
    })
}
