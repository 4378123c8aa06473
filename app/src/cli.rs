//! Command-line definitions (clap derive).

use crate::context::{AnalysisOptions, DiscretizationArg, OutputArg, TestSignalArg};
use clap::{Args, Parser, Subcommand, ValueEnum};
use std::path::PathBuf;

/// acoss — identification and control of flexible space structures, recorded for review.
#[derive(Debug, Parser)]
#[command(name = "acoss", version, about, long_about = None)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// Subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// List every figure and table id, the source item it reproduces and its status.
    List(ListArgs),
    /// Run analyses by id and write <id>.rrd, .png, .csv and .json (tables: .md, .csv, .json).
    Run(RunArgs),
    /// Run every analysis and write all recordings (default directory `recordings/`).
    Reproduce(ReproduceArgs),
    /// Print a table (Markdown or CSV) to standard output.
    Table(TableArgs),
    /// Inspect model files; import a model from UFF or OP4 mode shapes; write a synthetic model.
    Model(ModelArgs),
    /// What is inside a universal file (UFF/UNV), NASTRAN OUTPUT4 (OP4) or MATLAB (.mat) file.
    #[command(
        after_help = "Examples:\n  acoss inspect tests/fixtures/uff/uff55_translation.uff\n  acoss inspect tests/fixtures/nastran/rd.op4 --format json\n  acoss inspect tests/fixtures/nastran/rd.op4 --item 0 --format csv"
    )]
    Inspect(InspectArgs),
    /// Check the output sets in a directory against their manifests (completing a commit a
    /// killed run left half done); exit 2 if a set is torn.
    #[command(after_help = "Example:\n  acoss run fig-3-9 --out verify-demo\n  acoss verify verify-demo")]
    Verify(VerifyArgs),
    /// Singular values σ(G(jω)) of a model (writes <name>.rrd, .png, .csv, .json).
    #[command(after_help = "Example (from a fresh checkout):\n  acoss sigma acoss2-advanced --out sigma-demo")]
    Sigma(SigmaArgs),
    /// Bode magnitude and phase of one channel G_oi(jω).
    #[command(after_help = "Example:\n  acoss bode acoss2-advanced --input 3 --output z_11 --out bode-demo")]
    Bode(BodeArgs),
    /// Poles and transmission zeros of a model, with a controller's and the closed loop's.
    #[command(
        after_help = "Example:\n  acoss model synthetic --modes 12 --inputs 4 --outputs 4 --out m4.toml\n  acoss lqg m4.toml --bandwidth 5 --save-controller k4.toml --out lqg-demo\n  acoss pzmap m4.toml --controller k4.toml --out pz-demo"
    )]
    Pzmap(PzmapArgs),
    /// Certified Nyquist test of det[I + KG] with a closed-loop eigenvalue cross-check.
    #[command(
        after_help = "Example:\n  acoss model synthetic --modes 12 --inputs 4 --outputs 4 --out m4.toml\n  acoss lqg m4.toml --bandwidth 5 --save-controller k4.toml --out lqg-demo\n  acoss nyquist m4.toml --controller k4.toml --out nyquist-demo"
    )]
    Nyquist(NyquistArgs),
    /// LQG/LTR design of ACOSS-16 Section 6 on a model's reduced-order model.
    #[command(after_help = "Example:\n  acoss lqg acoss2-advanced --view lqg --save-controller k.toml --out lqg-demo")]
    Lqg(LqgArgs),
    /// Predicted identification accuracy per mode (approximate or exact analysis).
    #[command(
        after_help = "Example:\n  acoss identifiability acoss2-baseline --t-id 300 --method exact --out ident-demo"
    )]
    Identifiability(IdentifiabilityArgs),
    /// Expected-likelihood surface I*(ω, ζ) of one mode.
    #[command(after_help = "Example:\n  acoss likelihood acoss2-advanced --mode 14 --points 41 --out likelihood-demo")]
    Likelihood(LikelihoodArgs),
    /// ERA on free-decay or impulse-response records (CSV: a time column, one column per channel; or UFF 58).
    #[command(after_help = "Example:\n  acoss era examples/era --out era-demo")]
    Era(EraArgs),
    /// Animated mode shapes of a structure file (schema acoss-structure-modes/1) or a universal file.
    #[command(
        after_help = "Examples:\n  acoss modes examples/truss.toml --out modes-demo\n  acoss modes tests/fixtures/uff/uff55_translation_rotation.uff --out modes-demo"
    )]
    Modes(ModesArgs),
    /// The optimal-control model of the human operator (seed 001): identify its parameters
    /// from the statistics of your own tracking task, or simulate an experiment to identify from.
    #[command(
        after_help = "Example:\n  acoss ocm simulate --task examples/ocm/pursuit-k-s.toml --out ocm-data\n  acoss ocm identify --task examples/ocm/pursuit-k-s-start.toml --covariance ocm-data/covariance.csv --sigma ocm-data/sigma.csv --describing-function ocm-data/describing-function.csv --out ocm-demo"
    )]
    Ocm(OcmArgs),
    /// Simulate an identification experiment on a truth model (ACOSS-16's identification
    /// simulation): writes <out>/record.csv (time, inputs, outputs, units in the header),
    /// <out>/record.uff (universal dataset 58, one per channel) and <name>.rrd/.png/.csv/.json.
    #[command(
        after_help = "Examples:\n  acoss simulate --model acoss2-advanced --test-signal ts2 --output rate --duration 60 --out sim-demo\n  acoss simulate --model acoss2-baseline --r0 0 --w0 0 --duration 10 --out sim-noise-free"
    )]
    Simulate(SimulateArgs),
    /// Identify ω², 2ζω, b, c of a start model from a record by maximum likelihood (with or
    /// without a Kalman filter): writes <out>/identified.toml and <name>.rrd/.png/.csv/.json.
    #[command(
        after_help = "Examples:\n  acoss simulate --model acoss2-advanced --test-signal ts2 --output rate --duration 60 --out sim-demo\n  acoss identify sim-demo/record.csv --model acoss2-advanced --modes 9,10,14 --truth acoss2-advanced --out ident-demo"
    )]
    Identify(IdentifyArgs),
}

