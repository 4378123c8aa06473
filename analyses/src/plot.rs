//! What a study plots, in the data's own units: named series, the quantities on the axes
//! and the role each series plays (a result, a reference line, a bound, a measurement).
//!
//! These are plain results, like python-control's `FrequencyResponseData` or
//! `TimeResponseData`: a study computes them and `acoss-viz` draws them. Presentation —
//! colours, ranges, ticks, label placement, layout — is not decided here; the few fields
//! named `*_hint` are the study's wishes (e.g. "show this window of the s-plane") that a
//! renderer may refine.
//!
//! Every series carries a `csv` name (ASCII, units in the name: `omega_rad_per_s`,
//! `sigma_1_db`), which becomes its column in the figure's CSV and in the recording's data
//! table; the human-readable `name`/`label` strings use the notation of the source
//! documents.

use serde::Serialize;

/// A physical quantity on an axis.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Quantity {
    /// What it is, e.g. `frequency ω`.
    pub label: String,
    /// Its unit, e.g. `rad/s` (empty for dimensionless).
    pub unit: String,
    /// CSV column name with the unit in it, e.g. `omega_rad_per_s`.
    pub csv: String,
}

impl Quantity {
    /// A quantity.
    pub fn new(label: impl Into<String>, unit: impl Into<String>, csv: impl Into<String>) -> Self {
        Quantity {
            label: label.into(),
            unit: unit.into(),
            csv: csv.into(),
        }
    }

    /// The angular frequency axis of every Bode-like figure.
    pub fn omega() -> Self {
        Quantity::new("frequency ω", "rad/s", "omega_rad_per_s")
    }

    /// Time in seconds.
    pub fn time_s() -> Self {
        Quantity::new("time t", "s", "t_s")
    }

    /// "label (unit)", or the label alone.
    pub fn title(&self) -> String {
        if self.unit.is_empty() {
            self.label.clone()
        } else {
            format!("{} ({})", self.label, self.unit)
        }
    }
}

/// Axis scale.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Scale {
    /// Linear.
    Linear,
    /// Base-10 logarithmic (values must be positive).
    Log10,
}

/// How a series is emphasised; the renderer turns it into a colour and a line style.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Tone {
    /// The k-th result series (σ₁, σ₂, … or channel k).
    Series(usize),
    /// The k-th reference line (noise floors, limits, a target loop).
    Reference(usize),
    /// De-emphasised context (every iteration, the undeformed shape).
    Muted,
    /// Black ink (the origin, a critical point).
    Ink,
    /// Attention (a violated condition, the closest approach).
    Alert,
}

/// Line pattern.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Dash {
    /// Continuous.
    Solid,
    /// Long dashes (the report: Test Signal 1).
    Dashed,
    /// Dots.
    Dotted,
    /// Dash-dot (the report: Test Signal 2, "broken lines").
    DashDot,
}

/// A curve on a line panel: one value per x sample (NaN = gap).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Curve {
    /// Legend name, e.g. `σ₁(G)`.
    pub name: String,
    /// CSV column, e.g. `sigma_1_db`.
    pub csv: String,
    /// Emphasis.
    pub tone: Tone,
    /// Pattern.
    pub dash: Dash,
    /// Values in the panel's y quantity.
    pub y: Vec<f64>,
}

impl Curve {
    /// A solid result curve of tone `Series(k)`.
    pub fn series(k: usize, name: impl Into<String>, csv: impl Into<String>, y: Vec<f64>) -> Self {
        Curve {
            name: name.into(),
            csv: csv.into(),
            tone: Tone::Series(k),
            dash: Dash::Solid,
            y,
        }
    }

    /// A reference curve of tone `Reference(k)`, dashed, dotted or dash-dot in turn.
    pub fn reference(k: usize, name: impl Into<String>, csv: impl Into<String>, y: Vec<f64>) -> Self {
        Curve {
            name: name.into(),
            csv: csv.into(),
            tone: Tone::Reference(k),
            dash: [Dash::Dashed, Dash::Dotted, Dash::DashDot][k % 3],
            y,
        }
    }

    /// The same curve with another pattern.
    pub fn with_dash(mut self, dash: Dash) -> Self {
        self.dash = dash;
        self
    }
}

/// A labelled point: a mode peak, a minimum, a crossover.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Mark {
    /// x in the plot's x quantity.
    pub x: f64,
    /// y in the panel's y quantity.
    pub y: f64,
    /// Short text shown next to the point (e.g. the mode number); may be empty.
    pub label: String,
    /// The full value with units, shown on hover (e.g. `mode 9: ω = 1.9936 rad/s, ζ = 0.005`).
    pub hover: String,
}

