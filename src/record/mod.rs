//! The recording: the only module that knows rerun. It takes plain data (points,
//! colours, numbers) and writes it to a `.rrd` file that appears under its final
//! name only once it is complete.

pub mod blueprint;
mod copy;
pub mod live;
pub mod paths;
pub mod reader;
mod statics;
pub mod style;
mod timelines;

use crate::error::{Error, Result};
use rerun::{BarChart, Color, RecordingStream};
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
