//! The recording of a [`Scene`]: entities in the data's units, a blueprint that opens
//! onto the figure, the text panel and the data table.
//!
//! # Entities of a 2-D view `S`
//! * `/S/data` — a transform from data to frame coordinates; below it everything in the
//!   data's own units: `curves/<csv>` (line strips), `values/<csv>` (one hoverable point
//!   per sample: `σ₁(G): frequency ω = 1.99 rad/s, …`), `sets/<csv>` (poles, zeros),
//!   `marks/points`, `grid/*`, `guides/*`, `bands/*` (translucent fills), `field` (a
//!   heat map as a `DepthImage` of the values with a colour map).
//! * `/S/axes` — frame box, tick labels, titles, legend, label placements, colour bar.
//!
//! A time history is a time-series view of `/S/series/<csv>` scalars on the `time`
//! (seconds) or a sequence timeline instead. 3-D views log their items under `/S`.
//! `/about` holds the text panel, `/table` the CSV's columns on the `row` timeline.
//!
//! Rerun 0.36's time-series view has no logarithmic axis and no x-from-data, so a Bode plot
//! is a 2-D view whose x coordinate is log₁₀ ω (the axis title says so). The viewer draws
//! 2-D views with y down: the data transform flips y, so the logged values are the data's.

use crate::blueprint::{BlueprintSpec, Node, TimePanel, ViewKind, ViewSpec};
use crate::scene::{DataItem, FrameItem, Item3D, Plot2D, Scene, Space3D, View};
use crate::style::{LABEL_TEXT, PAPER, Rgba};
use crate::table::{ColumnData, DataTable};
use rerun::blueprint::components::BackgroundKind;
use rerun::external::arrow;
use rerun::external::re_sdk_types::blueprint::archetypes::{
    Background, DataframeQuery, EyeControls3D, PlotBackground, ScalarAxis, TimeAxis,
};
use rerun::external::re_sdk_types::blueprint::datatypes::{ComponentColumnSelector, SelectedColumns};
use rerun::{
    AnyValues, Boxes3D, Color, DepthImage, Image, LineStrips2D, LineStrips3D, Mesh3D, Points2D, Points3D, Radius,
    RecordingStreamBuilder, Scalars, SeriesLines, TextDocument, TimeColumn, Transform3D,
};
use std::sync::Arc;

/// Errors while building a recording.
#[derive(Debug, thiserror::Error)]
pub enum RrdError {
    /// The Rerun SDK reported an error.
    #[error("recording {0}: {1}")]
    Sdk(String, String),
}

fn sdk<E: std::fmt::Display>(id: &str) -> impl Fn(E) -> RrdError + '_ {
    move |e| RrdError::Sdk(id.to_string(), e.to_string())
}

/// The entity of the data table and its timeline.
pub const TABLE_ENTITY: &str = "table";
/// Timeline of the data table's rows.
pub const ROW_TIMELINE: &str = "row";

fn color(c: Rgba) -> Color {
    Color::from_unmultiplied_rgba(c[0], c[1], c[2], c[3])
}

/// A deterministic recording id derived from the figure id (same command, same ids).
pub fn recording_id(id: &str) -> String {
    let mut h: u64 = 0xcbf29ce484222325;
    for b in id.bytes() {
        h ^= b as u64;
        h = h.wrapping_mul(0x100000001b3);
    }
    format!("acoss-{id}-{h:016x}")
}

fn white_background() -> Background {
    Background::new(BackgroundKind::SolidColor).with_color(Color::from_rgb(PAPER[0], PAPER[1], PAPER[2]))
}