/// `acoss simulate`.
#[derive(Debug, Args)]
pub struct SimulateArgs {
    /// Truth model: file (TOML/JSON, UFF, OP4, MAT as `acoss model import` reads) or embedded id.
    #[arg(long, value_name = "MODEL")]
    pub model: String,
    /// Test signal at the actuators: ts1 (white torque) or ts2 (its derivative).
    #[arg(long = "test-signal", value_enum, default_value = "ts1")]
    pub test_signal: crate::context::TestSignalArg,
    /// What the sensors measure.
    #[arg(long, value_enum, default_value = "position")]
    pub output: crate::context::OutputArg,
    /// Sample rate in Hz (default 200, Table 3-2). Range: 1e-2 .. 1e6 Hz.
    #[arg(value_parser = crate::ranges::sample_rate, allow_negative_numbers = true, long = "sample-rate", value_name = "HZ", default_value_t = 200.0)]
    pub sample_rate_hz: f64,
    /// Record length in seconds (default 300, the report's T_ID). Range: 1e-3 .. 1e6 s.
    #[arg(value_parser = crate::ranges::duration, allow_negative_numbers = true, long, value_name = "SECONDS", default_value_t = 300.0)]
    pub duration: f64,
    /// Test-signal intensity U at the test signal's level (default: Table 3-2's U1 or U2). Range: 1e-30 .. 1e30.
    #[arg(value_parser = crate::ranges::intensity, allow_negative_numbers = true, long, value_name = "INTENSITY")]
    pub u0: Option<f64>,
    /// Measurement-noise intensity R at the sensor's level (default: Table 3-2's R1, R2, R3; 0 = none). Range: 0 or 1e-30 .. 1e30.
    #[arg(value_parser = crate::ranges::intensity_or_zero, allow_negative_numbers = true, long, value_name = "INTENSITY")]
    pub r0: Option<f64>,
    /// Process-noise (actuator-error) intensity W, shaped like the test signal (default: from --actuator-error). Range: 0 or 1e-30 .. 1e30.
    #[arg(value_parser = crate::ranges::intensity_or_zero, allow_negative_numbers = true, long, value_name = "INTENSITY", conflicts_with = "actuator_error")]
    pub w0: Option<f64>,
    /// Actuator error as an rms fraction of the test signal: W = F²·U (default 0.1, the report's 10 %). Range: 0 .. 1.
    #[arg(value_parser = crate::ranges::unit_fraction, allow_negative_numbers = true, long = "actuator-error", value_name = "F")]
    pub actuator_error: Option<f64>,
    /// Quantisation step of the outputs (0 = none). Range: 0 or 1e-30 .. 1e30.
    #[arg(value_parser = crate::ranges::intensity_or_zero, allow_negative_numbers = true, long, value_name = "STEP", default_value_t = 0.0)]
    pub quantization: f64,
    /// Seed of the random generator.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Outputs.
    #[command(flatten)]
    pub out: VerbOut,
}