/// A reference value drawn as a line across the panel (vertical for x, horizontal for y).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Guide {
    /// Position in the axis quantity.
    pub at: f64,
    /// Label, e.g. `ω_b = 30 rad/s`.
    pub label: String,
}

/// An interval of x shaded across the panel (e.g. where a condition is violated).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Band {
    /// Lower end (x quantity).
    pub from: f64,
    /// Upper end.
    pub to: f64,
    /// Label.
    pub label: String,
}

/// One panel of a line plot: a y quantity and its curves.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LinePanel {
    /// Short ASCII name (entity path, CSV prefix).
    pub name: String,
    /// Title above the panel.
    pub title: String,
    /// y quantity.
    pub y: Quantity,
    /// y scale; with [`Scale::Log10`] the values stay as they are in the CSV and are
    /// drawn at log₁₀ y.
    pub y_scale: Scale,
    /// The y range the study wants shown (`None`: from the data).
    pub y_range_hint: Option<(f64, f64)>,
    /// Tick spacing wish for a linear y axis.
    pub y_step_hint: Option<f64>,
    /// Curves, drawn in this order (the first on the bottom).
    pub curves: Vec<Curve>,
    /// Labelled points.
    pub marks: Vec<Mark>,
    /// Vertical reference lines at x values.
    pub x_guides: Vec<Guide>,
    /// Horizontal reference lines at y values.
    pub y_guides: Vec<Guide>,
    /// Shaded x intervals.
    pub x_bands: Vec<Band>,
}

impl LinePanel {
    /// An empty linear panel.
    pub fn new(name: impl Into<String>, title: impl Into<String>, y: Quantity) -> Self {
        LinePanel {
            name: name.into(),
            title: title.into(),
            y,
            y_scale: Scale::Linear,
            y_range_hint: None,
            y_step_hint: None,
            curves: Vec::new(),
            marks: Vec::new(),
            x_guides: Vec::new(),
            y_guides: Vec::new(),
            x_bands: Vec::new(),
        }
    }
}

/// How the x axis of a line plot is recorded.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub enum Timeline {
    /// Not a time history: a drawn plot.
    None,
    /// x is time in seconds: the recording puts the series on a `time` timeline.
    Seconds,
    /// x is an integer sequence (iterations, model orders) on the named timeline.
    Sequence(String),
}

/// Curves over a shared x grid, in one or more panels.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LinePlot {
    /// x quantity.
    pub x: Quantity,
    /// x scale.
    pub x_scale: Scale,
    /// The x range the study wants shown (`None`: the grid's).
    pub x_range_hint: Option<(f64, f64)>,
    /// x samples.
    pub xs: Vec<f64>,
    /// Panels, top to bottom.
    pub panels: Vec<LinePanel>,
    /// Whether (and how) the recording shows it as a time history.
    pub timeline: Timeline,
}

/// Glyph of a point set in a plane.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Glyph {
    /// × (poles).
    Cross,
    /// ○ (zeros).
    Ring,
    /// • (anything else).
    Dot,
}

/// A point of a plane with its hover text.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PlanePoint {
    /// x (e.g. Re s).
    pub x: f64,
    /// y (e.g. Im s).
    pub y: f64,
    /// Value with units, e.g. `p = −0.0100 ± 1.9936j rad/s, mode 9, ζ = 0.005`.
    pub hover: String,
}

/// A named set of points.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PointSet {
    /// Legend name.
    pub name: String,
    /// CSV name of the set.
    pub csv: String,
    /// Glyph.
    pub glyph: Glyph,
    /// Emphasis.
    pub tone: Tone,
    /// The points.
    pub points: Vec<PlanePoint>,
}

/// A parametric curve in a plane (NaN breaks it).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PlaneCurve {
    /// Legend name.
    pub name: String,
    /// CSV name.
    pub csv: String,
    /// Emphasis.
    pub tone: Tone,
    /// Pattern.
    pub dash: Dash,
    /// (x, y) in order.
    pub points: Vec<(f64, f64)>,
    /// Hover text per point (empty: none), e.g. the frequency of a contour sample.
    pub hover: Vec<String>,
}

/// One frame of an animation of point sets.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AnimFrame {
    /// Value on the animation's sequence timeline.
    pub index: i64,
    /// Caption, e.g. `q = 1.0e9`.
    pub label: String,
    /// The point sets shown in this frame.
    pub sets: Vec<PointSet>,
}

