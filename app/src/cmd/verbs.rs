//! The analysis verbs on the user's own files: `acoss sigma`, `bode`, `pzmap`, `nyquist`,
//! `lqg`, `identifiability`, `likelihood`, `era`, `modes`. Each parses its arguments once
//! into validated settings, runs the same study as the catalogue's presets of its kind
//! and writes `<name>.rrd`, `.png`, `.csv`, `.json` (default name: the verb).

use crate::catalog::control::{ctrl, lqg_settings};
use crate::catalog::likelihood::LikelihoodPreset;
use crate::catalog::{Item, Preset, Product, figure_product};
use crate::cli::{
    BodeArgs, EraArgs, GridArgs, IdentMethodArg, IdentifiabilityArgs, LikelihoodArgs, LqgArgs, LqgViewArg, ModesArgs,
    NyquistArgs, PzmapArgs, SigmaArgs, VerbOut,
};
use crate::cmd::run::outputs;
use crate::context::{AnalysisOptions, Ctx, LoadedModel, load_spec};
use crate::error::{BadInput, bad_input};
use crate::timing::Stopwatch;
use acoss_analyses::cases::shapes::StructureModes;
use acoss_analyses::control::ControlError;
use acoss_analyses::fmt::short;
use acoss_analyses::lti::file::{StateSpaceFile, TimeDomain};
use acoss_analyses::lti::ss::StateSpace;
use acoss_analyses::model::{ModalModel, OutputKind};
use acoss_analyses::records::{Record, parse_csv};
use acoss_analyses::section3::TestSignal;
use acoss_analyses::studies::control::{self as cst, LoopUnderTest, LqgView, advanced_design, scaled};
use acoss_analyses::studies::ident as ist;
use acoss_analyses::studies::likelihood::SweepGrid;
use acoss_analyses::studies::sigma::{BodeSettings, Overlays, SigmaSettings, SigmaStatements, bode_plot, sigma_plot};
use acoss_analyses::studies::workbench::{self as wb, EraSettings, NamedController};
use serde_json::json;
use std::io::Write;
use std::path::{Path, PathBuf};

/// The validated output place of a verb.
pub(crate) struct Dest {
    pub(crate) dir: PathBuf,
    pub(crate) name: String,
    /// Started when the verb's arguments are parsed: the analysis's time in its JSON.
    pub(crate) started: Stopwatch,
}

/// The output directory and a validated file stem (`--name`, default `verb`).
pub(crate) fn dest(o: &VerbOut, verb: &str) -> anyhow::Result<Dest> {
    let name = o.name.clone().unwrap_or_else(|| verb.to_string());
    let ok = !name.is_empty()
        && !name.starts_with('.')
        && name
            .chars()
            .all(|c| c.is_alphanumeric() || matches!(c, '-' | '_' | '.'));
    if !ok {
        return bad_input(format!(
            "option --name = \"{name}\": a file stem of letters, digits, '-', '_' and '.' (not starting with '.')"
        ));
    }
    Ok(Dest {
        dir: o.out.clone(),
        name,
        started: Stopwatch::start(),
    })
}

fn write_product(d: &Dest, product: Product, out: &mut dyn Write) -> anyhow::Result<()> {
    let files = outputs(&d.dir, &product, &d.started.read())?;
    for p in files.commit().map_err(crate::error::output_error)? {
        writeln!(out, "{}", p.display())?;
    }
    Ok(())
}

fn item(d: &Dest) -> Item<'_> {
    Item {
        id: &d.name,
        reproduces: "",
    }
}

/// A context whose model is the verb's model (so the presets' "report inputs" checks are
/// off and their option validation applies).
fn ctx_with(model: LoadedModel, options: AnalysisOptions) -> Ctx {
    Ctx {
        options,
        model_override: Some(model),
        structure_override: None,
        show_progress: true,
    }
}