/// Filter of `acoss identify`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum FilterArg {
    /// Output error (the report's Section 5 MLE without a filter).
    None,
    /// Steady-state Kalman filter (innovations, Section 4).
    Kalman,
    /// Kalman filter started from the known rest state (P₀ = 0), time-varying until it is
    /// the steady-state filter: the exact likelihood of a record that starts at rest, as
    /// `acoss simulate` writes them (for a record that does not, use `kalman`).
    KalmanFromRest,
}

/// Procedure of `acoss identify`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum MethodArg {
    /// All modes at once.
    All,
    /// One mode at a time (5-40), sweeps until nothing moves by 0.1 σ.
    OneMode,
    /// Add one mode at a time from low to high frequency (Fig. 6-3).
    AddOneMode,
}

/// Parameter kinds of `--free`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum FreeArg {
    /// ω².
    W2,
    /// 2ζω.
    #[value(name = "2zw")]
    TwoZetaOmega,
    /// The influence coefficients b, c (or cb).
    Influence,
}

/// `acoss identify`.
#[derive(Debug, Args)]
pub struct IdentifyArgs {
    /// Record: CSV with a time column, then columns named as the model's inputs and outputs
    /// (or a universal file of datasets 58, channels named on their first ID line).
    pub record: PathBuf,
    /// Start (identification) model: file or embedded id; its modes and values are the start.
    #[arg(long, value_name = "MODEL")]
    pub model: String,
    /// Filter.
    #[arg(long, value_enum, default_value = "none")]
    pub filter: FilterArg,
    /// Procedure.
    #[arg(long, value_enum, default_value = "all")]
    pub method: MethodArg,
    /// Identified modes (ids, comma-separated; default: all); the others are identified as
    /// fixed (their values stay).
    #[arg(long, value_delimiter = ',', value_name = "ID,…")]
    pub modes: Option<Vec<u32>>,
    /// Identified parameter kinds (default: all).
    #[arg(long, value_delimiter = ',', value_enum)]
    pub free: Option<Vec<FreeArg>>,
    /// Measurement-noise intensity R (default: the record's `# r0` comment if > 0, else
    /// estimated from the residuals; the filter needs it). Range: 1e-30 .. 1e30.
    #[arg(value_parser = crate::ranges::intensity, allow_negative_numbers = true, long, value_name = "INTENSITY")]
    pub r0: Option<f64>,
    /// Process-noise intensity the filter assumes (default: the record's `# w0` comment). Range: 0 or 1e-30 .. 1e30.
    #[arg(value_parser = crate::ranges::intensity_or_zero, allow_negative_numbers = true, long, value_name = "INTENSITY")]
    pub w0: Option<f64>,
    /// Before the two-step procedure, search each identified frequency over
    /// [ω/F, F·ω] of its start (a grid a quarter of the half-power width apart): for starts
    /// farther than a few half-power widths from the truth. Range: 1.001 .. 100.
    #[arg(value_parser = crate::ranges::scan_factor, allow_negative_numbers = true, long, value_name = "F")]
    pub scan: Option<f64>,
    /// With `--method add-one-mode`: modes closer than F times the bound of (5-40),
    /// |Δω|/ω < F·2ζ, are added together (0: strictly one at a time; default 10). Range: 0 .. 1000.
    #[arg(value_parser = crate::ranges::add_together, allow_negative_numbers = true, long, value_name = "F")]
    pub add_together: Option<f64>,
    /// A truth model to draw beside the start and the estimate (optional).
    #[arg(long, value_name = "MODEL")]
    pub truth: Option<String>,
    /// Outputs.
    #[command(flatten)]
    pub out: VerbOut,
}

/// Where a verb writes its files.
#[derive(Debug, Clone, Args)]
pub struct VerbOut {
    /// Output directory.
    #[arg(long, default_value = ".")]
    pub out: PathBuf,
    /// File stem of the outputs (default: the verb's name).
    #[arg(long, value_name = "STEM")]
    pub name: Option<String>,
}

