//! The vision suites as `[[vision.suites]]` writes them: the training draws, the
//! authors' stored starts, or offsets from the origin, with colour changes by object.

use super::check::Defaults;
use super::raw::RawSuite;
use super::world::Apartment;
use super::{SuiteStarts, VisionSuite, AUTHORS_TESTING_DX, AUTHORS_WIDENED};
use crate::error::Result;
use crate::scenario::check::Checker;

/// The names `starts` may take.
const STARTS: [&str; 3] = ["training", "authors-testing", "authors-widened"];

impl Checker<'_> {
    /// `[[vision.suites]]`; none written: the training draws and the authors' 20
    /// stored testing starts.
    pub(super) fn vision_suites(
        &self,
        raw: Vec<RawSuite>,
        apartment: &Apartment,
    ) -> Result<Vec<VisionSuite>> {
        if raw.is_empty() {
            return Ok(vec![
                VisionSuite {
                    name: "training".into(),
                    starts: SuiteStarts::Training {
                        episodes: Defaults::SUITE_EPISODES,
                        seed: Defaults::SUITE_SEED,
                    },
                    colors: Default::default(),
                },
                VisionSuite {
                    name: "testing".into(),
                    starts: testing_offsets(),
                    colors: Default::default(),
                },
            ]);
        }
        let objects: Vec<&str> = ["floor", "ceiling"]
            .into_iter()
            .chain(apartment.rooms.iter().map(|r| r.name.as_str()))
            .chain(apartment.furniture.iter().map(|f| f.name.as_str()))
            .collect();
        let mut out: Vec<VisionSuite> = Vec::new();
        for (i, s) in raw.into_iter().enumerate() {
            let key = format!("vision.suites[{i}]");
            if out.iter().any(|o| o.name == s.name) || s.name.trim().is_empty() {
                return self.fail(
                    &format!("{key}.name"),
                    format!("suite names must be unique and not empty, got {:?}", s.name),
                );
            }
            let starts = match (s.starts.as_deref(), s.offsets) {
                (Some("training"), None) => SuiteStarts::Training {
                    episodes: self.at_least(
                        &format!("{key}.episodes"),
                        s.episodes.unwrap_or(Defaults::SUITE_EPISODES),
                        1,
                    )?,
                    seed: s.seed.unwrap_or(Defaults::SUITE_SEED),
                },
                (Some("authors-testing"), None) => testing_offsets(),
                (Some("authors-widened"), None) => SuiteStarts::Offsets(
                    AUTHORS_WIDENED
                        .iter()
                        .map(|o| [o[0], o[1], o[2].to_degrees()])
                        .collect(),
                ),
                (None, Some(offsets)) if !offsets.is_empty() => SuiteStarts::Offsets(offsets),
                (Some(other), None) => {
                    return self.fail(
                        &format!("{key}.starts"),
                        format!("unknown starts {other:?}; allowed: {STARTS:?}, or offsets = [[dx, dy, dyaw_deg], ...]"),
                    )
                }
                _ => {
                    return self.fail(
                        &key,
                        format!("give exactly one of starts (one of {STARTS:?}) or a non-empty offsets list"),
                    )
                }
            };
            if s.episodes.is_some() && !matches!(starts, SuiteStarts::Training { .. }) {
                return self.fail(
                    &format!("{key}.episodes"),
                    "counts drawn episodes: only for starts = \"training\"",
                );
            }
            for (name, c) in &s.colors {
                if !objects.contains(&name.as_str()) {
                    return self.fail(
                        &format!("{key}.colors"),
                        format!("no object named {name:?}; allowed: {objects:?}"),
                    );
                }
                self.unit_color(&format!("{key}.colors.{name}"), *c)?;
            }
            out.push(VisionSuite {
                name: s.name,
                starts,
                colors: s.colors,
            });
        }
        Ok(out)
    }
}

/// The authors' 20 stored starts from the training range, as offsets.
fn testing_offsets() -> SuiteStarts {
    SuiteStarts::Offsets(
        AUTHORS_TESTING_DX
            .iter()
            .map(|&dx| [dx, 0.0, 0.0])
            .collect(),
    )
}
