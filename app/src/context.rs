//! What an analysis run needs: options from the command line and the model to use.

use crate::error::BadInput;
use acoss_analyses::cases::shapes::StructureModes;
use acoss_analyses::ident::NoiseSetup;
use acoss_analyses::likelihood::{Discretization, KalmanSetup, LikelihoodError};
use acoss_analyses::model::{ModalModel, ModelFormat, OutputKind};
use acoss_analyses::section3::{Intensities, TestSignal};
use anyhow::Context as _;
use clap::{Args, ValueEnum};
use std::path::PathBuf;

/// Test signal on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum TestSignalArg {
    /// Test Signal 1 (white torque).
    Ts1,
    /// Test Signal 2 (its derivative).
    Ts2,
}

/// Measurement type on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum OutputArg {
    /// Position (attitude) sensors.
    Position,
    /// Rate sensors.
    Rate,
    /// Accelerometers.
    Acceleration,
}

/// Options shared by every analysis (not all analyses use all of them).
#[derive(Debug, Clone, Default, Args)]
pub struct AnalysisOptions {
    /// Use this model file (TOML or JSON, see the README) instead of the embedded one.
    #[arg(long, value_name = "FILE")]
    pub model: Option<PathBuf>,
    /// Identification time T_ID in seconds (identifiability analyses; default: the item's,
    /// 1 s for Tables 6-1..6-4, 300 s for Tables 6-5, 6-6 and Figs 5-8..5-13). Range: 1e-3 .. 1e7 s.
    #[arg(value_parser = crate::ranges::t_id, long = "t-id", value_name = "SECONDS", allow_negative_numbers = true)]
    pub t_id: Option<f64>,
    /// Test-signal intensity U0 at the test signal's own level (default: Table 3-2's U1 or U2). Range: 1e-30 .. 1e30.
    #[arg(value_parser = crate::ranges::intensity, long, value_name = "INTENSITY", allow_negative_numbers = true)]
    pub u0: Option<f64>,
    /// Measurement-noise intensity R0 at the sensor's own level (default: Table 3-2's R1, R2, R3). Range: 1e-30 .. 1e30.
    #[arg(value_parser = crate::ranges::intensity, long, value_name = "INTENSITY", allow_negative_numbers = true)]
    pub r0: Option<f64>,
    /// Process-noise intensity W0 at the test-signal level (default: 0.01 U0). Range: 0 or 1e-30 .. 1e30.
    #[arg(value_parser = crate::ranges::intensity_or_zero, long, value_name = "INTENSITY", allow_negative_numbers = true)]
    pub w0: Option<f64>,
    /// Test signal of the identification experiment (default: the item's).
    #[arg(long = "test-signal", value_enum)]
    pub test_signal: Option<TestSignalArg>,
    /// Measurement type (default: the item's).
    #[arg(long, value_enum)]
    pub output: Option<OutputArg>,
    /// Likelihood sweeps: the truth mode whose frequency and damping are swept (default 9,
    /// the report's roll mode, or the model's first mode if it has no mode 9).
    #[arg(long = "mode", value_name = "ID")]
    pub sweep_mode: Option<u32>,
    /// Likelihood sweeps: sample rate in Hz (default 200, Table 3-2). Range: 1e-2 .. 1e6 Hz.
    #[arg(value_parser = crate::ranges::sample_rate, long = "sample-rate", value_name = "HZ", allow_negative_numbers = true)]
    pub sample_rate_hz: Option<f64>,
    /// Likelihood sweeps: process-noise intensity assumed by the Kalman filter (default: the
    /// truth's W0; 0 = no filter). Range: 0 or 1e-30 .. 1e30.
    #[arg(value_parser = crate::ranges::intensity_or_zero, long = "w0-filter", value_name = "INTENSITY", allow_negative_numbers = true)]
    pub w0_filter: Option<f64>,
    /// Likelihood sweeps: exact zero-order hold or the report's small-T forms (4-5a,b).
    #[arg(long, value_enum)]
    pub discretization: Option<DiscretizationArg>,
    /// Loop analysis (Figs 6-6..6-19, nyquist-*): desired LQG loop bandwidth in rad/s
    /// (default 30, Section 6 Step 1). Range: 1e-4 .. 1e4 rad/s.
    #[arg(value_parser = crate::ranges::bandwidth, long, value_name = "RAD_PER_S", allow_negative_numbers = true)]
    pub bandwidth: Option<f64>,
    /// Loop analysis: the recovery parameter q of the final LQG design (default 1e9, the
    /// report's last value). Range: 1 .. 1e14.
    #[arg(value_parser = crate::ranges::q, long = "q", value_name = "Q", allow_negative_numbers = true)]
    pub q: Option<f64>,
    /// Loop analysis: ROM frequency cutoff in rad/s (default 100, Section 6 "Reduced-Order Model"). Range: 1e-9 .. 1e9 rad/s.
    #[arg(value_parser = crate::ranges::omega, long = "rom-cutoff", value_name = "RAD_PER_S", allow_negative_numbers = true)]
    pub rom_cutoff: Option<f64>,
    /// Loop analysis: drop modes whose peak gain is below this fraction of the largest
    /// (default 2e-4). Range: 0 .. 0.5.
    #[arg(value_parser = crate::ranges::fraction, long = "rom-tol", value_name = "FRACTION", allow_negative_numbers = true)]
    pub rom_tol: Option<f64>,
    /// Baseline loops (Fig. 6-1, nyquist-baseline): rate-feedback gain per axis (default 1e5). Range: 1e-6 .. 1e12.
    #[arg(value_parser = crate::ranges::gain, long = "rate-gain", value_name = "GAIN", allow_negative_numbers = true)]
    pub rate_gain: Option<f64>,
    /// nyquist-baseline: rate feedback k·I on rate sensors (the report's design) or the
    /// lead-lag 1e7(s+1)/(s+100)·I on attitude.
    #[arg(long = "baseline-loop", value_enum)]
    pub baseline_loop: Option<BaselineLoopArg>,
    /// Nyquist items: multiply the compensator by this factor (e.g. to make the loop
    /// unstable on purpose; default 1). Range: magnitude 1e-6 .. 1e6.
    #[arg(value_parser = crate::ranges::gain_scale, long = "gain-scale", value_name = "FACTOR", allow_negative_numbers = true)]
    pub gain_scale: Option<f64>,
    /// CASES items: seed of the simulated sensor noise (default 1); identification Monte
    /// Carlos: the first experiment's seed (default 1).
    #[arg(long, value_name = "N")]
    pub seed: Option<u64>,
    /// Identification Monte Carlos: number of seeded experiments (default 50). Range: 3 .. 10000.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(3..=10_000))]
    pub seeds: Option<u32>,
    /// CASES items: ERA realisation order per mode's tests (default 20; even, 2..=40).
    #[arg(long = "era-order", value_name = "N")]
    pub era_order: Option<usize>,
    /// cases-closed-loop: regulator weight scale ρ in Q = ρ·diag(1/ω², 0) on the mass-normalised
    /// identified modes (default 2e-4, about the paper's 5 % closed-loop damping). Range: 1e-12 .. 1e6.
    #[arg(value_parser = crate::ranges::lqr_weight, long = "lqr-weight", value_name = "RHO", allow_negative_numbers = true)]
    pub lqr_weight: Option<f64>,
}

