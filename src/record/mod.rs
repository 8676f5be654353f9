//! The recording: the only module that knows rerun. It takes plain data (points,
//! colours, numbers) and writes it to a `.rrd` file that appears under its final
//! name only once it is complete.

pub mod blueprint;
pub mod live;
pub mod paths;
pub mod reader;
pub mod style;

use crate::error::{Error, Result};
use rerun::{
    BarChart, Color, GraphEdges, GraphNodes, LineStrips2D, Points2D, RecordingStream, Scalars,
    SeriesLines, SeriesPoints, Tensor, TextDocument, TimeColumn,
};
use std::path::{Path, PathBuf};

/// A display colour, 8 bits per channel (scene colours are `[f32; 3]` in 0..1 until drawn: see [`style::display`]).
pub type Rgb = [u8; 3];

/// A coloured segment `(from, to, colour)`, e.g. a sensor ray.
pub type Segment = ([f32; 2], [f32; 2], Rgb);

/// A polyline of `[x, y]` points.
pub type Polyline = Vec<[f32; 2]>;

/// A node of a graph to draw: id, label, position, colour, radius.
pub struct GraphNode {
    /// Unique id within the graph.
    pub id: String,
    /// Text shown on the node.
    pub label: String,
    /// Fixed position (graph view coordinates).
    pub position: [f32; 2],
    /// Fill colour.
    pub color: Rgb,
    /// Radius in view units.
    pub radius: f32,
}

/// How a curve is drawn: its legend name (series with equal names share one legend
/// entry), colour and line width.
pub struct SeriesStyle {
    /// Legend name.
    pub name: String,
    /// Line colour.
    pub color: Rgb,
    /// Line width in points.
    pub width: f32,
}

/// A `.rrd` being written to a temporary file next to its destination.
pub struct Recorder {
    rec: Option<RecordingStream>,
    /// Sent last, so that the viewer meets the timeline it selects only after the data
    /// that defines it (sent first, it reports "Timeline 'epoch' not found").
    layout: Option<rerun::blueprint::Blueprint>,
    partial: PathBuf,
    destination: PathBuf,
}

/// The application id: stable across runs, because the viewer keys blueprints by it.
pub const APPLICATION_ID: &str = "amr";