fn view_node(v: &View) -> Node {
    match v {
        View::Plot(p) => match &p.series {
            Some(s) => {
                // The panel's own time span (a zoom shows two cycles, not the whole run).
                let tick = |t: f64| {
                    let v = if s.seconds { (t * 1e9).round() } else { t.round() };
                    rerun::datatypes::TimeRangeBoundary::Absolute(rerun::datatypes::TimeInt(v as i64))
                };
                let axis = TimeAxis::new().with_view_range(rerun::blueprint::components::TimeRange(
                    rerun::datatypes::TimeRange {
                        start: tick(s.t_range.0),
                        end: tick(s.t_range.1),
                    },
                ));
                let bg = PlotBackground::new()
                    .with_color(Color::from_rgb(PAPER[0], PAPER[1], PAPER[2]))
                    .with_show_grid(true);
                let y = ScalarAxis::new().with_range(rerun::components::Range1D::new(s.y_range.0, s.y_range.1));
                Node::View(
                    ViewSpec::new(ViewKind::TimeSeries, p.title.clone(), format!("/{}/series", p.slug))
                        .with_property("TimeAxis", &axis)
                        .with_property("ScalarAxis", &y)
                        .with_property("PlotBackground", &bg),
                )
            }
            None => {
                let b = p.bounds;
                Node::View(
                    ViewSpec::new(ViewKind::Spatial2D, p.title.clone(), format!("/{}", p.slug))
                        .with_bounds_2d(b.x0 as f64, b.x1 as f64, b.y0 as f64, b.y1 as f64)
                        .with_property("Background", &white_background()),
                )
            }
        },
        View::Space(s) => {
            let eye = EyeControls3D::new()
                .with_position(s.eye.position)
                .with_look_target(s.eye.target)
                .with_eye_up(s.eye.up);
            Node::View(
                ViewSpec::new(ViewKind::Spatial3D, s.title.clone(), format!("/{}", s.slug))
                    .with_property("EyeControls3D", &eye),
            )
        }
    }
}

/// The blueprint: the figure's rows on the left, the About and Data tabs on the right.
pub fn blueprint(scene: &Scene) -> BlueprintSpec {
    let rows: Vec<Node> = scene
        .rows
        .iter()
        .map(|r| {
            let views: Vec<Node> = r.views.iter().map(|&k| view_node(&scene.views[k])).collect();
            if views.len() == 1 {
                views.into_iter().next().expect("one view")
            } else {
                let n = views.len();
                Node::horizontal(views, vec![1.0; n])
            }
        })
        .collect();
    let shares: Vec<f32> = scene.rows.iter().map(|r| r.share).collect();
    let figure = if rows.len() == 1 {
        rows.into_iter().next().expect("one row")
    } else {
        Node::vertical(rows, shares)
    };
    // The Data tab shows the table's columns in the CSV's order (the store sorts them).
    let select = SelectedColumns {
        time_columns: vec![ROW_TIMELINE.into()],
        component_columns: scene
            .table
            .columns
            .iter()
            .map(|c| ComponentColumnSelector {
                entity_path: format!("/{TABLE_ENTITY}").into(),
                component: c.name.clone().into(),
            })
            .collect(),
    };
    let query = DataframeQuery::new()
        .with_timeline(ROW_TIMELINE)
        .with_select(rerun::blueprint::components::SelectedColumns(select));
    let side = Node::tabs(vec![
        Node::View(ViewSpec::new(ViewKind::TextDocument, "About", "/about")),
        Node::View(
            ViewSpec::new(ViewKind::Dataframe, "Data", format!("/{TABLE_ENTITY}"))
                .with_property("DataframeQuery", &query),
        ),
    ]);
    let s = scene.text_share;
    BlueprintSpec {
        root: Node::horizontal(vec![figure, side], vec![1.0 - s, s]),
        time_panel: TimePanel {
            expanded: scene.time.expanded,
            timeline: scene.time.timeline.clone().or_else(|| Some(ROW_TIMELINE.into())),
            play_looping: scene.time.play,
            follow_latest: scene.time.follow,
        },
    }
}