/// An option of `acoss run` / `acoss table`. Each catalogue preset lists the options it
/// uses ([`crate::catalog::Preset::accepts`]); any other option given is refused, so an
/// option never silently does nothing.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Opt {
    /// `--model`.
    Model,
    /// `--t-id`.
    TId,
    /// `--u0`.
    U0,
    /// `--r0`.
    R0,
    /// `--w0`.
    W0,
    /// `--test-signal`.
    TestSignal,
    /// `--output`.
    Output,
    /// `--mode`.
    Mode,
    /// `--sample-rate`.
    SampleRate,
    /// `--w0-filter`.
    W0Filter,
    /// `--discretization`.
    Discretization,
    /// `--bandwidth`.
    Bandwidth,
    /// `--q`.
    Q,
    /// `--rom-cutoff`.
    RomCutoff,
    /// `--rom-tol`.
    RomTol,
    /// `--rate-gain`.
    RateGain,
    /// `--baseline-loop`.
    BaselineLoop,
    /// `--gain-scale`.
    GainScale,
    /// `--seed`.
    Seed,
    /// `--era-order`.
    EraOrder,
    /// `--lqr-weight`.
    LqrWeight,
    /// `--seeds`.
    Seeds,
}

impl Opt {
    /// Every option, in `--help` order.
    pub const ALL: [Opt; 22] = [
        Opt::Model,
        Opt::TId,
        Opt::U0,
        Opt::R0,
        Opt::W0,
        Opt::TestSignal,
        Opt::Output,
        Opt::Mode,
        Opt::SampleRate,
        Opt::W0Filter,
        Opt::Discretization,
        Opt::Bandwidth,
        Opt::Q,
        Opt::RomCutoff,
        Opt::RomTol,
        Opt::RateGain,
        Opt::BaselineLoop,
        Opt::GainScale,
        Opt::Seed,
        Opt::EraOrder,
        Opt::LqrWeight,
        Opt::Seeds,
    ];
    /// The identification-experiment options (test signal, noise intensities, T_ID).
    pub const NOISE: [Opt; 6] = [Opt::TId, Opt::U0, Opt::R0, Opt::W0, Opt::TestSignal, Opt::Output];
    /// The LQG design options of Section 6.
    pub const LQG: [Opt; 4] = [Opt::Bandwidth, Opt::Q, Opt::RomCutoff, Opt::RomTol];

