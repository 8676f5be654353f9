//! The grid section of a scenario file (paper section 5.1): typed here, as written in
//! raw.rs, checked with its defaults in check.rs.

mod check;
mod raw;

pub(super) use raw::RawGrid;
use serde::Deserialize;

/// Discrete navigation grid (paper section 5.1). Cells are 1-based `[row, col]`, rows grow downward.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct GridConfig {
    /// Number of rows.
    pub rows: i32,
    /// Number of columns.
    pub cols: i32,
    /// Start cell `x0`.
    pub start: [i32; 2],
    /// Goal cell `g`.
    pub goal: [i32; 2],
    /// Number of actions per episode `T`.
    pub horizon: usize,
    /// Blocked cells.
    pub obstacles: Vec<[i32; 2]>,
    /// Whether leaving the drawn grid is a collision.
    pub border: Border,
}

/// What happens at the edge of the grid.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Border {
    /// The robot may leave the drawn grid (the authors' code: an empty 20 x 20 map
    /// whose edge an 8-step episode never reaches).
    Open,
    /// Stepping off the grid is a collision: the robot stays and is stopped.
    Wall,
}
