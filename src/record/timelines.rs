//! What a recording holds over time: values per step of an episode (rays, images,
//! poses) and per training epoch (paths, bars, curves, markers).

use super::{paths, Recorder, Rgb, Segment, SeriesStyle};
use crate::error::{Error, Result};
use rerun::{
    BarChart, Color, LineStrips2D, Points2D, Scalars, SeriesLines, SeriesPoints, TimeColumn,
};

impl Recorder {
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
}