    /// The flag as typed.
    pub fn flag(self) -> &'static str {
        match self {
            Opt::Model => "--model",
            Opt::TId => "--t-id",
            Opt::U0 => "--u0",
            Opt::R0 => "--r0",
            Opt::W0 => "--w0",
            Opt::TestSignal => "--test-signal",
            Opt::Output => "--output",
            Opt::Mode => "--mode",
            Opt::SampleRate => "--sample-rate",
            Opt::W0Filter => "--w0-filter",
            Opt::Discretization => "--discretization",
            Opt::Bandwidth => "--bandwidth",
            Opt::Q => "--q",
            Opt::RomCutoff => "--rom-cutoff",
            Opt::RomTol => "--rom-tol",
            Opt::RateGain => "--rate-gain",
            Opt::BaselineLoop => "--baseline-loop",
            Opt::GainScale => "--gain-scale",
            Opt::Seed => "--seed",
            Opt::EraOrder => "--era-order",
            Opt::LqrWeight => "--lqr-weight",
            Opt::Seeds => "--seeds",
        }
    }

    /// Whether the option was given.
    pub fn given(self, o: &AnalysisOptions) -> bool {
        match self {
            Opt::Model => o.model.is_some(),
            Opt::TId => o.t_id.is_some(),
            Opt::U0 => o.u0.is_some(),
            Opt::R0 => o.r0.is_some(),
            Opt::W0 => o.w0.is_some(),
            Opt::TestSignal => o.test_signal.is_some(),
            Opt::Output => o.output.is_some(),
            Opt::Mode => o.sweep_mode.is_some(),
            Opt::SampleRate => o.sample_rate_hz.is_some(),
            Opt::W0Filter => o.w0_filter.is_some(),
            Opt::Discretization => o.discretization.is_some(),
            Opt::Bandwidth => o.bandwidth.is_some(),
            Opt::Q => o.q.is_some(),
            Opt::RomCutoff => o.rom_cutoff.is_some(),
            Opt::RomTol => o.rom_tol.is_some(),
            Opt::RateGain => o.rate_gain.is_some(),
            Opt::BaselineLoop => o.baseline_loop.is_some(),
            Opt::GainScale => o.gain_scale.is_some(),
            Opt::Seed => o.seed.is_some(),
            Opt::EraOrder => o.era_order.is_some(),
            Opt::LqrWeight => o.lqr_weight.is_some(),
            Opt::Seeds => o.seeds.is_some(),
        }
    }
}

/// The baseline loop of `nyquist-baseline`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum BaselineLoopArg {
    /// Rate feedback k·I on rate sensors.
    Rate,
    /// 1e7(s+1)/(s+100)·I on attitude (position) sensors.
    LeadLag,
}

/// Discretisation on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum DiscretizationArg {
    /// Exact zero-order hold.
    Exact,
    /// A = I + FT, B = GT (4-5a,b).
    SmallT,
}

impl AnalysisOptions {
    /// Whether any identification option was given.
    pub fn has_ident_options(&self) -> bool {
        self.t_id.is_some()
            || self.sweep_mode.is_some()
            || self.sample_rate_hz.is_some()
            || self.w0_filter.is_some()
            || self.discretization.is_some()
            || self.u0.is_some()
            || self.r0.is_some()
            || self.w0.is_some()
            || self.test_signal.is_some()
            || self.output.is_some()
    }
}