/// A frequency grid.
#[derive(Debug, Clone, Args)]
pub struct GridArgs {
    /// Lowest frequency in rad/s (default: a decade below the lowest mode). Range: 1e-9 .. 1e9 rad/s.
    #[arg(value_parser = crate::ranges::omega, long = "omega-min", value_name = "RAD_PER_S", allow_negative_numbers = true)]
    pub omega_min: Option<f64>,
    /// Highest frequency in rad/s (default: a decade above the highest mode). Range: 1e-9 .. 1e9 rad/s.
    #[arg(value_parser = crate::ranges::omega, long = "omega-max", value_name = "RAD_PER_S", allow_negative_numbers = true)]
    pub omega_max: Option<f64>,
    /// Number of log-spaced frequencies (the mode frequencies are added exactly).
    #[arg(long, default_value_t = 2401, value_parser = clap::value_parser!(u32).range(16..=1_000_000))]
    pub points: u32,
}

/// `acoss sigma`.
#[derive(Debug, Args)]
pub struct SigmaArgs {
    /// Model file (TOML/JSON) or embedded id.
    pub model: String,
    /// Frequency grid.
    #[command(flatten)]
    pub grid: GridArgs,
    /// Outputs.
    #[command(flatten)]
    pub out: VerbOut,
}

/// `acoss bode`.
#[derive(Debug, Args)]
pub struct BodeArgs {
    /// Model file (TOML/JSON) or embedded id.
    pub model: String,
    /// Input channel: 1-based index or name.
    #[arg(long)]
    pub input: String,
    /// Output channel: 1-based index or name.
    #[arg(long)]
    pub output: String,
    /// Frequency grid.
    #[command(flatten)]
    pub grid: GridArgs,
    /// Outputs.
    #[command(flatten)]
    pub out: VerbOut,
}

/// `acoss pzmap`.
#[derive(Debug, Args)]
pub struct PzmapArgs {
    /// Model file (TOML/JSON) or embedded id.
    pub model: String,
    /// Controller file (state-space TOML/JSON, or MATLAB .mat with A, B, C, D; u = −Ky).
    #[arg(long, value_name = "FILE")]
    pub controller: Option<PathBuf>,
    /// Outputs.
    #[command(flatten)]
    pub out: VerbOut,
}

/// `acoss nyquist`.
#[derive(Debug, Args)]
pub struct NyquistArgs {
    /// Model file (TOML/JSON) or embedded id.
    pub model: String,
    /// Controller file (state-space TOML/JSON, or MATLAB .mat with A, B, C, D; u = −Ky).
    #[arg(long, value_name = "FILE")]
    pub controller: PathBuf,
    /// Multiply the controller by this factor. Range: magnitude 1e-6 .. 1e6.
    #[arg(value_parser = crate::ranges::gain_scale, long = "gain-scale", value_name = "FACTOR", allow_negative_numbers = true)]
    pub gain_scale: Option<f64>,
    /// Outputs.
    #[command(flatten)]
    pub out: VerbOut,
}

/// Views of `acoss lqg`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum LqgViewArg {
    /// σ of the truth (Fig. 6-5 kind).
    Truth,
    /// σ of the ROM (Fig. 6-6).
    Rom,
    /// σ(Ĝ⁻¹G − I) (Fig. 6-7).
    Perturbation,
    /// σ(HΦB) target loop (Fig. 6-8).
    Target,
    /// LQ loop (Fig. 6-9).
    Lq,
    /// LQG loop after recovery against the LQ loop (Fig. 6-10).
    Lqg,
    /// σ(K) (Fig. 6-17).
    Compensator,
    /// σ(I + KG) with the truth (Fig. 6-18).
    ReturnDifference,
    /// σ(I + (KĜ)⁻¹) with the perturbation (Fig. 6-19).
    InverseReturnDifference,
}