/// Point sets animated over a sequence timeline.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Animation {
    /// Timeline name, e.g. `log10_q`.
    pub timeline: String,
    /// What the timeline counts, shown with it (e.g. `recovery step (q = 10^k)`).
    pub meaning: String,
    /// Frames in order; static renderings show the last.
    pub frames: Vec<AnimFrame>,
}

/// A plane (s-plane, det-plane, parameter plane).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PlanePanel {
    /// Short ASCII name.
    pub name: String,
    /// Title.
    pub title: String,
    /// x quantity (e.g. `Re s`, 1/s).
    pub x: Quantity,
    /// y quantity (e.g. `Im s`, rad/s).
    pub y: Quantity,
    /// A complex plane: one unit on x is as long as one on y.
    pub equal_aspect: bool,
    /// The window the study wants shown, `((x0, x1), (y0, y1))`.
    pub window_hint: Option<((f64, f64), (f64, f64))>,
    /// Curves (drawn first).
    pub curves: Vec<PlaneCurve>,
    /// Static point sets.
    pub sets: Vec<PointSet>,
    /// Labelled points.
    pub marks: Vec<Mark>,
    /// Animated point sets.
    pub animation: Option<Animation>,
}

/// A labelled point on a surface.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SurfacePoint {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// Short label.
    pub label: String,
    /// Value with units.
    pub hover: String,
    /// Emphasis.
    pub tone: Tone,
}

/// A scalar field over a 2-D grid: a 3-D surface, a heat map and 1-D slices.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SurfacePlot {
    /// Short ASCII name.
    pub name: String,
    /// Title.
    pub title: String,
    /// x quantity.
    pub x: Quantity,
    /// x scale (a log-spaced grid is drawn uniform in log₁₀ x).
    pub x_scale: Scale,
    /// y quantity.
    pub y: Quantity,
    /// x grid.
    pub xs: Vec<f64>,
    /// y grid.
    pub ys: Vec<f64>,
    /// The field's quantity (e.g. `I*`).
    pub value: Quantity,
    /// `values[i][j]` at `(xs[i], ys[j])`.
    pub values: Vec<Vec<f64>>,
    /// A display transform of the field (e.g. log₁₀(1 + (I* − min)/s)), with its quantity;
    /// drawn as the height and colour when given.
    pub shown: Option<(Quantity, Vec<Vec<f64>>)>,
    /// Marked points (truth, minima).
    pub points: Vec<SurfacePoint>,
    /// Only the heat map (no 3-D surface): a matrix of values, e.g. a covariance, its cells
    /// labelled by `points`.
    pub heat_only: bool,
}

/// Bars per category (e.g. relative errors per mode), grouped by series.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BarPanel {
    /// Short ASCII name.
    pub name: String,
    /// Title.
    pub title: String,
    /// Value quantity.
    pub value: Quantity,
    /// Value scale (errors spanning decades: [`Scale::Log10`]).
    pub scale: Scale,
    /// Series: one bar per category each.
    pub series: Vec<BarSeries>,
    /// Horizontal reference lines.
    pub guides: Vec<Guide>,
}

/// One series of bars.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BarSeries {
    /// Legend name.
    pub name: String,
    /// CSV column.
    pub csv: String,
    /// Emphasis.
    pub tone: Tone,
    /// One value per category (NaN = no bar).
    pub values: Vec<f64>,
}

/// A bar chart: categories along x, one or more panels.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BarPlot {
    /// The category quantity (e.g. `mode`), its CSV column holds the labels.
    pub category: Quantity,
    /// Category labels, e.g. mode numbers.
    pub categories: Vec<String>,
    /// Panels, top to bottom.
    pub panels: Vec<BarPanel>,
}

/// Mode shapes to animate on their structure.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StructurePlot {
    /// Geometry and shapes.
    pub structure: crate::cases::shapes::StructureModes,
    /// Display scale per mode (displacement multiplier).
    pub scales: Vec<f64>,
    /// Frames per animated cycle.
    pub frames_per_cycle: usize,
}

/// One part of a figure.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub enum Part {
    /// Curves over a shared x.
    Lines(LinePlot),
    /// A plane.
    Plane(PlanePanel),
    /// A field over a grid.
    Surface(SurfacePlot),
    /// Bars.
    Bars(BarPlot),
    /// Animated mode shapes.
    Structure(StructurePlot),
}

/// Everything a figure shows.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FigureData {
    /// The parts, in reading order.
    pub parts: Vec<Part>,
}

impl FigureData {
    /// A figure of one part.
    pub fn single(part: Part) -> Self {
        FigureData { parts: vec![part] }
    }
}
