//! The grid section as written (unknown keys rejected).

use super::Border;
use serde::Deserialize;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(in crate::scenario) struct RawGrid {
    pub(in crate::scenario) rows: Option<i32>,
    pub(in crate::scenario) cols: Option<i32>,
    pub(in crate::scenario) start: Option<[i32; 2]>,
    pub(in crate::scenario) goal: Option<[i32; 2]>,
    pub(in crate::scenario) horizon: Option<usize>,
    #[serde(default)]
    pub(in crate::scenario) obstacles: Vec<[i32; 2]>,
    pub(in crate::scenario) border: Option<Border>,
}
