//! Blueprints (view layouts) written directly as blueprint-store archetypes.
//!
//! Rerun 0.36's high-level `rerun::blueprint` API cannot set view properties such as the
//! visual bounds of a 2-D view, and it gives every view a random id. This module logs the
//! same archetypes the SDK would (`ViewBlueprint`, `ViewContents`, `ContainerBlueprint`,
//! `ViewportBlueprint`, panel states) plus view properties, with ids derived from the
//! recording id, so a person opening the file sees the figure framed exactly, and the same
//! command writes the same blueprint.

use rerun::blueprint::components::{
    ActiveTab, ColumnShare, ContainerKind, GridColumns, IncludedContent, PanelState, QueryExpression, RootContainer,
    RowShare, ViewClass,
};
use rerun::external::re_log_types::{BlueprintActivationCommand, LogMsg};
use rerun::external::re_sdk_types::blueprint::archetypes::{
    ContainerBlueprint, PanelBlueprint, TimePanelBlueprint, ViewBlueprint, ViewContents, ViewportBlueprint,
    VisualBounds2D,
};
use rerun::external::re_sdk_types::datatypes::{Range1D, Range2D};
use rerun::{AsComponents, RecordingStream, RecordingStreamBuilder, SerializedComponentBatch};

/// A view class.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ViewKind {
    /// Spatial 2-D view.
    Spatial2D,
    /// Spatial 3-D view.
    Spatial3D,
    /// Markdown/text document.
    TextDocument,
    /// Time series plot.
    TimeSeries,
    /// Table of the data.
    Dataframe,
}

impl ViewKind {
    fn class(self) -> &'static str {
        match self {
            ViewKind::Spatial2D => "2D",
            ViewKind::Spatial3D => "3D",
            ViewKind::TextDocument => "TextDocument",
            ViewKind::TimeSeries => "TimeSeries",
            ViewKind::Dataframe => "Dataframe",
        }
    }
}

/// A view and its properties.
pub struct ViewSpec {
    /// Class.
    pub kind: ViewKind,
    /// Title shown in the tab.
    pub name: String,
    /// Space origin (entity path).
    pub origin: String,
    /// Visible region of a 2-D view: `(x_min, x_max, y_min, y_max)` in scene units.
    pub bounds_2d: Option<(f64, f64, f64, f64)>,
    /// Further view properties: (property name, serialized archetype).
    pub properties: Vec<(String, Vec<SerializedComponentBatch>)>,
}

impl ViewSpec {
    /// A view of `kind` showing everything below `origin`.
    pub fn new(kind: ViewKind, name: impl Into<String>, origin: impl Into<String>) -> Self {
        ViewSpec {
            kind,
            name: name.into(),
            origin: origin.into(),
            bounds_2d: None,
            properties: Vec::new(),
        }
    }

    /// Sets the visible region of a 2-D view.
    pub fn with_bounds_2d(mut self, x0: f64, x1: f64, y0: f64, y1: f64) -> Self {
        self.bounds_2d = Some((x0, x1, y0, y1));
        self
    }

    /// Adds a view property archetype (e.g. `ScalarAxis`, `TimeAxis`).
    pub fn with_property(mut self, name: &str, archetype: &dyn AsComponents) -> Self {
        self.properties
            .push((name.to_string(), archetype.as_serialized_batches()));
        self
    }
}

/// A layout node.
pub enum Node {
    /// A view.
    View(ViewSpec),
    /// A container.
    Container {
        /// Kind.
        kind: ContainerKind,
        /// Children.
        children: Vec<Node>,
        /// Column shares (horizontal/grid).
        col_shares: Vec<f32>,
        /// Row shares (vertical/grid).
        row_shares: Vec<f32>,
        /// Grid columns.
        grid_columns: Option<u32>,
        /// Active child of a tabs container.
        active: Option<usize>,
    },
}

