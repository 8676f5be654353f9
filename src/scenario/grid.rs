//! The grid section of a scenario file (paper section 5.1): the typed section, its
//! raw form as written, its defaults and checks.

use super::check::{Checker, Defaults};
use crate::error::Result;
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

impl Defaults {
    const GRID_ROWS: i32 = 5;
    const GRID_COLS: i32 = 5;
    const GRID_START: [i32; 2] = [5, 1];
    const GRID_GOAL: [i32; 2] = [1, 5];
    const GRID_HORIZON: usize = 8;
    const BORDER: Border = Border::Open;
}

impl Checker<'_> {
    pub(super) fn grid(&self, g: RawGrid) -> Result<GridConfig> {
        let rows = g.rows.unwrap_or(Defaults::GRID_ROWS);
        let cols = g.cols.unwrap_or(Defaults::GRID_COLS);
        if rows < 1 || cols < 1 {
            return self.fail(
                "grid.rows",
                format!("rows and cols must be >= 1, got {rows} x {cols}"),
            );
        }
        let inside = |c: [i32; 2]| (1..=rows).contains(&c[0]) && (1..=cols).contains(&c[1]);
        let cell = |key: &str, c: [i32; 2]| -> Result<[i32; 2]> {
            if inside(c) {
                Ok(c)
            } else {
                self.fail(
                    key,
                    format!(
                        "cell [{}, {}] is outside the grid: rows 1..={rows}, cols 1..={cols}",
                        c[0], c[1]
                    ),
                )
            }
        };
        let start = cell("grid.start", g.start.unwrap_or(Defaults::GRID_START))?;
        let goal = cell("grid.goal", g.goal.unwrap_or(Defaults::GRID_GOAL))?;
        if start == goal {
            return self.fail("grid.goal", "must differ from grid.start");
        }
        for &o in &g.obstacles {
            cell("grid.obstacles", o)?;
            if o == start || o == goal {
                return self.fail(
                    "grid.obstacles",
                    format!("[{}, {}] blocks the start or the goal", o[0], o[1]),
                );
            }
        }
        Ok(GridConfig {
            rows,
            cols,
            start,
            goal,
            horizon: self.at_least(
                "grid.horizon",
                g.horizon.unwrap_or(Defaults::GRID_HORIZON),
                1,
            )?,
            obstacles: g.obstacles,
            border: g.border.unwrap_or(Defaults::BORDER),
        })
    }
}
