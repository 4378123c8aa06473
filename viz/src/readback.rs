//! Reads a recording back with the Rerun SDK's own decoder: which stores (recording,
//! blueprint) it holds and which entities with which components — what a viewer will see.

use rerun::log::{Chunk, LogMsg};
use std::collections::{BTreeMap, BTreeSet};

/// What a `.rrd` contains.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RrdSummary {
    /// Number of recording stores.
    pub recordings: usize,
    /// Number of blueprint stores.
    pub blueprints: usize,
    /// Recording entities → component names.
    pub entities: BTreeMap<String, BTreeSet<String>>,
    /// Blueprint entities → component names.
    pub blueprint_entities: BTreeMap<String, BTreeSet<String>>,
    /// Whether a blueprint activation command is present.
    pub blueprint_activated: bool,
}

/// Decodes `.rrd` bytes.
pub fn summarize(bytes: &[u8]) -> Result<RrdSummary, String> {
    let decoder = re_log_encoding::DecoderApp::decode_eager(std::io::Cursor::new(bytes)).map_err(|e| e.to_string())?;
    let mut s = RrdSummary::default();
    let mut stores = BTreeSet::new();
    for msg in decoder {
        let msg = msg.map_err(|e| e.to_string())?;
        match &msg {
            LogMsg::SetStoreInfo(info) => {
                let id = info.info.store_id.clone();
                if stores.insert(format!("{id:?}")) {
                    match id.kind() {
                        rerun::StoreKind::Recording => s.recordings += 1,
                        rerun::StoreKind::Blueprint => s.blueprints += 1,
                    }
                }
            }
            LogMsg::ArrowMsg(store_id, arrow) => {
                let chunk = Chunk::from_arrow_msg(arrow).map_err(|e| e.to_string())?;
                let target = match store_id.kind() {
                    rerun::StoreKind::Recording => &mut s.entities,
                    rerun::StoreKind::Blueprint => &mut s.blueprint_entities,
                };
                let comps = target.entry(chunk.entity_path().to_string()).or_default();
                for c in chunk.components().component_descriptors() {
                    comps.insert(c.display_name().to_string());
                }
            }
            LogMsg::BlueprintActivationCommand(_) => s.blueprint_activated = true,
        }
    }
    Ok(s)
}
