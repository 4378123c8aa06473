//! The figure description both renderers draw: views laid out in rows, each a list of
//! styled, placed items. Built once from the study's plot data ([`crate::build`]); the
//! recording ([`crate::rrd`]) and the PNG ([`crate::png`]) only translate it, so they
//! show the same curves, ticks, labels, stacking order and aspect.
//!
//! A 2-D view has two coordinate systems:
//! * **data** — the data's own units (ω or log₁₀ ω, dB, Re s, Im s, …). Curves, points,
//!   grids, bands and heat maps are given in data coordinates; the recording logs them so,
//!   under a transform, and hovering reads real values.
//! * **frame** — y-down units of one UI point at the reference window (see
//!   [`REF_FIGURE_W`]): the plot area is `[0, W] × [0, H]`, tick labels, titles and the
//!   legend sit in the margins around it. [`Affine`] maps data to frame.

use crate::place::{Placed, Rect};
use crate::style::Rgba;
use crate::table::DataTable;

/// Width of the figure area (frame units) at the reference 1600 × 1000 viewer window:
/// the viewport minus the text column and separators.
pub const REF_FIGURE_W: f32 = 1600.0;
/// Height of the figure area at the reference window (time panel collapsed).
pub const REF_FIGURE_H: f32 = 940.0;
/// Height lost to the expanded time panel.
pub const REF_TIME_PANEL_H: f32 = 250.0;
/// Height of a view's tab bar.
pub const REF_TAB_H: f32 = 24.0;

/// A point in data coordinates.
pub type P2 = [f64; 2];

/// `frame = (ax + bx·x, ay + by·y)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Affine {
    /// x offset.
    pub ax: f64,
    /// x scale.
    pub bx: f64,
    /// y offset.
    pub ay: f64,
    /// y scale (negative: data y up, frame y down).
    pub by: f64,
}

impl Affine {
    /// The map taking `[x0, x1] × [y0, y1]` onto the plot area `[0, w] × [0, h]` (y up).
    pub fn onto(x: (f64, f64), y: (f64, f64), w: f32, h: f32) -> Self {
        let bx = w as f64 / (x.1 - x.0);
        let by = -(h as f64) / (y.1 - y.0);
        Affine {
            ax: -bx * x.0,
            bx,
            ay: -by * y.1,
            by,
        }
    }

    /// Frame coordinates of a data point.
    pub fn apply(&self, p: P2) -> [f32; 2] {
        [(self.ax + self.bx * p[0]) as f32, (self.ay + self.by * p[1]) as f32]
    }

    /// Data coordinates of a frame point.
    pub fn invert(&self, q: [f32; 2]) -> P2 {
        [(q[0] as f64 - self.ax) / self.bx, (q[1] as f64 - self.ay) / self.by]
    }
}

/// An item in data coordinates.
#[derive(Debug, Clone, PartialEq)]
pub enum DataItem {
    /// Polylines (already clipped to the plot area and split into dashes).
    Lines {
        /// Entity leaf name.
        leaf: String,
        /// Pieces.
        strips: Vec<Vec<P2>>,
        /// Colour.
        color: Rgba,
        /// Width in frame units.
        width: f32,
        /// Draw order (higher on top).
        order: f32,
    },
    /// Points with hover texts.
    Points {
        /// Entity leaf name.
        leaf: String,
        /// Positions.
        points: Vec<P2>,
        /// One colour, or one per point.
        colors: Vec<Rgba>,
        /// Radius in frame units.
        radius: f32,
        /// Hover text per point (may be empty).
        hover: Vec<String>,
        /// Draw order.
        order: f32,
    },
    /// A filled rectangle (a shaded band).
    Fill {
        /// Entity leaf name.
        leaf: String,
        /// `[x0, x1]` in data coordinates.
        x: (f64, f64),
        /// `[y0, y1]` in data coordinates.
        y: (f64, f64),
        /// Colour (translucent).
        color: Rgba,
        /// Draw order.
        order: f32,
    },
    /// A scalar field on a grid of cells: a heat map whose values can be read.
    Field {
        /// Entity leaf name.
        leaf: String,
        /// Cells across.
        nx: usize,
        /// Cells up.
        ny: usize,
        /// Values row by row, the first row at the *largest* y.
        values: Vec<f32>,
        /// Extent `(x0, x1)` of the cells in data coordinates.
        x: (f64, f64),
        /// Extent `(y0, y1)`.
        y: (f64, f64),
        /// Values mapped onto the colour map from `range.0` (dark) to `range.1` (bright).
        range: (f64, f64),
        /// Draw order.
        order: f32,
    },
}