impl Recorder {
    /// Starts a recording that will end up at `destination` once [`Recorder::finish`]
    /// runs; with `recording_id` it has that id, otherwise a random one. With `live`, it
    /// is also streamed to that viewer as it is written.
    pub fn create(
        destination: &Path,
        name: &str,
        recording_id: Option<&str>,
        layout: rerun::blueprint::Blueprint,
        live: Option<&live::Live>,
    ) -> Result<Self> {
        if let Some(dir) = destination.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir)
                .map_err(|e| Error::Recording(format!("cannot create {}: {e}", dir.display())))?;
        }
        let file_name = destination
            .file_name()
            .map(|f| f.to_string_lossy().into_owned())
            .unwrap_or_else(|| "recording.rrd".into());
        let partial = destination.with_file_name(format!(".{file_name}.partial"));
        let mut builder = rerun::RecordingStreamBuilder::new(APPLICATION_ID).recording_name(name);
        // A fixed id makes several files one recording: the shards of a sweep merge.
        if let Some(id) = recording_id {
            builder = builder.recording_id(id);
        }
        // A user's RERUN=off must not silently turn a run into one without results.
        builder = builder.enabled(true);
        let cannot = |e: &dyn std::fmt::Display| {
            Error::Recording(format!("cannot write {}: {e}", partial.display()))
        };
        let rec = match live {
            None => builder.save(&partial).map_err(|e| cannot(&e))?,
            Some(live) => {
                let file = rerun::sink::FileSink::new(&partial).map_err(|e| cannot(&e))?;
                // Chunked as `save` chunks a file (a sink pair would otherwise get a
                // mix of the file's and the stream's batching).
                let batching = rerun::log::ChunkBatcherConfig::DEFAULT
                    .apply_env()
                    .unwrap_or(rerun::log::ChunkBatcherConfig::DEFAULT);
                builder
                    .batcher_config(batching)
                    .set_sinks((file, live.sink()))
                    .map_err(|e| cannot(&e))?
            }
        };
        rec.set_log_time_enabled(false);
        Ok(Recorder {
            rec: Some(rec),
            layout: Some(layout),
            partial,
            destination: destination.to_owned(),
        })
    }

    /// Names the recording in the viewer. A recording created with an id sends no
    /// properties by itself (so that files sharing the id merge without conflict); the
    /// one file meant to be opened calls this.
    pub fn send_name(&self, name: &str) -> Result<()> {
        self.rec()
            .send_recording_name(name)
            .map_err(Error::recording)
    }

    fn rec(&self) -> &RecordingStream {
        self.rec.as_ref().expect("recorder used after finish")
    }

    /// Flushes, closes and moves the file to its final name.
    pub fn finish(mut self) -> Result<PathBuf> {
        let rec = self.rec.take().expect("finish runs once");
        let layout = self.layout.take().expect("finish runs once");
        let activation = rerun::blueprint::BlueprintActivation {
            make_active: true,
            make_default: true,
        };
        layout.send(&rec, activation).map_err(Error::recording)?;
        rec.flush_blocking().map_err(Error::recording)?;
        // The footer is written when the last handle drops.
        drop(rec);
        let moved = crate::store::check(&self.destination)
            .and_then(|()| std::fs::rename(&self.partial, &self.destination));
        if let Err(e) = moved {
            // No half-written recording is left behind, under either name.
            let _ = std::fs::remove_file(&self.partial);
            return Err(Error::Recording(format!(
                "cannot move {} to {}: {e}",
                self.partial.display(),
                self.destination.display()
            )));
        }
        Ok(self.destination.clone())
    }

    /// Draws everything below `entity` with +y pointing up: 2-D views use image
    /// coordinates (y down), so the subtree gets a static mirror transform. The logged
    /// data keep their world coordinates.
    pub fn y_up(&self, entity: &str) -> Result<()> {
        self.rec()
            .log_static(entity, &rerun::Transform3D::from_scale((1.0, -1.0, 1.0)))
            .map_err(Error::recording)
    }

    /// Logs static line strips (e.g. grid lines, walls outlines).
    pub fn static_lines(
        &self,
        entity: &str,
        strips: &[Vec<[f32; 2]>],
        color: Rgb,
        radius: f32,
    ) -> Result<()> {
        self.rec()
            .log_static(
                entity,
                &LineStrips2D::new(strips.iter().cloned())
                    .with_colors([Color::from_rgb(color[0], color[1], color[2])])
                    .with_radii([radius]),
            )
            .map_err(Error::recording)
    }

    /// Logs static labelled points (e.g. start and goal markers).
    pub fn static_points(
        &self,
        entity: &str,
        points: &[[f32; 2]],
        colors: &[Rgb],
        radius: f32,
        labels: &[&str],
    ) -> Result<()> {
        let mut p = Points2D::new(points.iter().copied())
            .with_colors(colors.iter().map(|c| Color::from_rgb(c[0], c[1], c[2])))
            .with_radii([radius]);
        if !labels.is_empty() {
            p = p.with_labels(labels.iter().copied()).with_show_labels(true);
        }
        self.rec().log_static(entity, &p).map_err(Error::recording)
    }

    /// Logs static filled boxes (walls, obstacles) with one colour and label each.
    pub fn static_boxes(
        &self,
        entity: &str,
        centers: &[[f32; 2]],
        half_sizes: &[[f32; 2]],
        colors: &[Rgb],
        labels: &[String],
    ) -> Result<()> {
        self.rec()
            .log_static(
                entity,
                &rerun::Boxes2D::from_centers_and_half_sizes(
                    centers.iter().copied(),
                    half_sizes.iter().copied(),
                )
                .with_colors(colors.iter().map(|c| Color::from_rgb(c[0], c[1], c[2])))
                .with_labels(labels.iter().cloned())
                .with_show_labels(false),
            )
            .map_err(Error::recording)
    }

    /// Logs, at each step of the `step` timeline, a set of coloured segments (sensor rays).
    pub fn segments_per_step(
        &self,
        entity: &str,
        steps: &[Vec<Segment>],
        radius: f32,
        at_epoch: Option<i64>,
    ) -> Result<()> {
        let strips = steps.iter().map(|segs| {
            LineStrips2D::new(segs.iter().map(|(a, b, _)| vec![*a, *b]))
                .with_colors(
                    segs.iter()
                        .map(|(_, _, c)| Color::from_rgb(c[0], c[1], c[2])),
                )
                .with_radii([radius])
        });
        self.each_step(entity, strips, at_epoch)
    }

    /// Logs `items` one per step on the `step` timeline (each also at `at_epoch`, if
    /// given), then clears the stream's time.
    fn each_step<A: rerun::AsComponents>(
        &self,
        entity: &str,
        items: impl IntoIterator<Item = A>,
        at_epoch: Option<i64>,
    ) -> Result<()> {
        let rec = self.rec();
        for (t, item) in items.into_iter().enumerate() {
            rec.set_time_sequence(paths::STEP, t as i64);
            if let Some(e) = at_epoch {
                rec.set_time_sequence(paths::EPOCH, e);
            }
            rec.log(entity, &item).map_err(Error::recording)?;
        }
        rec.reset_time();
        Ok(())
    }

    /// Logs one 8-bit RGB image (`height x width x 3` rows) per step on the `step`
    /// timeline (a camera), each also at `at_epoch` if given.
    pub fn images_per_step(
        &self,
        entity: &str,
        size: [usize; 2],
        frames: &[Vec<u8>],
        at_epoch: Option<i64>,
    ) -> Result<()> {
        let resolution = [size[0] as u32, size[1] as u32];
        let images = frames
            .iter()
            .map(|f| rerun::Image::from_rgb24(f.clone(), resolution));
        self.each_step(entity, images, at_epoch)
    }

    /// Logs one single-channel image (`height x width` values in `range`) per step on
    /// the `step` timeline as a depth image under the Turbo colour map, quantised to
    /// 8 bits over `range` (a quarter of the f32 bytes; the policy's own input is
    /// f32, this is for looking at).
    pub fn depth_per_step(
        &self,
        entity: &str,
        size: [usize; 2],
        frames: &[Vec<f32>],
        range: [f64; 2],
        at_epoch: Option<i64>,
    ) -> Result<()> {
        let resolution = [size[0] as u32, size[1] as u32];
        let span = (range[1] - range[0]).max(f64::MIN_POSITIVE);
        let images = frames.iter().map(|f| {
            let bytes: Vec<u8> = f
                .iter()
                .map(|&v| {
                    ((v as f64 - range[0]) / span * 255.0)
                        .round()
                        .clamp(0.0, 255.0) as u8
                })
                .collect();
            rerun::DepthImage::from_data_type_and_bytes(
                bytes,
                resolution,
                rerun::datatypes::ChannelDatatype::U8,
            )
            .with_colormap(rerun::components::Colormap::Turbo)
            .with_depth_range([0.0, 255.0])
        });
        self.each_step(entity, images, at_epoch)
    }

    /// Logs, at given epochs of the `epoch` timeline, a set of paths in one colour.
    pub fn strips_per_epoch(
        &self,
        entity: &str,
        epochs: &[i64],
        strips: &[Vec<Vec<[f32; 2]>>],
        color: Rgb,
        radius: f32,
    ) -> Result<()> {
        let rec = self.rec();
        for (&e, paths) in epochs.iter().zip(strips) {
            rec.set_time_sequence(paths::EPOCH, e);
            rec.log(
                entity,
                &LineStrips2D::new(paths.iter().cloned())
                    .with_colors([Color::from_rgb(color[0], color[1], color[2])])
                    .with_radii([radius]),
            )
            .map_err(Error::recording)?;
        }
        rec.reset_time();
        Ok(())
    }

    /// Logs one point per step on the `step` timeline (a moving robot). With `at_epoch`,
    /// the rows also carry that epoch, so the final pose shows on the `epoch` timeline too.
    pub fn point_per_step(
        &self,
        entity: &str,
        points: &[[f32; 2]],
        color: Rgb,
        radius: f32,
        at_epoch: Option<i64>,
    ) -> Result<()> {
        let n = points.len();
        let steps: Vec<i64> = (0..n as i64).collect();
        let color = Color::from_rgb(color[0], color[1], color[2]);
        let archetype = Points2D::new(points.iter().copied())
            .with_colors(std::iter::repeat_n(color, n))
            .with_radii(std::iter::repeat_n(radius, n));
        let mut times = vec![TimeColumn::new_sequence(paths::STEP, steps)];
        if let Some(e) = at_epoch {
            times.push(TimeColumn::new_sequence(paths::EPOCH, vec![e; n]));
        }
        self.rec()
            .send_columns(
                entity,
                times,
                archetype
                    .columns_of_unit_batches()
                    .map_err(Error::recording)?,
            )
            .map_err(Error::recording)
    }

    /// Logs a static heat map (`rows x cols`, row-major) as a tensor with named dimensions.
    pub fn static_heatmap(
        &self,
        entity: &str,
        rows: usize,
        cols: usize,
        data: &[f32],
        dims: [&str; 2],
        range: [f64; 2],
    ) -> Result<()> {
        let td = rerun::datatypes::TensorData::new(
            vec![rows as u64, cols as u64],
            rerun::datatypes::TensorBuffer::F32(data.to_vec().into()),
        );
        self.rec()
            .log_static(
                entity,
                &Tensor::new(td).with_dim_names(dims).with_value_range(range),
            )
            .map_err(Error::recording)
    }

    /// Logs a static bar chart.
    pub fn static_bars(&self, entity: &str, values: &[f64], color: Rgb) -> Result<()> {
        self.rec()
            .log_static(entity, &bars(values, color))
            .map_err(Error::recording)
    }

    /// Logs one bar chart per epoch on the `epoch` timeline.
    pub fn bars_per_epoch(
        &self,
        entity: &str,
        epochs: &[i64],
        values: &[Vec<f64>],
        color: Rgb,
    ) -> Result<()> {
        // One columnar call: a `log` per snapshot cost more than all the other grid data.
        let n = epochs.len().min(values.len());
        let color = Color::from_rgb(color[0], color[1], color[2]);
        let charts = BarChart::update_fields()
            .with_many_values(
                values[..n]
                    .iter()
                    .map(|v| v.iter().map(|&x| x as f32).collect::<Vec<f32>>()),
            )
            .with_many_color(std::iter::repeat_n(color, n));
        self.rec()
            .send_columns(
                entity,
                [TimeColumn::new_sequence(paths::EPOCH, epochs[..n].to_vec())],
                charts.columns_of_unit_batches().map_err(Error::recording)?,
            )
            .map_err(Error::recording)
    }

    /// Logs a static directed graph with fixed node positions.
    pub fn static_graph(
        &self,
        entity: &str,
        nodes: &[GraphNode],
        edges: &[(String, String)],
    ) -> Result<()> {
        let gn = GraphNodes::new(nodes.iter().map(|n| n.id.clone()))
            .with_labels(nodes.iter().map(|n| n.label.clone()))
            .with_positions(nodes.iter().map(|n| n.position))
            .with_colors(
                nodes
                    .iter()
                    .map(|n| Color::from_rgb(n.color[0], n.color[1], n.color[2])),
            )
            .with_radii(nodes.iter().map(|n| n.radius))
            .with_show_labels(true);
        let ge = GraphEdges::new(edges.iter().cloned()).with_directed_edges();
        self.rec()
            .log_static(entity, &[&gn as &dyn rerun::AsComponents, &ge])
            .map_err(Error::recording)
    }

    /// Logs a whole curve against a sequence timeline, with its legend name, colour and width.
    pub fn curve(
        &self,
        entity: &str,
        timeline: &'static str,
        times: &[i64],
        values: &[f64],
        style: &SeriesStyle,
    ) -> Result<()> {
        let c = style.color;
        self.rec()
            .log_static(
                entity,
                &SeriesLines::new()
                    .with_names([style.name.as_str()])
                    .with_colors([Color::from_rgb(c[0], c[1], c[2])])
                    .with_widths([style.width]),
            )
            .map_err(Error::recording)?;
        self.scalars(entity, timeline, times, values)
    }

    /// Logs one value at one time as a large labelled point (e.g. a reference setting).
    pub fn marker(
        &self,
        entity: &str,
        timeline: &'static str,
        time: i64,
        value: f64,
        name: &str,
        color: Rgb,
    ) -> Result<()> {
        self.rec()
            .log_static(
                entity,
                &SeriesPoints::new()
                    .with_names([name])
                    .with_colors([Color::from_rgb(color[0], color[1], color[2])])
                    .with_markers([rerun::components::MarkerShape::Diamond])
                    .with_marker_sizes([8.0]),
            )
            .map_err(Error::recording)?;
        self.scalars(entity, timeline, &[time], &[value])
    }

    /// Logs scalars against a sequence timeline (no style).
    pub fn scalars(
        &self,
        entity: &str,
        timeline: &'static str,
        times: &[i64],
        values: &[f64],
    ) -> Result<()> {
        self.rec()
            .send_columns(
                entity,
                [TimeColumn::new_sequence(timeline, times.to_vec())],
                Scalars::new(values.to_vec())
                    .columns_of_unit_batches()
                    .map_err(Error::recording)?,
            )
            .map_err(Error::recording)
    }

    /// Logs a static markdown document.
    pub fn markdown(&self, entity: &str, text: &str) -> Result<()> {
        self.rec()
            .log_static(entity, &TextDocument::from_markdown(text))
            .map_err(Error::recording)
    }
}

fn bars(values: &[f64], color: Rgb) -> BarChart {
    BarChart::new(values.iter().map(|&v| v as f32).collect::<Vec<f32>>())
        .with_color(Color::from_rgb(color[0], color[1], color[2]))
}

impl Drop for Recorder {
    fn drop(&mut self) {
        // Not finished: an error unwound past us. Close the stream and remove the partial file.
        if let Some(rec) = self.rec.take() {
            drop(rec);
            let _ = std::fs::remove_file(&self.partial);
        }
    }
}