/// The frequency grid of a model: the options, or a decade beyond its modes.
fn grid(g: &GridArgs, m: &ModalModel) -> anyhow::Result<((f64, f64), usize)> {
    let w: Vec<f64> = m.modes.iter().map(|x| x.omega_rad_per_s).filter(|w| *w > 0.0).collect();
    let lo_m = w.iter().copied().fold(f64::INFINITY, f64::min);
    let hi_m = w.iter().copied().fold(0.0, f64::max);
    let lo = g.omega_min.unwrap_or(if lo_m.is_finite() { 0.1 * lo_m } else { 0.01 });
    let hi = g.omega_max.unwrap_or(if hi_m > 0.0 { 10.0 * hi_m } else { 100.0 });
    if !(lo.is_finite() && hi.is_finite() && lo > 0.0 && hi > lo && hi / lo <= 1e12) {
        return bad_input(format!(
            "option --omega-min/--omega-max = {}/{} rad/s: need 0 < min < max and max/min <= 1e12",
            short(lo, 4),
            short(hi, 4)
        ));
    }
    Ok(((lo, hi), g.points as usize))
}

/// `acoss sigma`.
pub fn sigma(a: SigmaArgs, out: &mut dyn Write) -> anyhow::Result<()> {
    let d = dest(&a.out, "sigma")?;
    let sm = load_spec(&a.model)?;
    let s = SigmaSettings {
        caption: format!("Singular Values of G(jω): {}", sm.model.name),
        reproduces: String::new(),
        overlays: Overlays::None,
        isolator_zeta: None,
        grid: grid(&a.grid, &sm.model)?,
        statements: SigmaStatements::None,
        report_inputs: false,
        differs: String::new(),
    };
    write_product(&d, figure_product(&d.name, "", sigma_plot(&sm, &s))?, out)
}

/// A channel given as a 1-based index or a name.
fn channel(spec: &str, names: &[&str], what: &str, source: &str) -> anyhow::Result<usize> {
    if let Ok(k) = spec.parse::<usize>() {
        if (1..=names.len()).contains(&k) {
            return Ok(k - 1);
        }
        return bad_input(format!(
            "{source}: option --{what} = {k}: the model has {} {what}s (1..={})",
            names.len(),
            names.len()
        ));
    }
    names.iter().position(|n| *n == spec).ok_or_else(|| {
        BadInput(format!(
            "{source}: option --{what} = \"{spec}\": no such {what} (the model has {})",
            names.join(", ")
        ))
        .into()
    })
}

/// `acoss bode`.
pub fn bode(a: BodeArgs, out: &mut dyn Write) -> anyhow::Result<()> {
    let d = dest(&a.out, "bode")?;
    let sm = load_spec(&a.model)?;
    let ins: Vec<&str> = sm.model.inputs.iter().map(|c| c.name.as_str()).collect();
    let outs: Vec<&str> = sm.model.outputs.iter().map(|c| c.name.as_str()).collect();
    let q = channel(&a.input, &ins, "input", &sm.source)?;
    let p = channel(&a.output, &outs, "output", &sm.source)?;
    let s = BodeSettings {
        caption: format!("Bode Plot of G_{}{}: {} → {}", p + 1, q + 1, ins[q], outs[p]),
        reproduces: String::new(),
        channels: vec![(p, q)],
        isolator_zeta: None,
        grid: grid(&a.grid, &sm.model)?,
        differs: String::new(),
    };
    let st = bode_plot(&sm, &s).map_err(|e| BadInput(format!("{}: {e}", sm.source)))?;
    write_product(&d, figure_product(&d.name, "", st)?, out)
}

/// Reads a controller file (continuous time, negative-feedback form).
fn controller(path: &Path) -> anyhow::Result<StateSpaceFile> {
    let shown = path.display().to_string();
    let bytes = super::files::read_bytes(path, "controller file")?;
    let f = if super::files::kind_of(path, &bytes) == Some(super::files::FileKind::Mat) {
        let arrays = acoss_analyses::formats::mat::read(&bytes, &shown).map_err(|e| BadInput(e.to_string()))?;
        acoss_analyses::formats::import::state_space_from_mat(&arrays, &shown).map_err(|e| BadInput(e.to_string()))?
    } else {
        if bytes.len() as u64 > crate::context::MAX_TEXT_FILE_BYTES {
            return bad_input(format!(
                "{shown}: {} bytes: a controller file is at most {} MiB",
                bytes.len(),
                crate::context::MAX_TEXT_FILE_BYTES >> 20
            ));
        }
        let text = String::from_utf8(bytes)
            .map_err(|_| BadInput(format!("{shown}: not a text (TOML/JSON) or MAT controller file")))?;
        let json = shown.to_ascii_lowercase().ends_with(".json");
        StateSpaceFile::parse(&text, json).map_err(|e| BadInput(format!("{shown}: {e}")))?
    };
    if let TimeDomain::Discrete { dt_s } = f.time {
        return bad_input(format!(
            "{shown}: field `time` = \"discrete\" (dt = {} s): the plant is continuous; give a continuous-time controller",
            short(dt_s, 4)
        ));
    }
    Ok(f)
}

