//! Command-line definitions (clap derive).

use crate::context::AnalysisOptions;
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
    /// Inspect model files.
    Model(ModelArgs),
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
}