fn log_data_item(
    rec: &rerun::RecordingStream,
    id: &str,
    base: &str,
    item: &DataItem,
    is_static: bool,
) -> Result<(), RrdError> {
    let log = |ent: String, arch: &dyn rerun::AsComponents| {
        if is_static {
            rec.log_static(ent, arch)
        } else {
            rec.log(ent, arch)
        }
    };
    match item {
        DataItem::Lines {
            leaf,
            strips,
            color: c,
            width,
            order,
        } => {
            let strips: Vec<Vec<[f32; 2]>> = strips
                .iter()
                .map(|s| s.iter().map(|p| [p[0] as f32, p[1] as f32]).collect())
                .collect();
            log(
                format!("{base}/{leaf}"),
                &LineStrips2D::new(strips)
                    .with_colors([color(*c)])
                    .with_radii([Radius::new_ui_points(width / 2.0)])
                    .with_draw_order(*order),
            )
        }
        DataItem::Points {
            leaf,
            points,
            colors,
            radius,
            hover,
            order,
        } => {
            let mut a = Points2D::new(points.iter().map(|p| [p[0] as f32, p[1] as f32]))
                .with_colors(colors.iter().map(|c| color(*c)))
                .with_radii([Radius::new_ui_points(*radius)])
                .with_draw_order(*order);
            if !hover.is_empty() {
                a = a
                    .with_labels(hover.iter().map(|h| crate::glyphs::drawable_text(h)))
                    .with_show_labels(false);
            }
            log(format!("{base}/{leaf}"), &a)
        }
        DataItem::Fill {
            leaf,
            x,
            y,
            color: c,
            order,
        } => {
            let px: Vec<u8> = (0..4).flat_map(|_| *c).collect();
            let img = Image::from_rgba32(px, [2, 2]).with_draw_order(*order);
            let place = Transform3D::from_translation([x.0 as f32, y.0 as f32, 0.0]).with_scale([
                ((x.1 - x.0) / 2.0) as f32,
                ((y.1 - y.0) / 2.0) as f32,
                1.0,
            ]);
            log(format!("{base}/{leaf}"), &img).and_then(|_| log(format!("{base}/{leaf}"), &place))
        }
        DataItem::Field {
            leaf,
            nx,
            ny,
            values,
            x,
            y,
            range,
            order,
        } => {
            let bytes: Vec<u8> = values.iter().flat_map(|v| v.to_le_bytes()).collect();
            let img =
                DepthImage::from_data_type_and_bytes(bytes, [*nx as u32, *ny as u32], rerun::ChannelDatatype::F32)
                    .with_meter(1.0)
                    .with_colormap(rerun::components::Colormap::Viridis)
                    .with_depth_range([range.0, range.1])
                    .with_draw_order(*order);
            // Pixel (0, 0) is the top-left cell: the largest y.
            let place = Transform3D::from_translation([x.0 as f32, y.1 as f32, 0.0]).with_scale([
                ((x.1 - x.0) / *nx as f64) as f32,
                -((y.1 - y.0) / *ny as f64) as f32,
                1.0,
            ]);
            log(format!("{base}/{leaf}"), &img).and_then(|_| log(format!("{base}/{leaf}"), &place))
        }
    }
    .map_err(sdk(id))
}

fn log_frame_item(rec: &rerun::RecordingStream, id: &str, base: &str, item: &FrameItem) -> Result<(), RrdError> {
    match item {
        FrameItem::Lines {
            leaf,
            strips,
            color: c,
            width,
            order,
        } => rec.log_static(
            format!("{base}/{leaf}"),
            &LineStrips2D::new(strips.clone())
                .with_colors([color(*c)])
                .with_radii([Radius::new_ui_points(width / 2.0)])
                .with_draw_order(*order),
        ),
        FrameItem::Labels {
            leaf, labels, order, ..
        } => {
            if labels.is_empty() {
                return Ok(());
            }
            rec.log_static(
                format!("{base}/{leaf}"),
                &Points2D::new(labels.iter().map(|l| [l.at.0, l.at.1]))
                    .with_labels(labels.iter().map(|l| crate::glyphs::drawable_text(&l.text)))
                    .with_show_labels(true)
                    .with_radii([Radius::new_ui_points(0.0)])
                    .with_colors([color(LABEL_TEXT)])
                    .with_draw_order(*order),
            )
        }
        FrameItem::Dots {
            leaf,
            points,
            colors,
            radius,
            order,
        } => rec.log_static(
            format!("{base}/{leaf}"),
            &Points2D::new(points.clone())
                .with_colors(colors.iter().map(|c| color(*c)))
                .with_radii([Radius::new_ui_points(*radius)])
                .with_draw_order(*order),
        ),
        FrameItem::ColorBar { leaf, rect, range } => {
            const N: usize = 128;
            let values: Vec<u8> = (0..N)
                .flat_map(|k| {
                    let t = 1.0 - (k as f64 + 0.5) / N as f64;
                    ((range.0 + t * (range.1 - range.0)) as f32).to_le_bytes()
                })
                .collect();
            let img = DepthImage::from_data_type_and_bytes(values, [1, N as u32], rerun::ChannelDatatype::F32)
                .with_meter(1.0)
                .with_colormap(rerun::components::Colormap::Viridis)
                .with_depth_range([range.0, range.1]);
            let place = Transform3D::from_translation([rect.x0, rect.y0, 0.0]).with_scale([
                rect.x1 - rect.x0,
                (rect.y1 - rect.y0) / N as f32,
                1.0,
            ]);
            rec.log_static(format!("{base}/{leaf}"), &img)
                .and_then(|_| rec.log_static(format!("{base}/{leaf}"), &place))
        }
    }
    .map_err(sdk(id))
}