/// `acoss lqg`.
#[derive(Debug, Args)]
pub struct LqgArgs {
    /// Model file (TOML/JSON) or embedded id: the truth (square, position outputs).
    pub model: String,
    /// Desired loop bandwidth in rad/s (Section 6 Step 1; default 30). Range: 1e-4 .. 1e4 rad/s.
    #[arg(value_parser = crate::ranges::bandwidth, long, value_name = "RAD_PER_S", allow_negative_numbers = true)]
    pub bandwidth: Option<f64>,
    /// Recovery parameter q of the final design (default 1e9). Range: 1 .. 1e14.
    #[arg(value_parser = crate::ranges::q, long = "q", value_name = "Q", allow_negative_numbers = true)]
    pub q: Option<f64>,
    /// ROM frequency cutoff in rad/s (default 100). Range: 1e-9 .. 1e9 rad/s.
    #[arg(value_parser = crate::ranges::omega, long = "rom-cutoff", value_name = "RAD_PER_S", allow_negative_numbers = true)]
    pub rom_cutoff: Option<f64>,
    /// Drop modes whose peak gain is below this fraction of the largest (default 2e-4). Range: 0 .. 0.5.
    #[arg(value_parser = crate::ranges::fraction, long = "rom-tol", value_name = "FRACTION", allow_negative_numbers = true)]
    pub rom_tol: Option<f64>,
    /// What to plot.
    #[arg(long, value_enum, default_value_t = LqgViewArg::Lqg)]
    pub view: LqgViewArg,
    /// Write the compensator (state-space TOML, or MATLAB A, B, C, D when FILE ends in .mat; u = −Ky) to this file.
    #[arg(long = "save-controller", value_name = "FILE")]
    pub save_controller: Option<PathBuf>,
    /// Outputs.
    #[command(flatten)]
    pub out: VerbOut,
}

/// Identifiability method.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum IdentMethodArg {
    /// One mode at a time (Table 5-4), with measurement and process noise.
    Approximate,
    /// All modes coupled (Table 6-4), measurement noise, against the approximate errors.
    Exact,
}

/// `acoss identifiability`.
#[derive(Debug, Args)]
pub struct IdentifiabilityArgs {
    /// Model file (TOML/JSON) or embedded id.
    pub model: String,
    /// Analysis.
    #[arg(long, value_enum, default_value_t = IdentMethodArg::Approximate)]
    pub method: IdentMethodArg,
    /// The identification experiment.
    #[command(flatten)]
    pub noise: NoiseArgs,
    /// Outputs.
    #[command(flatten)]
    pub out: VerbOut,
}

/// The intensities and duration of an identification experiment (shared by
/// `identifiability` and `likelihood`).
#[derive(Debug, Clone, Args)]
pub struct ExperimentArgs {
    /// Identification time T_ID in seconds (default 300). Range: 1e-3 .. 1e7 s.
    #[arg(value_parser = crate::ranges::t_id, long = "t-id", value_name = "SECONDS", allow_negative_numbers = true)]
    pub t_id: Option<f64>,
    /// Test-signal intensity U0 (default: Table 3-2's U1 or U2). Range: 1e-30 .. 1e30.
    #[arg(value_parser = crate::ranges::intensity, long, value_name = "INTENSITY", allow_negative_numbers = true)]
    pub u0: Option<f64>,
    /// Measurement-noise intensity R0 (default: Table 3-2's R1, R2, R3). Range: 1e-30 .. 1e30.
    #[arg(value_parser = crate::ranges::intensity, long, value_name = "INTENSITY", allow_negative_numbers = true)]
    pub r0: Option<f64>,
    /// Truth process-noise intensity W0 (default 0.01 U0). Range: 0 or 1e-30 .. 1e30.
    #[arg(value_parser = crate::ranges::intensity_or_zero, long, value_name = "INTENSITY", allow_negative_numbers = true)]
    pub w0: Option<f64>,
}

/// The identification experiment's options.
#[derive(Debug, Clone, Args)]
pub struct NoiseArgs {
    /// Test signal (default ts1).
    #[arg(long = "test-signal", value_enum)]
    pub test_signal: Option<TestSignalArg>,
    /// Measurement type (default position).
    #[arg(long, value_enum)]
    pub output: Option<OutputArg>,
    /// Duration and intensities.
    #[command(flatten)]
    pub experiment: ExperimentArgs,
}

