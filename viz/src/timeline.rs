//! Time series on a `time` timeline (seconds): each channel is a Rerun scalar series with
//! its name and colour, one time-series view per group, the text panel beside them. The
//! PNG and CSV come from an ordinary [`Figure`] of the same curves.

use crate::blueprint::{BlueprintSpec, Node, TimePanel, ViewKind, ViewSpec};
use crate::files::Outputs;
use crate::rrd::{Recording, RrdError, description_view, sdk};
use crate::{Figure, PNG_PANEL_HEIGHT, PNG_WIDTH, VizError, json_bytes};
use rerun::external::re_sdk_types::blueprint::archetypes::TimeAxis;
use rerun::{Scalars, SeriesLines, TimeColumn};
use std::path::Path;

/// Name of the timeline.
pub const TIME_TIMELINE: &str = "time";

/// One scalar channel.
#[derive(Debug, Clone)]
pub struct Channel {
    /// View group (one time-series view per group, e.g. "tip displacement (m)").
    pub group: String,
    /// Curve name.
    pub name: String,
    /// RGB colour.
    pub color: [u8; 3],
    /// Times (s).
    pub t_s: Vec<f64>,
    /// Values.
    pub values: Vec<f64>,
}

/// A time-series figure.
#[derive(Debug, Clone)]
pub struct TimelineFigure {
    /// The PNG/CSV figure (and id, description).
    pub figure: Figure,
    /// The channels of the recording.
    pub channels: Vec<Channel>,
}

fn slug(s: &str) -> String {
    s.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() {
                c.to_ascii_lowercase()
            } else {
                '_'
            }
        })
        .collect()
}

/// The recording.
pub fn timeline_rrd(tf: &TimelineFigure) -> Result<Vec<u8>, RrdError> {
    let id = tf.figure.id.as_str();
    let mut groups: Vec<String> = Vec::new();
    for c in &tf.channels {
        if !groups.contains(&c.group) {
            groups.push(c.group.clone());
        }
    }
    let views: Vec<Node> = groups
        .iter()
        .map(|g| {
            // Show the whole run, not a window around the time cursor.
            let axis = TimeAxis::new().with_view_range(rerun::blueprint::components::TimeRange(
                rerun::datatypes::TimeRange::EVERYTHING,
            ));
            Node::View(
                ViewSpec::new(ViewKind::TimeSeries, g.clone(), format!("/series/{}", slug(g)))
                    .with_property("TimeAxis", &axis),
            )
        })
        .collect();
    let n = views.len().max(1);
    let spec = BlueprintSpec {
        root: Node::horizontal(
            vec![Node::vertical(views, vec![1.0; n]), description_view()],
            vec![3.0, 1.0],
        ),
        time_panel: TimePanel {
            expanded: true,
            timeline: Some(TIME_TIMELINE.into()),
            play_looping: false,
        },
    };
    let r = Recording::open(id, &spec, &tf.figure.description_md)?;
    let rec = &r.rec;
    for c in &tf.channels {
        let path = format!("series/{}/{}", slug(&c.group), slug(&c.name));
        rec.log_static(
            path.clone(),
            &SeriesLines::new()
                .with_names([c.name.clone()])
                .with_colors([rerun::Color::from_rgb(c.color[0], c.color[1], c.color[2])]),
        )
        .map_err(sdk(id))?;
        let times = TimeColumn::new_duration_secs(TIME_TIMELINE, c.t_s.iter().copied());
        let cols = Scalars::new(c.values.iter().copied())
            .columns_of_unit_batches()
            .map_err(sdk(id))?;
        rec.send_columns(path, [times], cols).map_err(sdk(id))?;
    }
    r.finish()
}

/// `<id>.rrd`, `<id>.png`, `<id>.csv`, `<id>.json`.
pub fn timeline_outputs(dir: &Path, tf: &TimelineFigure, json: &serde_json::Value) -> Result<Outputs, VizError> {
    let fig = &tf.figure;
    fig.validate().map_err(VizError::Figure)?;
    if let Some(c) = tf.channels.iter().find(|c| c.t_s.len() != c.values.len()) {
        return Err(VizError::Figure(format!(
            "{}: channel {} has unequal lengths",
            fig.id, c.name
        )));
    }
    let mut out = Outputs::new();
    out.add(dir.join(format!("{}.rrd", fig.id)), timeline_rrd(tf)?);
    out.add(
        dir.join(format!("{}.png", fig.id)),
        crate::png::figure_png(fig, PNG_WIDTH, PNG_PANEL_HEIGHT)?,
    );
    out.add(
        dir.join(format!("{}.csv", fig.id)),
        crate::csv::figure_csv(fig).into_bytes(),
    );
    out.add(dir.join(format!("{}.json", fig.id)), json_bytes(&fig.id, json)?);
    Ok(out)
}