impl DataItem {
    /// Draw order of the item.
    pub fn order(&self) -> f32 {
        match self {
            DataItem::Lines { order, .. }
            | DataItem::Points { order, .. }
            | DataItem::Fill { order, .. }
            | DataItem::Field { order, .. } => *order,
        }
    }
}

/// An item in frame coordinates.
#[derive(Debug, Clone, PartialEq)]
pub enum FrameItem {
    /// Polylines (frame box, legend samples, leader lines).
    Lines {
        /// Entity leaf name.
        leaf: String,
        /// Pieces.
        strips: Vec<Vec<[f32; 2]>>,
        /// Colour.
        color: Rgba,
        /// Width.
        width: f32,
        /// Draw order.
        order: f32,
    },
    /// Text labels anchored at the top centre.
    Labels {
        /// Entity leaf name.
        leaf: String,
        /// Placed labels.
        labels: Vec<Placed>,
        /// Text colour in the PNG (the viewer draws every label on its own dark box).
        ink: Rgba,
        /// Draw order.
        order: f32,
    },
    /// Dots in frame coordinates (legend glyphs).
    Dots {
        /// Entity leaf name.
        leaf: String,
        /// Positions.
        points: Vec<[f32; 2]>,
        /// Colours (one or per point).
        colors: Vec<Rgba>,
        /// Radius.
        radius: f32,
        /// Draw order.
        order: f32,
    },
    /// A colour bar: the colour map over `rect`, bottom = `range.0`, top = `range.1`.
    ColorBar {
        /// Entity leaf name.
        leaf: String,
        /// Where.
        rect: Rect,
        /// Value range.
        range: (f64, f64),
    },
}

/// A time history as the recording shows it: scalar series on a timeline.
#[derive(Debug, Clone, PartialEq)]
pub struct SeriesView {
    /// Timeline name (`time` in seconds, or a sequence).
    pub timeline: String,
    /// Whether the timeline is time in seconds (else an integer sequence).
    pub seconds: bool,
    /// The curves.
    pub curves: Vec<SeriesCurve>,
    /// Visible y range.
    pub y_range: (f64, f64),
    /// Visible time range (seconds, or sequence values).
    pub t_range: (f64, f64),
}

/// One scalar series.
#[derive(Debug, Clone, PartialEq)]
pub struct SeriesCurve {
    /// Entity leaf.
    pub leaf: String,
    /// Legend name.
    pub name: String,
    /// Colour.
    pub color: Rgba,
    /// Width.
    pub width: f32,
    /// Times (or sequence values).
    pub t: Vec<f64>,
    /// Values.
    pub y: Vec<f64>,
}

/// Frames of an animation in a 2-D view.
#[derive(Debug, Clone, PartialEq)]
pub struct Animation2D {
    /// Sequence timeline.
    pub timeline: String,
    /// `(index, caption, items)`; static renderings show the last frame.
    pub frames: Vec<(i64, Placed, Vec<DataItem>)>,
}

/// A 2-D view.
#[derive(Debug, Clone, PartialEq)]
pub struct Plot2D {
    /// Entity root (readable ASCII, unique in the figure).
    pub slug: String,
    /// Tab title.
    pub title: String,
    /// Visible region in frame units (the whole cell).
    pub bounds: Rect,
    /// The plot area `[0, W] × [0, H]`.
    pub plot: Rect,
    /// Data → frame.
    pub map: Affine,
    /// Items in data coordinates.
    pub data: Vec<DataItem>,
    /// Items in frame coordinates.
    pub frame: Vec<FrameItem>,
    /// When set, the recording shows these series in a time-series view instead of the
    /// drawn plot (the PNG draws the plot).
    pub series: Option<SeriesView>,
    /// Animated items.
    pub animation: Option<Animation2D>,
}

