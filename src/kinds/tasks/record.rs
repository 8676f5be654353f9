//! Writing a task run to its recording: the task drawn (the T-maze's corridor and each
//! seed's walk; the symbol stream, the rewarded actions and each seed's actions along
//! the step timeline), each seed's memory heat map, saliency, carried machine and its
//! minimisation beside the machine the task is known to need, the training curves and
//! their means, the results.

use super::answer::{self, Machine};
use super::outcome::{JobOutcome, CURVES};
use crate::error::Result;
use crate::record::blueprint::{layout, LayoutSpec, MachineViews};
use crate::record::style::method_color;
use crate::record::{paths, GraphNode, Recorder, Rgb};
use crate::run::summary::{record_curves, record_results};
use crate::run::SeedResult;
use crate::scenario::{Scenario, Task, TasksConfig};

/// Colours of the actions a state emits, in action order.
const ACTION_COLORS: [Rgb; 8] = [
    [66, 133, 244],
    [219, 68, 55],
    [244, 180, 0],
    [15, 157, 88],
    [171, 71, 188],
    [0, 172, 193],
    [255, 112, 67],
    [120, 144, 156],
];

/// Writes the whole task recording and moves it to its final name.
pub fn record(
    scenario: &Scenario,
    cfg: &TasksConfig,
    outcomes: &[JobOutcome],
    results: &[SeedResult],
    summary_md: &str,
    live: Option<&crate::record::live::Live>,
) -> Result<std::path::PathBuf> {
    let task = cfg.task;
    let seeds: Vec<u64> = scenario.seeds.iter().collect();
    let known_title = format!(
        "{}: the known minimal machine ({} carried states)",
        task.label(),
        task.minimal_states()
    );
    let rec = Recorder::create(
        &scenario.record.path,
        &scenario.name,
        scenario.record.recording_id.as_deref(),
        layout(&LayoutSpec {
            methods: &scenario.train.methods,
            seeds: &seeds,
            curves: &CURVES,
            machines: Some(MachineViews {
                found: "carried machine (quantised m_{t-1})",
                minimised: "minimised carried machine",
                known: Some(&known_title),
            }),
            result_bars: &[("carried_states", "carried states per seed")],
        }),
        live,
    )?;
    // The T-maze's up arm up, the symbol strips' higher symbols higher: the views'
    // origin is `world`, so the mirror goes on the subtrees below it.
    rec.y_up(&paths::map())?;
    for &m in &scenario.train.methods {
        rec.y_up(&paths::world_method(m))?;
    }
    if let Some(first) = outcomes.first() {
        record_task(&rec, task, first)?;
    }
    let (nodes, edges) = graph(task, &answer::known(task));
    rec.static_graph(&paths::known_machine(), &nodes, &edges)?;
    for run in outcomes {
        let (m, seed) = (run.job.method, run.job.seed);
        let color = method_color(m);
        let points = walk(task, run);
        rec.static_lines(
            &paths::path(m, seed),
            std::slice::from_ref(&points),
            color,
            0.04,
        )?;
        rec.point_per_step(
            &paths::robot(m, seed),
            &points,
            color,
            0.18,
            Some(scenario.train.epochs as i64 - 1),
        )?;
        let d = scenario.policy.memory_dim;
        let memory = first_episode_memory(run);
        rec.static_heatmap(
            &paths::memory_activation(m, seed),
            memory.len() / d,
            d,
            &memory,
            ["step", "memory dim"],
            [-1.0, 1.0],
        )?;
        rec.static_bars(&paths::saliency(m, seed), &run.saliency, color)?;
        let c = &run.trained.checkpoint;
        rec.bars_per_epoch(
            &paths::saliency_over_epochs(m, seed),
            &c.saliency_epochs,
            &c.saliency,
            color,
        )?;
        let (nodes, edges) = graph(task, &found(run, false));
        rec.static_graph(&paths::machine(m, seed), &nodes, &edges)?;
        let (nodes, edges) = graph(task, &found(run, true));
        rec.static_graph(&paths::minimal_machine(m, seed), &nodes, &edges)?;
    }
    record_curves(
        &rec,
        &scenario.train.methods,
        outcomes,
        (&CURVES, scenario.train.epochs),
        |o, metric| o.curve(metric).to_vec(),
    )?;
    record_results(&rec, &scenario.train.methods, results, &["carried_states"])?;
    rec.markdown(paths::SUMMARY, summary_md)?;
    rec.finish()
}

/// Steps the first recorded episode ran.
fn first_steps(run: &JobOutcome) -> usize {
    let p = &run.trace;
    (0..p.horizon).filter(|&t| p.live[t * p.batch]).count()
}

fn first_episode_memory(run: &JobOutcome) -> Vec<f32> {
    (0..first_steps(run))
        .flat_map(|t| run.trace.memory_at(t, 0).to_vec())
        .collect()
}

