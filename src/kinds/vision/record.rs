//! Writing a vision run to its recording: curves, saliency, sampled training paths
//! over the apartment, and each recorded evaluation episode step by step through the
//! robot's eyes (camera, depth as the policy sees it, where it looks) with its path on
//! the map and its memory as a heat map.

use super::outcome::{JobOutcome, CURVES};
use crate::env::vision::{Pose, VisionWorld};
use crate::error::Result;
use crate::record::blueprint::{vision_layout, VisionLayoutSpec};
use crate::record::style::{display, method_color, PRUNED_COLOR};
use crate::record::{paths, Recorder};
use crate::run::summary::{record_results, record_training};
use crate::run::SeedResult;
use crate::scenario::world::{Apartment, Footprint};
use crate::scenario::{Scenario, VisionConfig};

/// Writes the whole recording and moves it to its final name.
pub fn record(
    scenario: &Scenario,
    cfg: &VisionConfig,
    world: &VisionWorld,
    outcomes: &[JobOutcome],
    results: &[SeedResult],
    summary_md: &str,
    live: Option<&crate::record::live::Live>,
) -> Result<std::path::PathBuf> {
    let seeds: Vec<u64> = scenario.seeds.iter().collect();
    let suites: Vec<&str> = cfg.suites.iter().map(|s| s.name.as_str()).collect();
    // The first seed's reduced policies drive over the full ones' paths on the maps.
    let pruned: Vec<_> = outcomes
        .iter()
        .filter(|o| o.job.seed == seeds[0] && o.pruned.is_some())
        .map(|o| o.job.method)
        .collect();
    let rec = Recorder::create(
        &scenario.record.path,
        &scenario.name,
        scenario.record.recording_id.as_deref(),
        vision_layout(&VisionLayoutSpec {
            methods: &scenario.train.methods,
            seed: seeds[0],
            suites: &suites,
            curves: &CURVES,
            pruned: &pruned,
        }),
        live,
    )?;
    let last_epoch = scenario.train.epochs as i64 - 1;
    rec.y_up(paths::WORLD)?;
    rec.y_up("training")?;
    draw_apartment(
        &rec,
        paths::TRAINING_MAP,
        &world.apartment,
        cfg.goal,
        cfg.goal_radius,
    )?;
    for s in &cfg.suites {
        let apartment = crate::env::vision::VisionSetup::of(cfg, &s.colors).apartment;
        draw_apartment(
            &rec,
            &paths::apartment(&s.name),
            &apartment,
            cfg.goal,
            cfg.goal_radius,
        )?;
    }
    let size = cfg.camera.resolution;
    for o in outcomes {
        let (m, seed) = (o.job.method, o.job.seed);
        let color = method_color(m);
        let c = &o.trained.checkpoint;
        record_training(&rec, (m, seed), c, &o.saliency, 0.03)?;
        let d = o.saliency.len();
        // The camera streams are the bulk of a recording (about 5 MB per 64 x 64
        // episode): the layout shows the first seed's, so only those are written.
        let cameras = seed == seeds[0];
        for s in &o.suites {
            for (i, det) in s.details.iter().enumerate() {
                let root = paths::vision_episode(&s.suite, i, m.key(), seed);
                let pts: Vec<[f32; 2]> = det.poses.iter().map(Pose::xy).collect();
                rec.static_lines(
                    &format!("{root}/path"),
                    std::slice::from_ref(&pts),
                    color,
                    0.04,
                )?;
                rec.point_per_step(
                    &format!("{root}/robot"),
                    &pts,
                    color,
                    cfg.robot_radius as f32,
                    Some(last_epoch),
                )?;
                if cameras {
                    let cam = paths::camera(&s.suite, i, m.key(), seed);
                    rec.images_per_step(&format!("{cam}/rgb"), size, &det.rgb, Some(last_epoch))?;
                    rec.depth_per_step(
                        &format!("{cam}/depth"),
                        size,
                        &det.depth,
                        [0.0, 1.0],
                        Some(last_epoch),
                    )?;
                    let overlays: Vec<Vec<u8>> = det
                        .rgb
                        .iter()
                        .zip(&det.looks)
                        .map(|(rgb, look)| overlay(rgb, look))
                        .collect();
                    rec.images_per_step(
                        &format!("{cam}/looks"),
                        size,
                        &overlays,
                        Some(last_epoch),
                    )?;
                }
                record_memory(&rec, &s.suite, i, m.key(), seed, d, &det.memory)?;
            }
        }
        // The pruned policy: its path on the map (over the full one's, which it follows
        // when the cut dimensions were dead) and its smaller memory; its camera frames
        // would repeat the full policy's.
        let Some(p) = &o.pruned else { continue };
        let key = paths::pruned(m);
        for (s, _, _) in &p.suites {
            for (i, det) in s.details.iter().enumerate() {
                let root = paths::vision_episode(&s.suite, i, &key, seed);
                let pts: Vec<[f32; 2]> = det.poses.iter().map(Pose::xy).collect();
                rec.static_lines(
                    &format!("{root}/path"),
                    std::slice::from_ref(&pts),
                    PRUNED_COLOR,
                    0.02,
                )?;
                rec.point_per_step(
                    &format!("{root}/robot"),
                    &pts,
                    PRUNED_COLOR,
                    0.5 * cfg.robot_radius as f32,
                    Some(last_epoch),
                )?;
                record_memory(&rec, &s.suite, i, &key, seed, p.memory_dim(), &det.memory)?;
            }
        }
    }
    record_results(&rec, &scenario.train.methods, results, &[])?;
    rec.markdown(paths::SUMMARY, summary_md)?;
    rec.finish()
}