/// A model together with where it came from.
pub use acoss_analyses::studies::SourcedModel as LoadedModel;

/// Loads an embedded model by id.
pub fn embedded(id: &str) -> anyhow::Result<LoadedModel> {
    let asset = acoss_assets::model(id).with_context(|| format!("no embedded model `{id}`"))?;
    let model = ModalModel::parse(asset.text, ModelFormat::Toml)
        .map_err(|e| anyhow::anyhow!("embedded model {}: {e}", asset.path))?;
    Ok(LoadedModel {
        model,
        source: format!("embedded:{id}"),
    })
}

/// Largest model, structure or controller text file read (bytes): a 50 000-mode 6 × 6
/// model is about 10 MB, and parsing costs about 40 bytes of memory per byte of TOML (a
/// 16 MiB file: under 700 MB); beyond, the file is refused before it is parsed.
pub const MAX_TEXT_FILE_BYTES: u64 = 16 << 20;

/// Reads a text input file, refusing directories, files over [`MAX_TEXT_FILE_BYTES`]
/// and non-UTF-8 contents, each with a message naming the file.
pub fn read_text(path: &std::path::Path, what: &str) -> anyhow::Result<String> {
    let shown = path.display();
    let meta = std::fs::metadata(path).map_err(|e| BadInput(format!("{shown}: cannot read {what}: {e}")))?;
    if meta.is_dir() {
        return Err(BadInput(format!("{shown}: is a directory, expected a {what}")).into());
    }
    if meta.len() > MAX_TEXT_FILE_BYTES {
        return Err(BadInput(format!(
            "{shown}: {} bytes: a {what} is at most {} MiB",
            meta.len(),
            MAX_TEXT_FILE_BYTES >> 20
        ))
        .into());
    }
    let bytes = std::fs::read(path).map_err(|e| BadInput(format!("{shown}: cannot read {what}: {e}")))?;
    String::from_utf8(bytes).map_err(|e| {
        BadInput(format!(
            "{shown}: not UTF-8 text (byte {}): a {what} is TOML or JSON",
            e.utf8_error().valid_up_to()
        ))
        .into()
    })
}

/// Loads a model file; every problem is a [`BadInput`] naming the file.
pub fn load_file(path: &std::path::Path) -> anyhow::Result<LoadedModel> {
    let shown = path.display().to_string();
    let text = read_text(path, "model file")?;
    let format = ModelFormat::from_file_name(&shown);
    let model = ModalModel::parse(&text, format).map_err(|e| BadInput(format!("{shown}: {e}")))?;
    Ok(LoadedModel { model, source: shown })
}

/// Loads a `--model` file as a structure with mode shapes if its schema says so.
pub fn load_structure(path: &std::path::Path) -> anyhow::Result<Option<(StructureModes, String)>> {
    let shown = path.display().to_string();
    if !path.is_file() {
        return Ok(None);
    }
    let text = read_text(path, "model file")?;
    let is_structure = text.lines().any(|l| {
        let l = l.trim();
        l.starts_with("schema") && l.contains(acoss_analyses::cases::shapes::SCHEMA)
    });
    if !is_structure {
        return Ok(None);
    }
    let s = StructureModes::from_toml(&text).map_err(|e| BadInput(format!("{shown}: {e}")))?;
    Ok(Some((s, shown)))
}

/// Loads a model given as a file path or an embedded id.
pub fn load_spec(spec: &str) -> anyhow::Result<LoadedModel> {
    if acoss_assets::model(spec).is_some() && !std::path::Path::new(spec).exists() {
        embedded(spec)
    } else {
        load_file(std::path::Path::new(spec))
    }
}

/// Everything an analysis run gets.
#[derive(Debug, Clone)]
pub struct Ctx {
    /// Command-line options.
    pub options: AnalysisOptions,
    /// The `--model` override, loaded and validated.
    pub model_override: Option<LoadedModel>,
    /// A `--model` file with geometry and mode shapes (schema `acoss-structure-modes/1`)
    /// and its path: only `cases-modes` uses it.
    pub structure_override: Option<(StructureModes, String)>,
    /// Whether long analyses draw their own progress bar (off under `reproduce`, which
    /// has one for the whole run).
    pub show_progress: bool,
}