fn check_loop_sizes(k: &StateSpace, kfile: &Path, m: &ModalModel, msrc: &str) -> anyhow::Result<()> {
    if k.n_inputs() != m.n_outputs() || k.n_outputs() != m.n_inputs() {
        return bad_input(format!(
            "{}: the controller has {} inputs and {} outputs; u = −Ky with {msrc} ({} outputs × {} inputs) needs {} inputs and {} outputs",
            kfile.display(),
            k.n_inputs(),
            k.n_outputs(),
            m.n_outputs(),
            m.n_inputs(),
            m.n_outputs(),
            m.n_inputs()
        ));
    }
    Ok(())
}

/// `acoss pzmap`.
pub fn pzmap(a: PzmapArgs, out: &mut dyn Write) -> anyhow::Result<()> {
    let d = dest(&a.out, "pzmap")?;
    let sm = load_spec(&a.model)?;
    let kf = a.controller.as_deref().map(controller).transpose()?;
    let kss = kf.as_ref().map(|f| f.negative_feedback_ss());
    if let (Some(k), Some(p)) = (&kss, &a.controller) {
        check_loop_sizes(k, p, &sm.model, &sm.source)?;
    }
    let shown = a.controller.as_ref().map(|p| p.display().to_string());
    let nc = kss
        .as_ref()
        .zip(shown.as_deref())
        .map(|(ss, source)| NamedController { ss, source });
    let st = wb::pz_map(&sm, nc).map_err(|e| ctrl(Some(&sm), e))?;
    write_product(&d, figure_product(&d.name, "", st)?, out)
}

/// `acoss nyquist`.
pub fn nyquist(a: NyquistArgs, out: &mut dyn Write) -> anyhow::Result<()> {
    let d = dest(&a.out, "nyquist")?;
    let sm = load_spec(&a.model)?;
    let kf = controller(&a.controller)?;
    let k = kf.negative_feedback_ss();
    check_loop_sizes(&k, &a.controller, &sm.model, &sm.source)?;
    let scale = match a.gain_scale {
        Some(x) if !x.is_finite() || x == 0.0 => {
            return bad_input(format!("option --gain-scale = {x}: must be finite and nonzero"));
        }
        Some(x) => x,
        None => 1.0,
    };
    let shown = a.controller.display().to_string();
    let lut = LoopUnderTest {
        what: format!(
            "the controller `{shown}` ({} states{}) on `{}` ({} modes)",
            k.n_states(),
            if scale != 1.0 {
                format!(", scaled by {}", short(scale, 4))
            } else {
                String::new()
            },
            sm.model.name,
            sm.model.n_modes()
        ),
        inputs: json!({"plant": {"name": sm.model.name, "source": sm.source, "n_modes": sm.model.n_modes()},
                       "controller": {"source": shown, "name": kf.name, "n_states": k.n_states(), "feedback": kf.feedback},
                       "gain_scale": scale}),
        plant: sm.model.clone(),
        source: sm.source.clone(),
        comp: scaled(&k, scale),
    };
    let st = cst::nyquist_study("", &lut).map_err(|e| match e {
        ControlError::NotCertified(m) => anyhow::Error::new(BadInput(format!(
            "{} with {shown}: the Nyquist count cannot be certified: {m}",
            sm.source
        ))),
        other => ctrl(Some(&sm), other),
    })?;
    write_product(&d, figure_product(&d.name, "", st)?, out)
}

