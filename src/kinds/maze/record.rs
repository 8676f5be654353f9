//! Writing a maze run to its recording: curves, saliency, sampled training rollouts,
//! and each recorded evaluation episode step by step (path, pose, coloured rays,
//! memory heat map, the most salient dimensions).

use super::outcome::{JobOutcome, CURVES};
use crate::env::maze::{palette, Placement};
use crate::env::robot::Pose;
use crate::error::Result;
use crate::record::blueprint::{maze_layout, MazeLayoutSpec};
use crate::record::style::{display, method_color, PRUNED_COLOR, SALIENT_COLORS, TUNED_COLOR};
use crate::record::{paths, Recorder, Segment, SeriesStyle};
use crate::run::driver::Run;
use crate::run::summary::{record_results, record_training};
use crate::run::SeedResult;
use crate::scenario::MazeConfig;

/// Writes the whole recording and moves it to its final name.
pub fn record(
    run: &Run<'_, super::Maze>,
    outcomes: &[JobOutcome],
    results: &[SeedResult],
    summary_md: &str,
) -> Result<std::path::PathBuf> {
    let (scenario, cfg, sets, arch) = (run.scenario, run.cfg, run.world, run.arch);
    let live = run.options.live.as_deref();
    let seeds: Vec<u64> = scenario.seeds.iter().collect();
    let suites: Vec<&str> = cfg.suites.iter().map(|s| s.name.as_str()).collect();
    // The first seed's reduced policies get columns of their own in the suite tabs.
    let mut reduced = Vec::new();
    for o in outcomes.iter().filter(|o| o.job.seed == seeds[0]) {
        let Some(p) = &o.pruned else { continue };
        let m = o.job.method;
        reduced.push((
            paths::pruned(m),
            format!("{} pruned to {}", m.label(), p.memory_dim()),
        ));
        if p.tuned.is_some() {
            reduced.push((
                paths::tuned(m),
                format!("{} pruned to {}, fine-tuned", m.label(), p.memory_dim()),
            ));
        }
    }
    let rec = Recorder::create(
        &scenario.record.path,
        &scenario.name,
        scenario.record.recording_id.as_deref(),
        maze_layout(&MazeLayoutSpec {
            methods: &scenario.train.methods,
            seed: seeds[0],
            suites: &suites,
            curves: &CURVES,
            reduced: &reduced,
            first: cfg.first_tab.as_deref(),
        }),
        live,
    )?;
    let last_epoch = scenario.train.epochs as i64 - 1;
    rec.y_up(paths::WORLD)?;
    rec.y_up("training")?;
    // Static maps: the bare arena for training samples, each recorded maze per suite.
    let walls_only = Placement {
        obstacles: Vec::new(),
    };
    record_map(
        &rec,
        paths::TRAINING_MAP,
        cfg,
        &walls_only,
        &palette(cfg, None),
        false,
    )?;
    let k = scenario.record.episodes;
    for s in &cfg.suites {
        let (placements, _) = sets.get(s.mazes);
        for (i, l) in placements.iter().take(k).enumerate() {
            record_map(
                &rec,
                &paths::suite_map(&s.name, i),
                cfg,
                l,
                &palette(cfg, Some(s)),
                true,
            )?;
        }
    }
    for o in outcomes {
        let (m, seed) = (o.job.method, o.job.seed);
        let color = method_color(m);
        let c = &o.trained.checkpoint;
        record_training(&rec, (m, seed), c, &o.saliency, 0.04)?;
        let all: Vec<usize> = (0..arch.memory_dim).collect();
        let full = Policy {
            key: m.key().to_owned(),
            color,
            saliency: &o.saliency,
            dims: &all,
        };
        record_episodes(&rec, cfg, &full, seed, &o.suites, last_epoch)?;
        let Some(p) = &o.pruned else { continue };
        let pruned = Policy {
            key: paths::pruned(m),
            color: PRUNED_COLOR,
            saliency: &p.saliency,
            dims: &p.kept,
        };
        let runs = p.suites.iter().map(|(run, _, _)| run);
        record_episodes(&rec, cfg, &pruned, seed, runs, last_epoch)?;
        let Some(t) = &p.tuned else { continue };
        let tuned = Policy {
            key: paths::tuned(m),
            color: TUNED_COLOR,
            saliency: &t.saliency,
            dims: &p.kept,
        };
        record_episodes(&rec, cfg, &tuned, seed, &t.suites, last_epoch)?;
        // Fine-tuning continues where training stopped, on the same epoch timeline.
        for (name, values) in &t.checkpoint.curves {
            let start = c.curves.first().map_or(0, |(_, v)| v.len()) as i64;
            let epochs: Vec<i64> = (start..start + values.len() as i64).collect();
            rec.curve(
                &paths::policy_curve(name, &tuned.key, seed),
                paths::EPOCH,
                &epochs,
                values,
                &SeriesStyle {
                    name: format!("{} seed {seed}, pruned, fine-tuned", m.label()),
                    color: TUNED_COLOR,
                    width: 1.5,
                },
            )?;
        }
    }
    record_results(&rec, &scenario.train.methods, results, &[])?;
    rec.markdown(paths::SUMMARY, summary_md)?;
    rec.finish()
}