impl Ctx {
    /// Builds the context, loading the `--model` file if given.
    pub fn new(options: AnalysisOptions) -> anyhow::Result<Self> {
        let mut model_override = None;
        let mut structure_override = None;
        if let Some(p) = &options.model {
            match load_structure(p)? {
                Some(s) => structure_override = Some(s),
                None => model_override = Some(load_file(p)?),
            }
        }
        Ok(Ctx {
            options,
            model_override,
            structure_override,
            show_progress: true,
        })
    }

    /// The model to use: the `--model` override or the embedded default.
    pub fn model_or(&self, default_id: &str) -> anyhow::Result<LoadedModel> {
        if let Some((_, src)) = &self.structure_override {
            return Err(BadInput(format!(
                "{src}: a structure file (acoss-structure-modes/1) is only used by cases-modes; this item needs a modal model"
            ))
            .into());
        }
        match &self.model_override {
            Some(m) => Ok(m.clone()),
            None => embedded(default_id),
        }
    }

    /// Whether the run uses the report's inputs (no override), so that printed values
    /// can be compared.
    pub fn uses_report_inputs(&self) -> bool {
        self.model_override.is_none()
    }

    /// The identification setup: the item's defaults (`ts`, `output`, `t_id_s`, Table 3-2
    /// intensities, W₀ = 0.01 U₀) with the command-line options applied. Values out of range
    /// are a [`BadInput`] naming the option.
    pub fn noise_setup(&self, ts: TestSignal, output: OutputKind, t_id_s: f64) -> anyhow::Result<NoiseSetup> {
        let o = &self.options;
        let ts = match o.test_signal {
            Some(TestSignalArg::Ts1) => TestSignal::Ts1,
            Some(TestSignalArg::Ts2) => TestSignal::Ts2,
            None => ts,
        };
        let output = match o.output {
            Some(OutputArg::Position) => OutputKind::Position,
            Some(OutputArg::Rate) => OutputKind::Rate,
            Some(OutputArg::Acceleration) => OutputKind::Acceleration,
            None => output,
        };
        let int = Intensities::table_3_2();
        let u0 = o.u0.unwrap_or(int.u(ts));
        let setup = NoiseSetup {
            t_id_s: o.t_id.unwrap_or(t_id_s),
            u0,
            r0: o.r0.unwrap_or(int.r(output)),
            w0: o.w0.unwrap_or(0.01 * u0),
            test_signal: ts,
            output,
        };
        setup.validate().map_err(crate::catalog::ident::ident_err)?;
        Ok(setup)
    }

    /// The likelihood setup: `base` (the item's defaults) with the options applied.
    pub fn kalman_setup(&self, base: KalmanSetup) -> anyhow::Result<KalmanSetup> {
        let o = &self.options;
        if o.test_signal == Some(TestSignalArg::Ts2) {
            return Err(BadInput(
                "option --test-signal = ts2: the likelihood sweeps use a white test signal (Test Signal 1)".into(),
            )
            .into());
        }
        let t = match o.sample_rate_hz {
            Some(hz) if !(hz.is_finite() && hz > 0.0) => {
                return Err(BadInput(format!("option --sample-rate = {hz}: must be finite and > 0")).into());
            }
            Some(hz) => 1.0 / hz,
            None => base.sample_time_s,
        };
        let w0 = o.w0.unwrap_or(base.w0_truth);
        let setup = KalmanSetup {
            sample_time_s: t,
            u0: o.u0.unwrap_or(base.u0),
            r0: o.r0.unwrap_or(base.r0),
            w0_truth: w0,
            w0_filter: o.w0_filter.unwrap_or(if o.w0.is_some() { w0 } else { base.w0_filter }),
            t_id_s: o.t_id.unwrap_or(base.t_id_s),
            discretization: match o.discretization {
                Some(DiscretizationArg::Exact) => Discretization::Exact,
                Some(DiscretizationArg::SmallT) => Discretization::SmallT,
                None => base.discretization,
            },
        };
        setup.validate().map_err(|e| match e {
            LikelihoodError::InvalidOption { field, value, reason } => {
                anyhow::Error::new(BadInput(crate::error::option_message(field, &value, &reason)))
            }
            other => anyhow::Error::new(BadInput(other.to_string())),
        })?;
        Ok(setup)
    }

    /// Whether printed values can be compared: the report's model and exactly `report`.
    pub fn compare_printed(&self, setup: &NoiseSetup, report: &NoiseSetup) -> bool {
        self.uses_report_inputs() && setup == report
    }
}