/// `acoss likelihood`.
#[derive(Debug, Args)]
pub struct LikelihoodArgs {
    /// Model file (TOML/JSON) or embedded id: the truth.
    pub model: String,
    /// The mode swept (default 9 if the model has it, else its first mode).
    #[arg(long, value_name = "ID")]
    pub mode: Option<u32>,
    /// Half-width of the ω sweep relative to the truth (default 0.015: ±1.5 %). Range: 1e-6 .. 0.5.
    #[arg(value_parser = crate::ranges::span, long = "omega-span", value_name = "FRACTION", default_value_t = 0.015)]
    pub omega_span: f64,
    /// ζ sweep from this factor of the truth's ζ. Range: 1e-3 .. 1e3.
    #[arg(value_parser = crate::ranges::factor, long = "zeta-min", value_name = "FACTOR", default_value_t = 0.6)]
    pub zeta_min: f64,
    /// … to this factor. Range: 1e-3 .. 1e3.
    #[arg(value_parser = crate::ranges::factor, long = "zeta-max", value_name = "FACTOR", default_value_t = 1.5)]
    pub zeta_max: f64,
    /// Grid points per axis.
    #[arg(long, default_value_t = 101, value_parser = clap::value_parser!(u32).range(3..=1001))]
    pub points: u32,
    /// Sample rate in Hz (default 200). Range: 1e-2 .. 1e6 Hz.
    #[arg(value_parser = crate::ranges::sample_rate, long = "sample-rate", value_name = "HZ", allow_negative_numbers = true)]
    pub sample_rate_hz: Option<f64>,
    /// Process-noise intensity assumed by the Kalman filter (0 = no filter; default W0). Range: 0 or 1e-30 .. 1e30.
    #[arg(value_parser = crate::ranges::intensity_or_zero, long = "w0-filter", value_name = "INTENSITY", allow_negative_numbers = true)]
    pub w0_filter: Option<f64>,
    /// Exact zero-order hold or the small-T forms (4-5a,b).
    #[arg(long, value_enum)]
    pub discretization: Option<DiscretizationArg>,
    /// Duration (for the predicted errors) and intensities.
    #[command(flatten)]
    pub experiment: ExperimentArgs,
    /// Outputs.
    #[command(flatten)]
    pub out: VerbOut,
}

/// `acoss era`.
#[derive(Debug, Args)]
pub struct EraArgs {
    /// CSV records (one per input or test), directories of them (every `*.csv`), or
    /// universal files with 58 time responses (one record per reference DOF).
    #[arg(required = true)]
    pub data: Vec<PathBuf>,
    /// Realisation order (even; default: the largest gap of the Hankel singular values).
    #[arg(long)]
    pub order: Option<usize>,
    /// Largest order tried (stabilisation diagram, automatic order).
    #[arg(long = "max-order", default_value_t = 40, value_parser = clap::value_parser!(u32).range(2..=400))]
    pub max_order: u32,
    /// Also write the identified modes as a universal file (one dataset 55 per mode: the
    /// shape at the channels, numbered 1.. in record order, frequency and damping ratio).
    #[arg(long = "save-uff", value_name = "FILE")]
    pub save_uff: Option<PathBuf>,
    /// Sample time in seconds, for records without a time column. Range: 1e-9 .. 1e6 s.
    #[arg(value_parser = crate::ranges::dt, long, value_name = "SECONDS", allow_negative_numbers = true)]
    pub dt: Option<f64>,
    /// Outputs.
    #[command(flatten)]
    pub out: VerbOut,
}

/// `acoss modes`.
#[derive(Debug, Args)]
pub struct ModesArgs {
    /// Structure file (schema acoss-structure-modes/1, see the README), or a universal file
    /// (.uff/.unv: geometry from 15/2411, 82, 2412; modes from 55/2414).
    pub structure: PathBuf,
    /// Also write the structure and its modes as a universal file (15, 82, 55).
    #[arg(long = "save-uff", value_name = "FILE")]
    pub save_uff: Option<PathBuf>,
    /// Outputs.
    #[command(flatten)]
    pub out: VerbOut,
}

/// `acoss list`.
#[derive(Debug, Args)]
pub struct ListArgs {
    /// Output format.
    #[arg(long, value_enum, default_value_t = ListFormat::Text)]
    pub format: ListFormat,
}

/// Formats of `acoss list`.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum ListFormat {
    /// Aligned text.
    Text,
    /// Markdown table (as in the README).
    Md,
}

/// `acoss run`.
#[derive(Debug, Args)]
pub struct RunArgs {
    /// Figure or table ids (see `acoss list`).
    #[arg(required = true)]
    pub ids: Vec<String>,
    /// Output directory.
    #[arg(long, default_value = "recordings")]
    pub out: PathBuf,
    /// Analysis options.
    #[command(flatten)]
    pub options: AnalysisOptions,
}

/// `acoss reproduce`.
#[derive(Debug, Args)]
pub struct ReproduceArgs {
    /// Output directory.
    #[arg(long, default_value = "recordings")]
    pub out: PathBuf,
    /// Only ids starting with this prefix (e.g. `fig-3`).
    #[arg(long)]
    pub only: Option<String>,
}

