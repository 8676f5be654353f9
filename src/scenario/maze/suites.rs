//! The maze's evaluation as its section writes it: the suites, the path classifier
//! (`[maze.routes]`) and the suite the recording opens on.

use super::check::Defaults;
use super::raw::{RawRoutes, RawSuite};
use super::{MazeConfig, ObstacleConfig, PathRuleKind, RoutesConfig, SuiteConfig};
use crate::error::Result;
use crate::scenario::check::Checker;

impl Checker<'_> {
    /// `[[maze.suites]]`: at least one, names usable as entity paths, colours of
    /// surfaces that exist, starts clear of the walls.
    pub(super) fn suites(&self, maze: &MazeConfig, raw: Vec<RawSuite>) -> Result<Vec<SuiteConfig>> {
        let surfaces: Vec<&str> = maze
            .walls
            .iter()
            .map(|w| w.name.as_str())
            .chain(maze.obstacles.iter().map(|o| o.name.as_str()))
            .chain(["goal"])
            .collect();
        let mut out: Vec<SuiteConfig> = Vec::new();
        for (i, s) in raw.into_iter().enumerate() {
            let key = format!("maze.suites[{i}]");
            let ok_name = !s.name.is_empty()
                && s.name
                    .chars()
                    .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '-' || c == '_');
            if !ok_name {
                return self.fail(
                    &format!("{key}.name"),
                    format!(
                        "`{}`: use lowercase letters, digits, - and _ (it becomes an entity path)",
                        s.name
                    ),
                );
            }
            if out.iter().any(|o| o.name == s.name) {
                return self.fail(
                    &format!("{key}.name"),
                    format!("suite `{}` is defined twice", s.name),
                );
            }
            for (surface, &c) in &s.colors {
                if !surfaces.contains(&surface.as_str()) {
                    return self.fail(
                        &format!("{key}.colors.{surface}"),
                        format!("no such surface; allowed: {}", surfaces.join(", ")),
                    );
                }
                self.color(&format!("{key}.colors.{surface}"), c)?;
            }
            let start = match s.start {
                Some(st) => {
                    let st = self.start(&format!("{key}.start"), st)?;
                    self.start_clear(&format!("{key}.start"), &st, &maze.walls, maze.robot.radius)?;
                    Some(st)
                }
                None => None,
            };
            out.push(SuiteConfig {
                start,
                name: s.name,
                mazes: s.mazes,
                colors: s.colors,
            });
        }
        if out.is_empty() {
            return self.fail(
                "maze.suites",
                "a maze scenario needs at least one [[maze.suites]] entry",
            );
        }
        Ok(out)
    }

    /// `maze.first_tab`: a suite of this scenario, if given.
    pub(super) fn first_tab(
        &self,
        tab: Option<String>,
        suites: &[SuiteConfig],
    ) -> Result<Option<String>> {
        let Some(tab) = tab else { return Ok(None) };
        if !suites.iter().any(|s| s.name == tab) {
            let names: Vec<&str> = suites.iter().map(|s| s.name.as_str()).collect();
            return self.fail(
                "maze.first_tab",
                format!(
                    "`{tab}` is not a suite of this scenario; allowed: {}",
                    names.join(", ")
                ),
            );
        }
        Ok(Some(tab))
    }

    /// `[maze.routes]`, every default filled in.
    pub(super) fn routes(
        &self,
        r: RawRoutes,
        obstacles: &[ObstacleConfig],
    ) -> Result<RoutesConfig> {
        let wall_band = self.positive(
            "maze.routes.wall_band",
            r.wall_band.unwrap_or(Defaults::WALL_BAND),
        )?;
        let wall_fraction = r.wall_fraction.unwrap_or(Defaults::WALL_FRACTION);
        if !(wall_fraction > 0.0 && wall_fraction <= 1.0) {
            return self.fail(
                "maze.routes.wall_fraction",
                format!("must be in (0, 1], got {wall_fraction}"),
            );
        }
        let corridor = r.corridor.unwrap_or(Defaults::CORRIDOR);
        if !(corridor[0] < corridor[1] && corridor[2] < corridor[3]) {
            return self.fail(
                "maze.routes.corridor",
                format!("must be [x_lo, x_hi, y_lo, y_hi] with lo < hi, got {corridor:?}"),
            );
        }
        let route_obstacle = match r.route_obstacle {
            // The first obstacle.
            None => 0,
            Some(name) => match obstacles.iter().position(|o| o.name == name) {
                Some(i) => i,
                None => {
                    let names: Vec<&str> = obstacles.iter().map(|o| o.name.as_str()).collect();
                    return self.fail(
                        "maze.routes.route_obstacle",
                        format!("no obstacle named {name:?}; allowed: {names:?}"),
                    );
                }
            },
        };
        Ok(RoutesConfig {
            wall_band,
            wall_fraction,
            corridor,
            left_wall_x: r.left_wall_x.unwrap_or(Defaults::LEFT_WALL_X),
            top_wall_y: r.top_wall_y.unwrap_or(Defaults::TOP_WALL_Y),
            strategy_within: self.positive(
                "maze.routes.strategy_within",
                r.strategy_within.unwrap_or(Defaults::STRATEGY_WITHIN),
            )?,
            path_rule: r.path_rule.unwrap_or(PathRuleKind::Bands),
            route_obstacle,
        })
    }
}