fn lqg_view(v: LqgViewArg) -> LqgView {
    match v {
        LqgViewArg::Truth => LqgView::Truth,
        LqgViewArg::Rom => LqgView::Rom,
        LqgViewArg::Perturbation => LqgView::Perturbation,
        LqgViewArg::Target => LqgView::Target,
        LqgViewArg::Lq => LqgView::Lq,
        LqgViewArg::Lqg => LqgView::Lqg,
        LqgViewArg::Compensator => LqgView::Compensator,
        LqgViewArg::ReturnDifference => LqgView::ReturnDifference,
        LqgViewArg::InverseReturnDifference => LqgView::InverseReturnDifference,
    }
}

/// `acoss lqg`.
pub fn lqg(a: LqgArgs, out: &mut dyn Write) -> anyhow::Result<()> {
    let d = dest(&a.out, "lqg")?;
    let sm = load_spec(&a.model)?;
    let options = AnalysisOptions {
        bandwidth: a.bandwidth,
        q: a.q,
        rom_cutoff: a.rom_cutoff,
        rom_tol: a.rom_tol,
        ..AnalysisOptions::default()
    };
    let ctx = ctx_with(sm.clone(), options);
    let s = lqg_settings(&ctx)?;
    let design = advanced_design(&sm, &s).map_err(|e| ctrl(Some(&sm), e))?;
    let st = cst::lqg_sigma("", &design, lqg_view(a.view)).map_err(|e| ctrl(Some(&sm), e))?;
    let product = figure_product(&d.name, "", st)?;
    // The controller file is committed with the figure's files: all of them or none.
    let mut files = outputs(&d.dir, &product, &d.started.read())?;
    if let Some(path) = &a.save_controller {
        let k = design.d.compensator().map_err(|e| ctrl(Some(&sm), e))?;
        let mut f = StateSpaceFile::continuous(
            "lqg-compensator",
            &format!(
                "LQG/LTR compensator of `acoss lqg` (ACOSS-16 Section 6) for {} ({}): ROM modes {:?}, bandwidth {} rad/s, q = {}; u = −K y",
                sm.model.name,
                sm.source,
                design.sel.kept,
                design.opts.bandwidth_rad_per_s,
                short(design.d.steps[design.d.design_index].q, 4)
            ),
            k,
        );
        for (ch, o) in f.inputs.iter_mut().zip(&sm.model.outputs) {
            ch.name = o.name.clone();
            ch.unit = o.unit.clone();
        }
        for (ch, i) in f.outputs.iter_mut().zip(&sm.model.inputs) {
            ch.name = i.name.clone();
            ch.unit = i.unit.clone();
        }
        let bytes = if path.extension().is_some_and(|e| e.eq_ignore_ascii_case("mat")) {
            acoss_analyses::formats::import::state_space_to_mat(&f)
        } else {
            f.to_toml_string().into_bytes()
        };
        files.add(path.clone(), bytes);
    }
    let written = files.commit().map_err(crate::error::output_error)?;
    for p in written {
        writeln!(out, "{}", p.display())?;
    }
    Ok(())
}

/// `acoss identifiability`.
pub fn identifiability(a: IdentifiabilityArgs, out: &mut dyn Write) -> anyhow::Result<()> {
    let d = dest(&a.out, "identifiability")?;
    let sm = load_spec(&a.model)?;
    let n = &a.noise;
    let options = AnalysisOptions {
        t_id: n.experiment.t_id,
        u0: n.experiment.u0,
        r0: n.experiment.r0,
        w0: n.experiment.w0,
        test_signal: n.test_signal,
        output: n.output,
        ..AnalysisOptions::default()
    };
    let ctx = ctx_with(sm.clone(), options);
    let setup = ctx.noise_setup(TestSignal::Ts1, OutputKind::Position, ist::T_ID_300)?;
    let err = |e| crate::catalog::ident::ident_err(e);
    let st = match a.method {
        IdentMethodArg::Approximate => {
            ist::error_chart(&sm, &setup, json!("no printed values: the user's model")).map_err(err)?
        }
        IdentMethodArg::Exact => ist::exact_error_chart(&sm, &setup).map_err(err)?,
    };
    write_product(&d, figure_product(&d.name, "", st)?, out)
}

