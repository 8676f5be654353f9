//! Validation of the grid section: its defaults and checks.

use super::raw::RawGrid;
use super::{Border, GridConfig};
use crate::error::Result;
use crate::scenario::check::{Checker, Defaults};

impl Defaults {
    const GRID_ROWS: i32 = 5;
    const GRID_COLS: i32 = 5;
    const GRID_START: [i32; 2] = [5, 1];
    const GRID_GOAL: [i32; 2] = [1, 5];
    const GRID_HORIZON: usize = 8;
    const BORDER: Border = Border::Open;
}

impl Checker<'_> {
    pub(in crate::scenario) fn grid(&self, g: RawGrid) -> Result<GridConfig> {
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