/// An episode's memory activations as a heat map (dimension x step).
fn record_memory(
    rec: &Recorder,
    suite: &str,
    episode: usize,
    policy: &str,
    seed: u64,
    dims: usize,
    memory: &[f32],
) -> Result<()> {
    // Time runs left to right: 200 steps of 100 dimensions stored step by step would
    // stand as a narrow column in the wide panel the viewer gives it.
    let steps = memory.len() / dims.max(1);
    rec.static_heatmap(
        &paths::vision_memory(suite, episode, policy, seed),
        dims,
        steps,
        &transpose(memory, steps, dims),
        ["memory dim", "step"],
        [-1.0, 1.0],
    )
}

/// The `cols x rows` transpose of a row-major `rows x cols` matrix.
fn transpose(m: &[f32], rows: usize, cols: usize) -> Vec<f32> {
    (0..cols)
        .flat_map(|c| (0..rows).map(move |r| m[r * cols + c]))
        .collect()
}

/// The camera image, greyed, under a hot overlay of the input saliency: red-yellow
/// where the action mean is most sensitive to the pixel.
fn overlay(rgb: &[u8], look: &[f32]) -> Vec<u8> {
    rgb.chunks_exact(3)
        .zip(look)
        .flat_map(|(p, &s)| {
            let grey = (p[0] as f32 * 0.3 + p[1] as f32 * 0.59 + p[2] as f32 * 0.11) * 0.6;
            // A square root spreads the map: a few pixels often carry most of the gradient.
            let a = s.clamp(0.0, 1.0).sqrt();
            let heat = [255.0, 255.0 * a, 40.0 * a];
            (0..3).map(move |c| ((1.0 - a) * grey + a * heat[c]).round().clamp(0.0, 255.0) as u8)
        })
        .collect()
}

/// The apartment from above: walls dark, rooms' floors in their wall colour (faint),
/// furniture in its colour, the goal.
fn draw_apartment(
    rec: &Recorder,
    entity: &str,
    a: &Apartment,
    goal: [f64; 2],
    goal_radius: f64,
) -> Result<()> {
    let walls = a.walls();
    rec.static_boxes(
        &format!("{entity}/walls"),
        &walls.iter().map(|w| w.center()).collect::<Vec<_>>(),
        &walls.iter().map(|w| w.half_extents()).collect::<Vec<_>>(),
        &vec![[70, 70, 70]; walls.len()],
        &vec!["wall".to_owned(); walls.len()],
    )?;
    let boxes: Vec<_> = a
        .furniture
        .iter()
        .filter_map(|f| match f.footprint {
            Footprint::Rect(r) => Some((r, f)),
            Footprint::Disc { .. } => None,
        })
        .collect();
    rec.static_boxes(
        &format!("{entity}/furniture"),
        &boxes.iter().map(|(r, _)| r.center()).collect::<Vec<_>>(),
        &boxes
            .iter()
            .map(|(r, _)| r.half_extents())
            .collect::<Vec<_>>(),
        &boxes
            .iter()
            .map(|(_, f)| display(f.color))
            .collect::<Vec<_>>(),
        &boxes
            .iter()
            .map(|(_, f)| f.name.clone())
            .collect::<Vec<_>>(),
    )?;
    for f in &a.furniture {
        if let Footprint::Disc { center, radius } = f.footprint {
            rec.static_points(
                &format!("{entity}/{}", f.name),
                &[center],
                &[display(f.color)],
                radius,
                &[],
            )?;
        }
    }
    rec.static_points(
        &format!("{entity}/goal"),
        &[[goal[0] as f32, goal[1] as f32]],
        &[[0, 200, 0]],
        goal_radius as f32,
        &["goal"],
    )
}

#[cfg(test)]
mod tests {
    use super::transpose;

    #[test]
    fn transpose_puts_each_column_in_a_row() {
        // Two steps of three dimensions become three dimensions of two steps.
        let m = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0];
        assert_eq!(transpose(&m, 2, 3), vec![1.0, 4.0, 2.0, 5.0, 3.0, 6.0]);
    }
}