/// `acoss likelihood`.
pub fn likelihood(a: LikelihoodArgs, out: &mut dyn Write) -> anyhow::Result<()> {
    let d = dest(&a.out, "likelihood")?;
    let sm = load_spec(&a.model)?;
    if !(a.omega_span.is_finite() && a.omega_span > 0.0 && a.omega_span < 0.9) {
        return bad_input(format!("option --omega-span = {}: must be in (0, 0.9)", a.omega_span));
    }
    if !(a.zeta_min.is_finite()
        && a.zeta_max.is_finite()
        && a.zeta_min > 0.0
        && a.zeta_max > a.zeta_min
        && a.zeta_max <= 100.0)
    {
        return bad_input(format!(
            "option --zeta-min/--zeta-max = {}/{}: need 0 < min < max <= 100",
            a.zeta_min, a.zeta_max
        ));
    }
    let options = AnalysisOptions {
        sweep_mode: a.mode,
        sample_rate_hz: a.sample_rate_hz,
        w0_filter: a.w0_filter,
        discretization: a.discretization,
        t_id: a.experiment.t_id,
        u0: a.experiment.u0,
        r0: a.experiment.r0,
        w0: a.experiment.w0,
        ..AnalysisOptions::default()
    };
    let ctx = ctx_with(sm, options);
    let n = a.points as usize;
    let preset = Preset::Likelihood(LikelihoodPreset {
        caption: "Expected Likelihood Function",
        model: "",
        grid: SweepGrid {
            omega: (1.0 - a.omega_span, 1.0 + a.omega_span, n),
            zeta: (a.zeta_min, a.zeta_max, n),
            log_omega: false,
        },
        filter: true,
        comparison: "no printed values: the user's model",
    });
    write_product(&d, preset.run(&item(&d), &ctx)?, out)
}

/// The record files of `acoss era`: files as given, directories as their `*.csv` in name
/// order.
fn record_files(paths: &[PathBuf]) -> anyhow::Result<Vec<PathBuf>> {
    let mut files = Vec::new();
    for p in paths {
        if p.is_dir() {
            let mut v: Vec<PathBuf> = std::fs::read_dir(p)
                .map_err(|e| BadInput(format!("{}: cannot list directory: {e}", p.display())))?
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|f| f.extension().is_some_and(|x| x.eq_ignore_ascii_case("csv")))
                .collect();
            v.sort();
            if v.is_empty() {
                return bad_input(format!("{}: the directory holds no .csv records", p.display()));
            }
            files.extend(v);
        } else {
            files.push(p.clone());
        }
    }
    Ok(files)
}

/// `acoss era`.
pub fn era(a: EraArgs, out: &mut dyn Write) -> anyhow::Result<()> {
    let d = dest(&a.out, "era")?;
    let mut records: Vec<Record> = Vec::new();
    for f in record_files(&a.data)? {
        let shown = f.display().to_string();
        let bytes = super::files::read_bytes(&f, "record")?;
        if super::files::kind_of(&f, &bytes) == Some(super::files::FileKind::Uff) {
            let u = acoss_analyses::formats::uff::read(&bytes, &shown).map_err(|e| BadInput(e.to_string()))?;
            records
                .extend(acoss_analyses::formats::import::uff_records(&u, &shown).map_err(|e| BadInput(e.to_string()))?);
            continue;
        }
        let text = String::from_utf8(bytes).map_err(|_| BadInput(format!("{shown}: not a text (CSV) record")))?;
        records.push(parse_csv(&text, &shown, a.dt).map_err(|e| BadInput(e.to_string()))?);
    }
    let s = EraSettings {
        order: a.order,
        max_order: a.max_order as usize,
    };
    let st = wb::era_records(&records, &s).map_err(|e| match e {
        acoss_analyses::cases::CasesError::InvalidParameter { .. } => anyhow::Error::new(BadInput(format!("era: {e}"))),
        other => anyhow::anyhow!(other),
    })?;
    let uff = a.save_uff.as_ref().map(|_| era_modes_uff(&st.record, &records[0]));
    let mut files = outputs(&d.dir, &figure_product(&d.name, "", st)?, &d.started.read())?;
    if let (Some(p), Some(text)) = (&a.save_uff, uff) {
        files.add(p.clone(), text.into_bytes());
    }
    for p in files.commit().map_err(crate::error::output_error)? {
        writeln!(out, "{}", p.display())?;
    }
    Ok(())
}