fn log_plot(rec: &rerun::RecordingStream, id: &str, p: &Plot2D) -> Result<(), RrdError> {
    let s = &p.slug;
    if let Some(sv) = &p.series {
        for c in &sv.curves {
            let path = format!("{s}/series/{}", c.leaf);
            rec.log_static(
                path.clone(),
                &SeriesLines::new()
                    .with_names([crate::glyphs::drawable_text(&c.name)])
                    .with_colors([color(c.color)])
                    .with_widths([c.width]),
            )
            .map_err(sdk(id))?;
            let tl = rerun::TimelineName::try_new(&sv.timeline).map_err(sdk(id))?;
            let times = if sv.seconds {
                TimeColumn::new_duration_secs(tl, c.t.iter().copied())
            } else {
                TimeColumn::new_sequence(tl, c.t.iter().map(|v| v.round() as i64))
            };
            let cols = Scalars::new(c.y.iter().copied())
                .columns_of_unit_batches()
                .map_err(sdk(id))?;
            rec.send_columns(path, [times], cols).map_err(sdk(id))?;
        }
        return Ok(());
    }
    let m = p.map;
    rec.log_static(
        format!("{s}/data"),
        &Transform3D::from_translation([m.ax as f32, m.ay as f32, 0.0]).with_scale([m.bx as f32, m.by as f32, 1.0]),
    )
    .map_err(sdk(id))?;
    for item in &p.data {
        log_data_item(rec, id, &format!("{s}/data"), item, true)?;
    }
    for item in &p.frame {
        log_frame_item(rec, id, &format!("{s}/axes"), item)?;
    }
    if let Some(a) = &p.animation {
        let tl = rerun::TimelineName::try_new(&a.timeline).map_err(sdk(id))?;
        for (index, caption, items) in &a.frames {
            rec.set_time_sequence(tl, *index);
            for item in items {
                log_data_item(rec, id, &format!("{s}/data"), item, false)?;
            }
            rec.log(
                format!("{s}/axes/caption"),
                &Points2D::new([[caption.at.0, caption.at.1]])
                    .with_labels([crate::glyphs::drawable_text(&caption.text)])
                    .with_show_labels(true)
                    .with_radii([Radius::new_ui_points(0.0)])
                    .with_colors([color(LABEL_TEXT)])
                    .with_draw_order(45.0),
            )
            .map_err(sdk(id))?;
        }
        rec.reset_time();
    }
    Ok(())
}

fn log_item3d(
    rec: &rerun::RecordingStream,
    path: String,
    item: &Item3D,
    is_static: bool,
) -> rerun::RecordingStreamResult<()> {
    let log = |arch: &dyn rerun::AsComponents| {
        if is_static {
            rec.log_static(path.clone(), arch)
        } else {
            rec.log(path.clone(), arch)
        }
    };
    match item {
        Item3D::Lines {
            strips,
            color: c,
            width,
            ..
        } => log(&LineStrips3D::new(strips.clone())
            .with_colors([color(*c)])
            .with_radii([Radius::new_ui_points(width / 2.0)])),
        Item3D::Points {
            points,
            colors,
            radius,
            labels,
            show_labels,
            ..
        } => log(&Points3D::new(points.clone())
            .with_colors(colors.iter().map(|c| color(*c)))
            .with_radii([Radius::new_ui_points(*radius)])
            .with_labels(labels.iter().map(|l| crate::glyphs::drawable_text(l)))
            .with_show_labels(*show_labels)),
        Item3D::Boxes {
            centers,
            half_sizes,
            labels,
            color: c,
            ..
        } => log(
            &Boxes3D::from_centers_and_half_sizes(centers.clone(), half_sizes.clone())
                .with_labels(labels.iter().map(|l| crate::glyphs::drawable_text(l)))
                .with_colors([color(*c)]),
        ),
        Item3D::Mesh {
            positions,
            colors,
            triangles,
            ..
        } => log(&Mesh3D::new(positions.clone())
            .with_vertex_colors(colors.iter().map(|c| color(*c)))
            .with_triangle_indices(triangles.clone())),
    }
}

