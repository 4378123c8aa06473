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
    /// Timelines of the recording store.
    pub timelines: BTreeSet<String>,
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
                if store_id.kind() == rerun::StoreKind::Recording {
                    for t in chunk.timelines().keys() {
                        s.timelines.insert(t.as_str().to_string());
                    }
                }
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

/// A column of a table read back from a recording.
#[derive(Debug, Clone, PartialEq)]
pub enum TableColumn {
    /// Numbers (`None` = a gap).
    Num(Vec<Option<f64>>),
    /// Text.
    Text(Vec<String>),
}

fn decode(bytes: &[u8]) -> Result<Vec<Chunk>, String> {
    let decoder = re_log_encoding::DecoderApp::decode_eager(std::io::Cursor::new(bytes)).map_err(|e| e.to_string())?;
    let mut out = Vec::new();
    for msg in decoder {
        if let LogMsg::ArrowMsg(store_id, arrow) = msg.map_err(|e| e.to_string())?
            && store_id.kind() == rerun::StoreKind::Recording
        {
            out.push(Chunk::from_arrow_msg(&arrow).map_err(|e| e.to_string())?);
        }
    }
    Ok(out)
}

/// The columns logged at `entity` on the `row` timeline, in row order (the data table of
/// a figure: `table(bytes, "/table")`). Columns come in the store's order (by name); the
/// blueprint's Data tab shows them in the CSV's order.
pub fn table(bytes: &[u8], entity: &str) -> Result<Vec<(String, TableColumn)>, String> {
    use rerun::external::arrow::array::{Array, Float64Array, StringArray};
    let mut cols: BTreeMap<String, Vec<(i64, TableColumn)>> = BTreeMap::new();
    let mut order: Vec<String> = Vec::new();
    for chunk in decode(bytes)? {
        if chunk.entity_path().to_string() != entity {
            continue;
        }
        let Some(rows) = chunk
            .timelines()
            .iter()
            .find(|(k, _)| k.as_str() == crate::rrd::ROW_TIMELINE)
        else {
            continue;
        };
        let times = rows.1.times_raw().to_vec();
        for d in chunk.components().component_descriptors() {
            let name = d.component.as_str().to_string();
            let Some(list) = chunk.components().get_array(d.component) else {
                continue;
            };
            if !order.contains(&name) {
                order.push(name.clone());
            }
            for (r, &t) in times.iter().enumerate() {
                let v = list.value(r);
                let cell = if let Some(f) = v.as_any().downcast_ref::<Float64Array>() {
                    TableColumn::Num(vec![if f.is_empty() || f.is_null(0) {
                        None
                    } else {
                        Some(f.value(0))
                    }])
                } else if let Some(s) = v.as_any().downcast_ref::<StringArray>() {
                    TableColumn::Text(vec![if s.is_empty() {
                        String::new()
                    } else {
                        s.value(0).to_string()
                    }])
                } else {
                    return Err(format!(
                        "{entity}: column {name} has an unexpected type {:?}",
                        v.data_type()
                    ));
                };
                cols.entry(name.clone()).or_default().push((t, cell));
            }
        }
    }
    let mut out = Vec::new();
    for name in order {
        let mut v = cols.remove(&name).unwrap_or_default();
        v.sort_by_key(|(t, _)| *t);
        let col = match v.first().map(|x| &x.1) {
            Some(TableColumn::Text(_)) => TableColumn::Text(
                v.into_iter()
                    .flat_map(|(_, c)| match c {
                        TableColumn::Text(s) => s,
                        TableColumn::Num(_) => vec![],
                    })
                    .collect(),
            ),
            _ => TableColumn::Num(
                v.into_iter()
                    .flat_map(|(_, c)| match c {
                        TableColumn::Num(n) => n,
                        TableColumn::Text(_) => vec![],
                    })
                    .collect(),
            ),
        };
        out.push((name, col));
    }
    Ok(out)
}

/// A position and its label.
pub type LabelledPoint = ([f32; 2], Option<String>);

/// Every 2-D position logged at `entity` (static or on any timeline), with its label if
/// it has one.
pub fn points2d(bytes: &[u8], entity: &str) -> Result<Vec<LabelledPoint>, String> {
    use rerun::external::arrow::array::{Array, FixedSizeListArray, Float32Array, StringArray};
    let mut out = Vec::new();
    for chunk in decode(bytes)? {
        if chunk.entity_path().to_string() != entity {
            continue;
        }
        let comps = chunk.components();
        let pos = comps
            .component_descriptors()
            .find(|d| d.component.as_str().ends_with(":positions"))
            .map(|d| d.component);
        let lab = comps
            .component_descriptors()
            .find(|d| d.component.as_str().ends_with(":labels"))
            .map(|d| d.component);
        let Some(pos) = pos.and_then(|c| comps.get_array(c)) else {
            continue;
        };
        let labels = lab.and_then(|c| comps.get_array(c));
        for r in 0..pos.len() {
            let v = pos.value(r);
            let Some(fl) = v.as_any().downcast_ref::<FixedSizeListArray>() else {
                return Err(format!("{entity}: positions are not fixed-size lists"));
            };
            let vals = fl.values();
            let Some(f) = vals.as_any().downcast_ref::<Float32Array>() else {
                return Err(format!("{entity}: positions are not f32"));
            };
            let lr = labels.map(|l| l.value(r));
            for i in 0..fl.len() {
                let label = lr
                    .as_ref()
                    .and_then(|a| {
                        a.as_any()
                            .downcast_ref::<StringArray>()
                            .map(|s| (i < s.len()).then(|| s.value(i).to_string()))
                    })
                    .flatten();
                out.push(([f.value(2 * i), f.value(2 * i + 1)], label));
            }
        }
    }
    Ok(out)
}

/// Every text a recording shows: labels, text documents, series names, view titles — what
/// the viewer draws with its fonts.
pub fn texts(bytes: &[u8]) -> Result<Vec<String>, String> {
    use rerun::external::arrow::array::{Array, StringArray};
    let decoder = re_log_encoding::DecoderApp::decode_eager(std::io::Cursor::new(bytes)).map_err(|e| e.to_string())?;
    let mut out = Vec::new();
    for msg in decoder {
        if let LogMsg::ArrowMsg(_, arrow) = msg.map_err(|e| e.to_string())? {
            let chunk = Chunk::from_arrow_msg(&arrow).map_err(|e| e.to_string())?;
            for list in chunk.components().list_arrays() {
                let values = list.values();
                if let Some(s) = values.as_any().downcast_ref::<StringArray>() {
                    for i in 0..s.len() {
                        if !s.is_null(i) {
                            out.push(s.value(i).to_string());
                        }
                    }
                }
            }
        }
    }
    Ok(out)
}