/// The identified modes of an ERA record as UFF 55 datasets: one scalar value per
/// channel ("node" k = channel k, 1-based), frequency, viscous damping ratio.
fn era_modes_uff(record: &serde_json::Value, first: &Record) -> String {
    let channels: Vec<String> = first.channels.iter().map(|c| c.name.clone()).collect();
    let nodes: Vec<i64> = (1..=channels.len() as i64).collect();
    let mut text = String::new();
    for (k, m) in record["modes"].as_array().into_iter().flatten().enumerate() {
        let shape: Vec<f64> = m["shape"]
            .as_array()
            .into_iter()
            .flatten()
            .filter_map(|v| v.as_f64())
            .collect();
        if shape.len() != nodes.len() {
            continue;
        }
        let f = m["freq_hz"].as_f64().unwrap_or(0.0);
        let z = m["zeta"].as_f64().unwrap_or(0.0);
        let id2 = format!("ERA mode {}: {} Hz, zeta {}", k + 1, short(f, 6), short(z, 4));
        let id3 = format!("nodes = channels: {}", channels.join(", "));
        text.push_str(&acoss_analyses::formats::uff::write_55_normal_mode(
            [&first.source, &id2, &id3, "written by acoss era", "NONE"],
            k as i64 + 1,
            f,
            0.0,
            z,
            &nodes,
            &shape,
            1,
        ));
    }
    text
}

/// `acoss modes`.
pub fn modes(a: ModesArgs, out: &mut dyn Write) -> anyhow::Result<()> {
    let d = dest(&a.out, "modes")?;
    let shown = a.structure.display().to_string();
    let bytes = super::files::read_bytes(&a.structure, "structure file")?;
    let (s, notes) = match super::files::kind_of(&a.structure, &bytes) {
        Some(super::files::FileKind::Uff) => {
            let f = acoss_analyses::formats::uff::read(&bytes, &shown).map_err(|e| BadInput(e.to_string()))?;
            let name = a
                .structure
                .file_stem()
                .map(|s| s.to_string_lossy().to_string())
                .unwrap_or_default();
            acoss_analyses::formats::import::uff_structure(&f, &shown, &name).map_err(|e| BadInput(e.to_string()))?
        }
        Some(super::files::FileKind::Op4) => {
            return bad_input(format!(
                "{shown}: an OP4 file holds matrices without grid coordinates or the DOF of each row: animate it from a UFF \
                 file (15/2411 + 55/2414) or an acoss-structure-modes/1 file; `acoss model import` uses its modes"
            ));
        }
        Some(super::files::FileKind::Mat) => {
            return bad_input(format!("{shown}: a MAT file has no geometry or mode shapes to animate"));
        }
        None => {
            if bytes.len() as u64 > crate::context::MAX_TEXT_FILE_BYTES {
                return bad_input(format!(
                    "{shown}: {} bytes: a structure file is at most {} MiB",
                    bytes.len(),
                    crate::context::MAX_TEXT_FILE_BYTES >> 20
                ));
            }
            let text = String::from_utf8(bytes)
                .map_err(|_| BadInput(format!("{shown}: not a text (TOML) structure file or a universal file")))?;
            (
                StructureModes::from_toml(&text).map_err(|e| BadInput(format!("{shown}: {e}")))?,
                Vec::new(),
            )
        }
    };
    let uff_text = a
        .save_uff
        .as_ref()
        .map(|_| acoss_analyses::formats::import::structure_to_uff(&s));
    let mut st =
        acoss_analyses::studies::cases::mode_shapes(s, &shown, None).map_err(|e| BadInput(format!("{shown}: {e}")))?;
    if !notes.is_empty() {
        let list: String = notes.iter().map(|n| format!("- {n}\n")).collect();
        st.about_md = format!("From `{shown}`:\n\n{list}\n{}", st.about_md);
        st.record["inputs"]["notes"] = json!(notes);
    }
    let mut files = outputs(&d.dir, &figure_product(&d.name, "", st)?, &d.started.read())?;
    if let (Some(p), Some(text)) = (&a.save_uff, uff_text) {
        files.add(p.clone(), text.into_bytes());
    }
    for p in files.commit().map_err(crate::error::output_error)? {
        writeln!(out, "{}", p.display())?;
    }
    Ok(())
}