/// The first recorded episode as points, one per step: the T-maze's cells (the arms at
/// the junction one row up and down), or `(step, action)` for the symbol tasks.
fn walk(task: Task, run: &JobOutcome) -> Vec<[f32; 2]> {
    let p = &run.trace;
    let mut points = Vec::new();
    let mut cell = 0usize;
    for t in 0..first_steps(run) {
        let a = p.actions[t * p.batch];
        match task {
            Task::TMaze { length } => {
                points.push([cell as f32, 0.0]);
                if cell < length && a == crate::env::tasks::FORWARD {
                    cell += 1;
                } else if cell == length && a != crate::env::tasks::FORWARD {
                    let arm = if a == crate::env::tasks::UP {
                        1.0
                    } else {
                        -1.0
                    };
                    points.push([cell as f32, arm]);
                }
            }
            _ => points.push([t as f32, a as f32]),
        }
    }
    points
}

/// The task as the first recorded episode shows it (the same episode for every run):
/// the T-maze's corridor and its cue, or the symbols shown and the actions rewarded.
fn record_task(rec: &Recorder, task: Task, first: &JobOutcome) -> Result<()> {
    let map = paths::map();
    let p = &first.trace;
    match task {
        Task::TMaze { length } => {
            let l = length as f32;
            rec.static_lines(
                &format!("{map}/corridor"),
                &[vec![[-0.5, 0.0], [l, 0.0]], vec![[l, -1.0], [l, 1.0]]],
                [150, 150, 150],
                0.3,
            )?;
            let cue = first.symbols[0][0];
            rec.static_points(
                &format!("{map}/markers"),
                &[[0.0, 0.0], [l, 1.0], [l, -1.0]],
                &[[120, 120, 120], ACTION_COLORS[1], ACTION_COLORS[2]],
                0.35,
                &[if cue == 0 { "cue: up" } else { "cue: down" }, "up", "down"],
            )?;
        }
        _ => {
            let steps = first_steps(first);
            let shown: Vec<[f32; 2]> = (0..steps)
                .map(|t| [t as f32, (p.observations[t * p.batch] % 4) as f32])
                .collect();
            rec.static_points(
                &format!("{map}/symbols"),
                &shown,
                &vec![[150, 150, 150]; shown.len()],
                0.12,
                &[],
            )?;
            let rewarded: Vec<[f32; 2]> = (0..steps)
                .filter_map(|t| p.targets[t * p.batch].map(|a| [t as f32, a as f32]))
                .collect();
            rec.static_points(
                &format!("{map}/rewarded"),
                &rewarded,
                &vec![[60, 190, 80]; rewarded.len()],
                0.3,
                &[],
            )?;
        }
    }
    Ok(())
}

/// The machine a run's greedy policy carries: its table over the quantised memories,
/// or (`minimised`) over their classes.
fn found(run: &JobOutcome, minimised: bool) -> Machine {
    let c = &run.carried;
    if minimised {
        return Machine {
            states: (0..c.minimised.count).map(|k| format!("q{k}")).collect(),
            transitions: c.transitions(),
        };
    }
    let mut transitions = Vec::new();
    for s in 0..c.machine.states() {
        for o in 0..crate::analysis::carried::OBSERVATIONS {
            if let Some((a, next)) = c.machine.step(s, o) {
                transitions.push((s, o, a, next));
            }
        }
    }
    Machine {
        states: (0..c.machine.states()).map(|k| format!("m{k}")).collect(),
        transitions,
    }
}

/// A machine as a graph: states on a circle, coloured by the action they emit most,
/// and one small node per transition carrying `observation / action` (rerun's graph
/// edges have no labels).
fn graph(task: Task, m: &Machine) -> (Vec<GraphNode>, Vec<(String, String)>) {
    let n = m.states.len().max(1);
    let radius = 80.0 + 30.0 * n as f32;
    let pos = |s: usize| {
        let a = std::f32::consts::TAU * s as f32 / n as f32;
        [radius * a.cos(), radius * a.sin()]
    };
    let mut nodes: Vec<GraphNode> = (0..m.states.len())
        .map(|s| {
            let mut counts = [0usize; 8];
            for t in m.transitions.iter().filter(|t| t.0 == s) {
                counts[t.2.min(7)] += 1;
            }
            let top = (0..8)
                .max_by_key(|&a| (counts[a], usize::MAX - a))
                .unwrap_or(0);
            GraphNode {
                id: format!("s{s}"),
                label: m.states[s].clone(),
                position: pos(s),
                color: ACTION_COLORS[top],
                radius: 18.0,
            }
        })
        .collect();
    let mut edges = Vec::new();
    for &(from, o, a, to) in &m.transitions {
        let (p, q) = (pos(from), pos(to));
        // Self-loops and pairs of opposite edges would overlap: push the label out.
        let out = if from == to { 1.35 } else { 0.55 };
        let mid = [(p[0] + q[0]) / 2.0, (p[1] + q[1]) / 2.0];
        let label = [
            mid[0] * out + 12.0 * (o as f32 - 1.5),
            mid[1] * out + 12.0 * (o as f32 - 1.5),
        ];
        let id = format!("s{from}-{o}");
        nodes.push(GraphNode {
            id: id.clone(),
            label: format!(
                "{} / {}",
                answer::observation_name(task, o),
                answer::action_name(task, a)
            ),
            position: label,
            color: [200, 200, 200],
            radius: 4.0,
        });
        edges.push((format!("s{from}"), id.clone()));
        edges.push((id, format!("s{to}")));
    }
    (nodes, edges)
}
