//! Copying another recording's data under a prefix, so that several runs sit side by
//! side in one recording (`amr compare`).

use super::{reader, Recorder, Rgb};
use crate::error::{Error, Result};
use rerun::{Color, EntityPath, SeriesLines};
use std::path::Path;

impl Recorder {
    /// Copies every entity of the recording at `source` (its data, not its blueprint
    /// nor its properties) to `/prefix/...`, times and row ids kept.
    pub fn copy_recording(&self, source: &Path, prefix: &str) -> Result<()> {
        let root = EntityPath::from(prefix);
        let mut copied = 0;
        reader::for_each_chunk(source, |chunk| {
            // The recording's own properties (`/__properties`) belong to the source.
            if chunk.entity_path().is_reserved() {
                return;
            }
            let path = root.join(chunk.entity_path());
            self.rec()
                .send_chunk(chunk.clone_with_new_entity_path(path));
            copied += 1;
        })?;
        if copied == 0 {
            return Err(Error::Recording(format!(
                "{}: the recording holds no data",
                source.display()
            )));
        }
        Ok(())
    }

    /// Gives a copied curve its own legend name and colour (the copies of two runs'
    /// curves would otherwise share both), its line width unchanged.
    pub fn restyle_series(&self, entity: &str, name: &str, color: Rgb) -> Result<()> {
        self.rec()
            .log_static(
                entity,
                &SeriesLines::new()
                    .with_names([name])
                    .with_colors([Color::from_rgb(color[0], color[1], color[2])]),
            )
            .map_err(Error::recording)
    }
}
