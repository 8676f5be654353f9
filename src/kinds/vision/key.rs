//! The vision kind's part of the training key: the whole `[vision]` section but its
//! suites, written as a scenario file writes it (the apartment in full, the default
//! one too), the network's encoder and readout, and the sampling of training rollouts.

use crate::scenario::world::{Apartment, Footprint, Furniture, Room};
use crate::scenario::{
    DriveConfig, Method, RewardConfig, Scenario, VisionCamera, VisionConfig, VisionHead,
    VisionStart,
};
use crate::train::key::{self, shortest, KeyText};

/// Everything that decides what a vision job's training produces for `method`.
pub fn training_key(scenario: &Scenario, cfg: &VisionConfig, method: Method) -> String {
    key::training_key(scenario, method, "vision", |k| {
        section(k, cfg);
        key::encoder_and_readout(k, &scenario.policy);
        key::sampling(k, &scenario.record);
    })
}

fn section(k: &mut KeyText, cfg: &VisionConfig) {
    let VisionConfig {
        apartment,
        camera,
        goal,
        goal_radius,
        robot_radius,
        horizon,
        origin,
        start,
        drive,
        reward,
        head,
        field_cell,
        // Evaluation only.
        suites: _,
        evaluate: _,
        prune: _,
    } = cfg;
    k.set("vision.goal", goal);
    k.set("vision.goal_radius", goal_radius);
    k.set("vision.robot_radius", robot_radius);
    k.set("vision.horizon", horizon);
    k.set("vision.origin", origin);
    k.set("vision.field_cell", field_cell);
    let VisionStart { x, y, yaw_deg } = start;
    k.set("vision.start.x", x);
    k.set("vision.start.y", y);
    k.set("vision.start.yaw_deg", yaw_deg);
    let VisionCamera {
        resolution,
        fov_deg,
        height,
        behind,
        depth,
    } = camera;
    k.set("vision.camera.resolution", resolution);
    k.set("vision.camera.fov_deg", fov_deg);
    k.set("vision.camera.height", height);
    k.set("vision.camera.behind", behind);
    k.set("vision.camera.depth", depth.name());
    let DriveConfig {
        actions,
        max_speed,
        max_turn_deg,
        wheel_speed,
        axle,
        hold,
        substeps,
    } = drive;
    k.set("vision.drive.actions", actions.name());
    k.set("vision.drive.max_speed", max_speed);
    k.set("vision.drive.max_turn_deg", max_turn_deg);
    k.set("vision.drive.wheel_speed", wheel_speed);
    k.set("vision.drive.axle", axle);
    k.set("vision.drive.hold", hold);
    k.set("vision.drive.substeps", substeps);
    let RewardConfig {
        goal,
        progress,
        contact,
        heading,
        heading_target_deg,
    } = reward;
    k.set("vision.reward.goal", goal);
    k.set("vision.reward.progress", progress);
    k.set("vision.reward.contact", contact);
    k.set("vision.reward.heading", heading);
    if let Some(target) = heading_target_deg {
        k.set("vision.reward.heading_target_deg", target);
    }
    head_keys(k, head);
    apartment_keys(k, apartment);
}

fn head_keys(k: &mut KeyText, head: &VisionHead) {
    let VisionHead {
        mean_scale,
        min_variance,
        tanh_mean,
        initial_variance,
        squashed,
    } = head;
    k.set("vision.head.mean_scale", mean_scale);
    if let Some(variance) = initial_variance {
        k.set("vision.head.initial_variance", variance);
    }
    match squashed {
        // The squashed head refuses `mean` and `min_variance`: neither applies to it.
        Some(range) => {
            k.set("vision.head.distribution", "squashed");
            k.set("vision.head.log_std_range", range);
        }
        None => {
            k.set("vision.head.distribution", "gaussian");
            k.set("vision.head.min_variance", min_variance);
            k.set(
                "vision.head.mean",
                if *tanh_mean { "tanh" } else { "linear" },
            );
        }
    }
}

fn apartment_keys(k: &mut KeyText, a: &Apartment) {
    let Apartment {
        bounds,
        rooms,
        furniture,
        height,
        floor_color,
        ceiling_color,
    } = a;
    k.set_f32s(
        "vision.apartment.bounds",
        &[bounds.x[0], bounds.x[1], bounds.y[0], bounds.y[1]],
    );
    k.set_f32("vision.apartment.height", *height);
    k.set_f32s("vision.apartment.floor_color", floor_color);
    k.set_f32s("vision.apartment.ceiling_color", ceiling_color);
    let floats = |v: &[f32]| v.iter().map(|&x| shortest(x)).collect::<Vec<_>>();
    let rooms: Vec<toml::Table> = rooms
        .iter()
        .map(
            |Room {
                 name,
                 area,
                 wall_color,
             }| {
                let mut t = toml::Table::new();
                t.insert("name".into(), name.clone().into());
                t.insert("x".into(), floats(&area.x).into());
                t.insert("y".into(), floats(&area.y).into());
                t.insert("wall_color".into(), floats(wall_color).into());
                t
            },
        )
        .collect();
    k.set("vision.apartment.rooms", rooms);
    let furniture: Vec<toml::Table> = furniture
        .iter()
        .map(
            |Furniture {
                 name,
                 footprint,
                 height,
                 color,
                 texture,
             }| {
                let mut t = toml::Table::new();
                t.insert("name".into(), name.clone().into());
                match footprint {
                    Footprint::Rect(r) => {
                        t.insert("x".into(), floats(&r.x).into());
                        t.insert("y".into(), floats(&r.y).into());
                    }
                    Footprint::Disc { center, radius } => {
                        t.insert("center".into(), floats(center).into());
                        t.insert("radius".into(), shortest(*radius).into());
                    }
                }
                t.insert("height".into(), shortest(*height).into());
                t.insert("color".into(), floats(color).into());
                t.insert("texture".into(), texture.name().into());
                t
            },
        )
        .collect();
    k.set("vision.apartment.furniture", furniture);
}