/// `acoss table`.
#[derive(Debug, Args)]
pub struct TableArgs {
    /// Table id (see `acoss list`).
    pub id: String,
    /// Output format.
    #[arg(long, value_enum, default_value_t = TableFormat::Md)]
    pub format: TableFormat,
    /// Analysis options.
    #[command(flatten)]
    pub options: AnalysisOptions,
}

/// Table formats.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum TableFormat {
    /// Markdown.
    Md,
    /// CSV.
    Csv,
}

/// `acoss model`.
#[derive(Debug, Args)]
pub struct ModelArgs {
    /// Model subcommand.
    #[command(subcommand)]
    pub command: ModelCommand,
}

/// Model subcommands.
#[derive(Debug, Subcommand)]
pub enum ModelCommand {
    /// Validate a model file (or an embedded model id) and print its modes.
    Show {
        /// Path to a .toml/.json model file, or an embedded id (acoss2-advanced, acoss2-baseline).
        file: String,
    },
    /// Build a modal model from a file's mode shapes (UFF 55/2414; OP4 lambda + phg, or kxx + mxx).
    ///
    /// Example: `acoss model import tests/fixtures/nastran/nas2cam.op4 --inputs 1,2,3 --outputs 1,2,3 --out nas2cam.toml`
    Import(ImportArgs),
    /// Write a seeded synthetic modal model (log-spaced modes, random b and c) as TOML.
    ///
    /// Example: `acoss model synthetic --modes 40 --inputs 4 --outputs 4 > m4x4.toml`
    Synthetic(SyntheticArgs),
}

/// `acoss model import`.
#[derive(Debug, Args)]
pub struct ImportArgs {
    /// A universal file with modes (55 or 2414) or an OP4 file (lambda + phg, or kxx + mxx).
    pub file: PathBuf,
    /// Modes to keep, 1-based in ascending frequency (`7-20`, or one number); default all.
    #[arg(long, value_name = "FIRST-LAST")]
    pub modes: Option<String>,
    /// Actuator DOFs: NODE:DIR (DIR x y z rx ry rz or 1-6) for UFF, matrix ROW (1-based) for OP4.
    #[arg(long, required = true, value_delimiter = ',', value_name = "DOF,…")]
    pub inputs: Vec<String>,
    /// Sensor DOFs as for --inputs, each optionally `:rate` or `:acceleration` (default displacement).
    #[arg(long, required = true, value_delimiter = ',', value_name = "DOF[:KIND],…")]
    pub outputs: Vec<String>,
    /// Damping ratio given to every mode (the files carry none). Range: 1e-12 .. 0.99.
    #[arg(value_parser = crate::ranges::zeta, long, default_value_t = 0.005)]
    pub damping: f64,
    /// Model name (default: the file's stem).
    #[arg(long)]
    pub name: Option<String>,
    /// The model file to write (TOML).
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,
}

/// `acoss verify`.
#[derive(Debug, Args)]
pub struct VerifyArgs {
    /// Output directory (default `recordings`).
    #[arg(default_value = "recordings")]
    pub dir: PathBuf,
}

/// `acoss inspect`.
#[derive(Debug, Args)]
pub struct InspectArgs {
    /// The file (.uff/.unv, .op4, .mat; otherwise told from its first bytes).
    pub file: PathBuf,
    /// Output format: a Markdown table, the JSON array of items, or (with --item) CSV.
    #[arg(long, value_enum, default_value_t = InspectFormat::Md)]
    pub format: InspectFormat,
    /// One item only: its 0-based position in the listing.
    #[arg(long, value_name = "K")]
    pub item: Option<usize>,
}

/// Formats of `acoss inspect`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum InspectFormat {
    /// Markdown.
    Md,
    /// JSON: one object per dataset or matrix, in file order.
    Json,
    /// CSV of one item (needs --item).
    Csv,
}

/// `acoss model synthetic`.
#[derive(Debug, Args)]
pub struct SyntheticArgs {
    /// Number of modes.
    #[arg(long, default_value_t = 20, value_parser = clap::value_parser!(u32).range(1..=100_000))]
    pub modes: u32,
    /// Number of inputs (actuators).
    #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u32).range(1..=1000))]
    pub inputs: u32,
    /// Number of outputs (sensors).
    #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u32).range(1..=1000))]
    pub outputs: u32,
    /// Lowest modal frequency in rad/s. Range: 1e-9 .. 1e9 rad/s.
    #[arg(value_parser = crate::ranges::omega, long = "omega-min", default_value_t = 1.0, value_name = "RAD_PER_S")]
    pub omega_min: f64,
    /// Highest modal frequency in rad/s. Range: 1e-9 .. 1e9 rad/s.
    #[arg(value_parser = crate::ranges::omega, long = "omega-max", default_value_t = 100.0, value_name = "RAD_PER_S")]
    pub omega_max: f64,
    /// Damping ratio of every mode. Range: 1e-12 .. 0.99.
    #[arg(value_parser = crate::ranges::zeta, long, default_value_t = 0.005)]
    pub zeta: f64,
    /// Seed of the random influence coefficients.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Write to this file instead of standard output.
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
}