fn leaf3d(item: &Item3D) -> &str {
    match item {
        Item3D::Lines { leaf, .. }
        | Item3D::Points { leaf, .. }
        | Item3D::Boxes { leaf, .. }
        | Item3D::Mesh { leaf, .. } => leaf,
    }
}

fn log_space(rec: &rerun::RecordingStream, id: &str, s: &Space3D) -> Result<(), RrdError> {
    for item in &s.statics {
        log_item3d(rec, format!("{}/{}", s.slug, leaf3d(item)), item, true).map_err(sdk(id))?;
    }
    if let Some((timeline, frames)) = &s.animation {
        let tl = rerun::TimelineName::try_new(timeline).map_err(sdk(id))?;
        for (index, items) in frames {
            rec.set_time_sequence(tl, *index);
            for item in items {
                log_item3d(rec, format!("{}/{}", s.slug, leaf3d(item)), item, false).map_err(sdk(id))?;
            }
        }
        rec.reset_time();
    }
    Ok(())
}

/// Logs a table's columns under `entity`, one row per step of the `row` timeline.
pub fn log_table(rec: &rerun::RecordingStream, id: &str, entity: &str, t: &DataTable) -> Result<(), RrdError> {
    let n = t.rows();
    if n == 0 {
        return Ok(());
    }
    let mut any = AnyValues::default();
    for c in &t.columns {
        let array: arrow::array::ArrayRef = match &c.data {
            ColumnData::Num(v) => Arc::new(arrow::array::Float64Array::from_iter(
                v.iter().map(|x| if x.is_nan() { None } else { Some(*x) }),
            )),
            ColumnData::Text(v) => Arc::new(arrow::array::StringArray::from_iter_values(v.iter())),
        };
        any = any.with_component_from_data(rerun::ComponentIdentifier::try_new(&c.name).map_err(sdk(id))?, array);
    }
    let columns: Vec<rerun::SerializedComponentColumn> = rerun::AsComponents::as_serialized_batches(&any)
        .into_iter()
        .map(|b| b.partitioned(std::iter::repeat_n(1, n)))
        .collect::<Result<_, _>>()
        .map_err(sdk(id))?;
    let rows = TimeColumn::new_sequence(ROW_TIMELINE, 0..n as i64);
    rec.send_columns(entity, [rows], columns).map_err(sdk(id))
}

/// Encodes the scene as an `.rrd` (recording plus blueprint) in memory.
pub fn scene_rrd(scene: &Scene) -> Result<Vec<u8>, RrdError> {
    let id = scene.id.as_str();
    let (rec, storage) = RecordingStreamBuilder::new("acoss")
        .recording_id(recording_id(id))
        .recording_name(id.to_string())
        .memory()
        .map_err(sdk(id))?;
    crate::blueprint::send(&rec, &recording_id(id), &blueprint(scene)).map_err(|e| RrdError::Sdk(id.to_string(), e))?;
    rec.log_static("about", &TextDocument::from_markdown(scene.about_md.clone()))
        .map_err(sdk(id))?;
    for v in &scene.views {
        match v {
            View::Plot(p) => log_plot(&rec, id, p)?,
            View::Space(s) => log_space(&rec, id, s)?,
        }
    }
    log_table(&rec, id, TABLE_ENTITY, &scene.table)?;
    rec.flush_blocking().map_err(sdk(id))?;
    storage.drain_as_bytes().map_err(sdk(id))
}
