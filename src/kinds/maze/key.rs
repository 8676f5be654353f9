//! The maze kind's part of the training key: the whole `[maze]` section (its suites
//! are `[[maze.suites]]`, evaluation only; the camera's settings only when the sensor is
//! the camera) and the sampling of training rollouts, whose
//! paths a checkpoint stores.

use crate::scenario::{MazeConfig, Method, Scenario, SensorModel};
use crate::train::key;

/// Everything that decides what a maze job's training produces for `method`.
pub fn training_key(scenario: &Scenario, cfg: &MazeConfig, method: Method) -> String {
    key::training_key(scenario, method, "maze", |k| {
        k.section("maze", cfg);
        if cfg.sensor.model == SensorModel::Rays {
            // The ray fan never reads the camera's settings.
            k.remove_under("maze.sensor.camera.");
        }
        key::sampling(k, &scenario.record);
    })
}