/// An item of a 3-D view.
#[derive(Debug, Clone, PartialEq)]
pub enum Item3D {
    /// Polylines.
    Lines {
        /// Entity leaf.
        leaf: String,
        /// Pieces.
        strips: Vec<Vec<[f32; 3]>>,
        /// Colour.
        color: Rgba,
        /// Width (UI points).
        width: f32,
    },
    /// Points.
    Points {
        /// Entity leaf.
        leaf: String,
        /// Positions.
        points: Vec<[f32; 3]>,
        /// Colours (one or per point).
        colors: Vec<Rgba>,
        /// Radius (UI points).
        radius: f32,
        /// Labels.
        labels: Vec<String>,
        /// Show labels (else on hover).
        show_labels: bool,
    },
    /// Boxes.
    Boxes {
        /// Entity leaf.
        leaf: String,
        /// Centres.
        centers: Vec<[f32; 3]>,
        /// Half sizes.
        half_sizes: Vec<[f32; 3]>,
        /// Labels.
        labels: Vec<String>,
        /// Colour.
        color: Rgba,
    },
    /// A triangle mesh with vertex colours.
    Mesh {
        /// Entity leaf.
        leaf: String,
        /// Vertices.
        positions: Vec<[f32; 3]>,
        /// Vertex colours.
        colors: Vec<Rgba>,
        /// Triangles.
        triangles: Vec<[u32; 3]>,
    },
}

/// A camera looking at a 3-D view.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Eye {
    /// Eye position.
    pub position: [f32; 3],
    /// Look-at point.
    pub target: [f32; 3],
    /// Up direction.
    pub up: [f32; 3],
}

/// Timeline name and `(index, items)` frames of a 3-D animation.
pub type Animation3D = (String, Vec<(i64, Vec<Item3D>)>);

/// A 3-D view.
#[derive(Debug, Clone, PartialEq)]
pub struct Space3D {
    /// Entity root.
    pub slug: String,
    /// Tab title.
    pub title: String,
    /// Camera.
    pub eye: Eye,
    /// Static items.
    pub statics: Vec<Item3D>,
    /// Animation: timeline and `(index, items)` frames.
    pub animation: Option<Animation3D>,
    /// Which animation frame the PNG shows.
    pub png_frame: usize,
}

/// A view of the figure.
#[derive(Debug, Clone, PartialEq)]
pub enum View {
    /// 2-D.
    Plot(Box<Plot2D>),
    /// 3-D.
    Space(Box<Space3D>),
}

impl View {
    /// The entity root.
    pub fn slug(&self) -> &str {
        match self {
            View::Plot(p) => &p.slug,
            View::Space(s) => &s.slug,
        }
    }
}

/// A row of the layout: views side by side, with a relative height.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// Indices into [`Scene::views`].
    pub views: Vec<usize>,
    /// Relative height.
    pub share: f32,
}

/// The time panel.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TimePanel {
    /// Active timeline.
    pub timeline: Option<String>,
    /// Expanded.
    pub expanded: bool,
    /// Loop playback from the start.
    pub play: bool,
    /// Open at the last frame.
    pub follow: bool,
}

/// A whole figure.
#[derive(Debug, Clone, PartialEq)]
pub struct Scene {
    /// Id (file stem).
    pub id: String,
    /// Title.
    pub title: String,
    /// Markdown of the text panel.
    pub about_md: String,
    /// Share of the window width given to the text panel (0..1).
    pub text_share: f32,
    /// Views.
    pub views: Vec<View>,
    /// Layout.
    pub rows: Vec<Row>,
    /// The data table (the CSV, also logged in the recording).
    pub table: DataTable,
    /// Time panel.
    pub time: TimePanel,
}