impl Node {
    /// Horizontal container with column shares.
    pub fn horizontal(children: Vec<Node>, shares: Vec<f32>) -> Self {
        Node::Container {
            kind: ContainerKind::Horizontal,
            children,
            col_shares: shares,
            row_shares: vec![],
            grid_columns: None,
            active: None,
        }
    }
    /// Vertical container with row shares.
    pub fn vertical(children: Vec<Node>, shares: Vec<f32>) -> Self {
        Node::Container {
            kind: ContainerKind::Vertical,
            children,
            col_shares: vec![],
            row_shares: shares,
            grid_columns: None,
            active: None,
        }
    }
    /// Grid container.
    pub fn grid(children: Vec<Node>, columns: u32) -> Self {
        Node::Container {
            kind: ContainerKind::Grid,
            children,
            col_shares: vec![],
            row_shares: vec![],
            grid_columns: Some(columns),
            active: None,
        }
    }
    /// Tabs container showing the first tab.
    pub fn tabs(children: Vec<Node>) -> Self {
        Node::Container {
            kind: ContainerKind::Tabs,
            children,
            col_shares: vec![],
            row_shares: vec![],
            grid_columns: None,
            active: Some(0),
        }
    }
}

/// Time panel settings.
#[derive(Debug, Clone, Default)]
pub struct TimePanel {
    /// Expanded or collapsed.
    pub expanded: bool,
    /// Active timeline.
    pub timeline: Option<String>,
    /// Start playing (with loop) when opened.
    pub play_looping: bool,
    /// Open at the latest time (the last frame of an animation).
    pub follow_latest: bool,
}

/// A whole blueprint.
pub struct BlueprintSpec {
    /// Root layout.
    pub root: Node,
    /// Time panel.
    pub time_panel: TimePanel,
}

/// Deterministic UUID-formatted id from a seed string and a counter (FNV-1a).
fn uuid_for(seed: &str, k: u64) -> String {
    let mut h1: u64 = 0xcbf29ce484222325 ^ k.wrapping_mul(0x9E3779B97F4A7C15);
    let mut h2: u64 = 0x84222325cbf29ce4 ^ k;
    for b in seed.bytes() {
        h1 ^= b as u64;
        h1 = h1.wrapping_mul(0x100000001b3);
        h2 = (h2 ^ b as u64).wrapping_mul(0x100000001b3).rotate_left(13);
    }
    let a = h1.to_be_bytes();
    let mut c = h2.to_be_bytes();
    c[0] = (c[0] & 0x3f) | 0x80; // RFC 4122 variant
    let version = (a[6] & 0x0f) | 0x40; // "version 4" layout
    format!(
        "{:02x}{:02x}{:02x}{:02x}-{:02x}{:02x}-{:02x}{:02x}-{:02x}{:02x}-{:02x}{:02x}{:02x}{:02x}{:02x}{:02x}",
        a[0], a[1], a[2], a[3], a[4], a[5], version, a[7], c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7]
    )
}

struct Writer<'a> {
    rec: &'a RecordingStream,
    seed: &'a str,
    counter: u64,
}

impl Writer<'_> {
    fn next_id(&mut self) -> String {
        self.counter += 1;
        uuid_for(self.seed, self.counter)
    }

    fn log_node(&mut self, node: &Node) -> rerun::RecordingStreamResult<String> {
        match node {
            Node::View(v) => {
                let id = self.next_id();
                let path = format!("view/{id}");
                self.rec.log(
                    format!("{path}/ViewContents"),
                    &ViewContents::new([QueryExpression("$origin/**".into())]),
                )?;
                let arch = ViewBlueprint::new(ViewClass(v.kind.class().into()))
                    .with_display_name(v.name.clone())
                    .with_space_origin(v.origin.clone());
                self.rec.log(path.clone(), &arch)?;
                if let Some((x0, x1, y0, y1)) = v.bounds_2d {
                    let vb = VisualBounds2D::new(Range2D {
                        x_range: Range1D([x0, x1]),
                        y_range: Range1D([y0, y1]),
                    });
                    self.rec.log(format!("{path}/VisualBounds2D"), &vb)?;
                }
                for (name, batches) in &v.properties {
                    self.rec
                        .log_serialized_batches(format!("{path}/{name}"), false, batches.iter().cloned())?;
                }
                Ok(path)
            }
            Node::Container {
                kind,
                children,
                col_shares,
                row_shares,
                grid_columns,
                active,
            } => {
                let mut child_paths = Vec::new();
                for c in children {
                    child_paths.push(self.log_node(c)?);
                }
                let id = self.next_id();
                let mut arch = ContainerBlueprint::new(*kind)
                    .with_contents(child_paths.iter().map(|p| IncludedContent(p.as_str().into())));
                if !col_shares.is_empty() {
                    arch = arch.with_col_shares(col_shares.iter().map(|&s| ColumnShare(s.into())));
                }
                if !row_shares.is_empty() {
                    arch = arch.with_row_shares(row_shares.iter().map(|&s| RowShare(s.into())));
                }
                if let Some(g) = grid_columns {
                    arch = arch.with_grid_columns(GridColumns((*g).into()));
                }
                if let Some(a) = active.and_then(|k| child_paths.get(k)) {
                    arch = arch.with_active_tab(ActiveTab(a.as_str().into()));
                }
                let path = format!("container/{id}");
                self.rec.log(path.clone(), &arch)?;
                Ok(path)
            }
        }
    }
}