/// A policy whose evaluation episodes are recorded: its name in entity paths, its
/// colour, its memory saliency, and the original index of each of its dimensions.
struct Policy<'a> {
    key: String,
    color: [u8; 3],
    saliency: &'a [f64],
    dims: &'a [usize],
}

/// Every detailed episode of every suite: path, robot and rays on the step timeline,
/// the memory heat map (steps x the policy's dimensions) and the four most salient
/// dimensions as lines, named by their index in the unpruned network.
fn record_episodes<'s>(
    rec: &Recorder,
    cfg: &MazeConfig,
    policy: &Policy,
    seed: u64,
    suites: impl IntoIterator<Item = &'s super::outcome::SuiteRun>,
    last_epoch: i64,
) -> Result<()> {
    let salient = top_dims(policy.saliency, 4);
    let d = policy.dims.len();
    let color = policy.color;
    for s in suites {
        for (i, det) in s.details.iter().enumerate() {
            let root = paths::episode(&s.suite, i, &policy.key, seed);
            let pts: Vec<[f32; 2]> = det.poses.iter().map(Pose::xy).collect();
            rec.static_lines(
                &format!("{root}/path"),
                std::slice::from_ref(&pts),
                color,
                0.05,
            )?;
            rec.point_per_step(
                &format!("{root}/robot"),
                &pts,
                color,
                cfg.robot.radius as f32,
                Some(last_epoch),
            )?;
            let segs: Vec<Vec<Segment>> = det
                .rays
                .iter()
                .zip(&det.poses)
                .map(|(rs, p)| {
                    rs.iter()
                        .map(|r| {
                            (
                                p.xy(),
                                r.end,
                                if r.hit {
                                    display(r.color)
                                } else {
                                    [90, 90, 90]
                                },
                            )
                        })
                        .collect()
                })
                .collect();
            rec.segments_per_step(&format!("{root}/rays"), &segs, 0.015, Some(last_epoch))?;
            let steps = det.memory.len() / d;
            rec.static_heatmap(
                &paths::episode_memory(&s.suite, i, &policy.key, seed),
                steps,
                d,
                &det.memory,
                ["step", "memory dim"],
                [-1.0, 1.0],
            )?;
            let times: Vec<i64> = (0..steps as i64).collect();
            for (rank, &j) in salient.iter().enumerate() {
                let v: Vec<f64> = (0..steps).map(|t| det.memory[t * d + j] as f64).collect();
                let dim = policy.dims[j];
                rec.curve(
                    &format!(
                        "{}/dim_{dim:03}",
                        paths::episode_salient(&s.suite, i, &policy.key, seed)
                    ),
                    paths::STEP,
                    &times,
                    &v,
                    &SeriesStyle {
                        name: format!("m[{dim}] (saliency {:.3})", policy.saliency[j]),
                        color: SALIENT_COLORS[rank],
                        width: 2.0,
                    },
                )?;
            }
        }
    }
    Ok(())
}

/// Indices of the `k` most salient dimensions, most salient first.
pub fn top_dims(saliency: &[f64], k: usize) -> Vec<usize> {
    let mut idx: Vec<usize> = (0..saliency.len()).collect();
    idx.sort_by(|&a, &b| saliency[b].total_cmp(&saliency[a]).then(a.cmp(&b)));
    idx.truncate(k);
    idx
}

fn record_map(
    rec: &Recorder,
    entity: &str,
    cfg: &MazeConfig,
    placement: &Placement,
    colors: &[[f32; 3]],
    with_obstacles: bool,
) -> Result<()> {
    let mut boxes = crate::env::maze::boxes(cfg, placement);
    if !with_obstacles {
        boxes.truncate(cfg.walls.len());
    }
    let names = crate::env::maze::surface_names(cfg);
    rec.static_boxes(
        &format!("{entity}/boxes"),
        &boxes.iter().map(|b| b.center).collect::<Vec<_>>(),
        &boxes.iter().map(|b| b.half_extents).collect::<Vec<_>>(),
        &boxes
            .iter()
            .map(|b| display(colors[b.surface]))
            .collect::<Vec<_>>(),
        &boxes
            .iter()
            .map(|b| names[b.surface].clone())
            .collect::<Vec<_>>(),
    )?;
    let goal = [cfg.goal[0] as f32, cfg.goal[1] as f32];
    rec.static_points(
        &format!("{entity}/goal"),
        &[goal],
        &[display(*colors.last().expect("goal colour"))],
        cfg.goal_radius as f32,
        &["goal"],
    )
}
