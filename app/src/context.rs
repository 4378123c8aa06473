//! What an analysis run needs: options from the command line and the model to use.

use crate::error::BadInput;
use acoss_analyses::model::{ModalModel, ModelFormat};
use anyhow::Context as _;
use clap::Args;
use std::path::PathBuf;

/// Options shared by every analysis (not all analyses use all of them).
#[derive(Debug, Clone, Default, Args)]
pub struct AnalysisOptions {
    /// Use this model file (TOML or JSON, see the README) instead of the embedded one.
    #[arg(long, value_name = "FILE")]
    pub model: Option<PathBuf>,
}

/// A model together with where it came from.
#[derive(Debug, Clone)]
pub struct LoadedModel {
    /// The validated model.
    pub model: ModalModel,
    /// `embedded:<id>` or the file path.
    pub source: String,
}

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

/// Loads a model file; every problem is a [`BadInput`] naming the file.
pub fn load_file(path: &std::path::Path) -> anyhow::Result<LoadedModel> {
    let shown = path.display().to_string();
    let text = match std::fs::read_to_string(path) {
        Ok(t) => t,
        Err(e) => return Err(BadInput(format!("{shown}: cannot read model file: {e}")).into()),
    };
    let format = ModelFormat::from_file_name(&shown);
    let model = ModalModel::parse(&text, format).map_err(|e| BadInput(format!("{shown}: {e}")))?;
    Ok(LoadedModel { model, source: shown })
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
}

impl Ctx {
    /// Builds the context, loading the `--model` file if given.
    pub fn new(options: AnalysisOptions) -> anyhow::Result<Self> {
        let model_override = match &options.model {
            Some(p) => Some(load_file(p)?),
            None => None,
        };
        Ok(Ctx {
            options,
            model_override,
        })
    }

    /// The model to use: the `--model` override or the embedded default.
    pub fn model_or(&self, default_id: &str) -> anyhow::Result<LoadedModel> {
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
}