/// Logs the blueprint into a separate blueprint store and sends it with `rec`, active and
/// default. `seed` makes the view/container ids deterministic (use the recording id).
pub fn send(rec: &RecordingStream, seed: &str, spec: &BlueprintSpec) -> Result<(), String> {
    send_inner(rec, seed, spec).map_err(|e| e.to_string())?
}

fn send_inner(
    rec: &RecordingStream,
    seed: &str,
    spec: &BlueprintSpec,
) -> rerun::RecordingStreamResult<Result<(), String>> {
    let (bp, storage) = RecordingStreamBuilder::new("acoss")
        .recording_id(format!("{seed}-blueprint"))
        .blueprint()
        .memory()?;
    bp.set_time_sequence("blueprint", 0);
    let mut w = Writer {
        rec: &bp,
        seed,
        counter: 0,
    };
    let root_path_or_id = w.log_node(&spec.root)?;
    // The root must be a container; wrap a lone view in tabs.
    let root_id = match &spec.root {
        Node::Container { .. } => root_path_or_id.trim_start_matches("container/").to_string(),
        Node::View(_) => {
            let id = w.next_id();
            bp.log(
                format!("container/{id}"),
                &ContainerBlueprint::new(ContainerKind::Tabs)
                    .with_contents([IncludedContent(root_path_or_id.as_str().into())]),
            )?;
            id
        }
    };
    let uuid = match uuid::Uuid::parse_str(&root_id) {
        Ok(u) => u,
        Err(e) => return Ok(Err(format!("container id {root_id}: {e}"))),
    };
    bp.log(
        "viewport",
        &ViewportBlueprint::new()
            .with_root_container(RootContainer(uuid.into()))
            .with_auto_layout(false)
            .with_auto_views(false),
    )?;
    let collapsed = PanelState::Collapsed;
    bp.log("blueprint_panel", &PanelBlueprint::new().with_state(collapsed))?;
    bp.log("selection_panel", &PanelBlueprint::new().with_state(collapsed))?;
    let mut tp = TimePanelBlueprint::new().with_state(if spec.time_panel.expanded {
        PanelState::Expanded
    } else {
        collapsed
    });
    if let Some(t) = &spec.time_panel.timeline {
        tp = tp.with_timeline(rerun::blueprint::components::TimelineName(t.as_str().into()));
    }
    if spec.time_panel.follow_latest && !spec.time_panel.play_looping {
        tp = tp.with_play_state(rerun::blueprint::components::PlayState::Following);
    }
    if spec.time_panel.play_looping {
        tp = tp
            .with_play_state(rerun::blueprint::components::PlayState::Playing)
            .with_loop_mode(rerun::blueprint::components::LoopMode::All);
    }
    bp.log("time_panel", &tp)?;
    let msgs = storage.take();
    let Some(blueprint_id) = msgs.iter().find_map(|m| match m {
        LogMsg::SetStoreInfo(info) => Some(info.info.store_id.clone()),
        _ => None,
    }) else {
        return Ok(Err("blueprint stream has no store info".into()));
    };
    rec.send_blueprint(
        msgs,
        BlueprintActivationCommand {
            blueprint_id,
            make_active: true,
            make_default: true,
        },
    );
    Ok(Ok(()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ids_are_deterministic_uuids() {
        let a = uuid_for("fig-3-8", 1);
        assert_eq!(a, uuid_for("fig-3-8", 1));
        assert_ne!(a, uuid_for("fig-3-8", 2));
        assert_ne!(a, uuid_for("fig-3-9", 1));
        assert!(uuid::Uuid::parse_str(&a).is_ok(), "{a}");
    }
}