/// `acoss ocm`.
#[derive(Debug, Args)]
pub struct OcmArgs {
    /// What to do.
    #[command(subcommand)]
    pub command: OcmCommand,
}

/// `acoss ocm` subcommands.
#[derive(Debug, Subcommand)]
pub enum OcmCommand {
    /// Identify the operator's parameters (Gauss–Newton on M_T, M_F or both) from a
    /// measured covariance and/or describing function; writes <name>.rrd, .png, .csv,
    /// .json and <name>-task.toml (the task file with the identified values).
    #[command(
        after_help = "Files:\n  --task       TOML, schema acoss-ocm-task/1 (see examples/ocm/ and the README)\n  --covariance n×n CSV in the task's state order χ = [y_c; x; u_p] (optional header of state names)\n  --sigma      n×n CSV of the standard deviations of those entries (default: 5 % of √(X_ii X_jj))\n  --describing-function  CSV omega_rad_per_s,gain,gain_sigma,phase_deg,phase_sigma_deg,remnant,remnant_sigma\n\nExample:\n  acoss ocm simulate --task examples/ocm/pursuit-k-s.toml --out ocm-data\n  acoss ocm identify --task examples/ocm/pursuit-k-s-start.toml --covariance ocm-data/covariance.csv --sigma ocm-data/sigma.csv --describing-function ocm-data/describing-function.csv --out ocm-demo"
    )]
    Identify(OcmIdentifyArgs),
    /// Simulate the operator of a task file in the loop (seeded runs) and write the
    /// statistics `ocm identify` reads: covariance.csv, sigma.csv (σ of the mean over the
    /// runs), describing-function.csv, experiment.json.
    #[command(
        after_help = "Example:\n  acoss ocm simulate --task examples/ocm/pursuit-k-s.toml --runs 20 --seed 1 --out ocm-data"
    )]
    Simulate(OcmSimulateArgs),
}

/// `acoss ocm identify`.
#[derive(Debug, Args)]
pub struct OcmIdentifyArgs {
    /// Task file (schema acoss-ocm-task/1): dynamics, observations, starting parameters and
    /// the parameters to identify.
    #[arg(long, value_name = "TASK.toml")]
    pub task: PathBuf,
    /// Measured covariance E{χχᵀ} (CSV).
    #[arg(long, value_name = "FILE.csv")]
    pub covariance: Option<PathBuf>,
    /// Standard deviations of the covariance entries (CSV, same shape).
    #[arg(long, value_name = "FILE.csv", requires = "covariance")]
    pub sigma: Option<PathBuf>,
    /// Measured effective describing function and remnant at the input frequencies (CSV).
    #[arg(long = "describing-function", value_name = "FILE.csv")]
    pub describing_function: Option<PathBuf>,
    /// Outputs.
    #[command(flatten)]
    pub out: VerbOut,
}

/// `acoss ocm simulate`.
#[derive(Debug, Args)]
pub struct OcmSimulateArgs {
    /// Task file (schema acoss-ocm-task/1); its [operator] section is the simulated operator.
    #[arg(long, value_name = "TASK.toml")]
    pub task: PathBuf,
    /// Number of runs (each gives a covariance and a describing function).
    #[arg(long, default_value_t = 20, value_parser = clap::value_parser!(u32).range(2..=1000))]
    pub runs: u32,
    /// Length of each record in seconds. Range: 10 .. 10000 s.
    #[arg(long = "record", default_value_t = 100.0, value_parser = crate::ranges::record_s, value_name = "SECONDS")]
    pub record_s: f64,
    /// Simulation step in seconds. Range: 1e-5 .. 0.05 s.
    #[arg(long, default_value_t = 0.0005, value_parser = crate::ranges::sim_dt, value_name = "SECONDS")]
    pub dt: f64,
    /// Seed of the random generator.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Output directory.
    #[arg(long, default_value = ".")]
    pub out: PathBuf,
}
