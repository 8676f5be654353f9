//! Writing a grid run to its recording: the map, each seed's greedy path, memory heat
//! map, saliency and Moore machine, the training curves and their means, the results.

use super::outcome::{JobOutcome, CURVES};
use crate::analysis::{MooreMachine, Node};
use crate::error::Result;
use crate::record::blueprint::{layout, LayoutSpec, MachineViews};
use crate::record::style::method_color;
use crate::record::{paths, GraphNode, Recorder, Rgb};
use crate::run::summary::{record_curves, record_results};
use crate::run::SeedResult;
use crate::scenario::{GridConfig, Scenario};

/// Writes the whole grid recording and moves it to its final name.
pub fn record(
    scenario: &Scenario,
    grid: &GridConfig,
    outcomes: &[JobOutcome],
    results: &[SeedResult],
    summary_md: &str,
    live: Option<&crate::record::live::Live>,
) -> Result<std::path::PathBuf> {
    let seeds: Vec<u64> = scenario.seeds.iter().collect();
    let rec = Recorder::create(
        &scenario.record.path,
        &scenario.name,
        scenario.record.recording_id.as_deref(),
        layout(&LayoutSpec {
            methods: &scenario.train.methods,
            seeds: &seeds,
            curves: &CURVES,
            machines: Some(MachineViews {
                found: "Moore machine",
                minimised: "minimised Moore machine",
                known: None,
            }),
            result_bars: &[("memory_states", "memory states per seed")],
        }),
        live,
    )?;
    record_map(&rec, grid)?;
    let n_seeds = seeds.len() as f32;
    for (k, run) in outcomes.iter().enumerate() {
        let (m, seed) = (run.job.method, run.job.seed);
        let color = method_color(m);
        // Seeds that found the same path would hide each other: shift each a little.
        let idx = (k % seeds.len()) as f32;
        let shift = 0.3 * (idx - (n_seeds - 1.0) / 2.0) / n_seeds.max(1.0);
        let points: Vec<[f32; 2]> = run
            .greedy
            .cells
            .iter()
            .map(|c| [c[1] as f32 + shift, c[0] as f32 + shift])
            .collect();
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
        rec.static_heatmap(
            &paths::memory_activation(m, seed),
            run.greedy.memory.len() / d,
            d,
            &run.greedy.memory,
            ["step", "memory dim"],
            [0.0, 1.0],
        )?;
        rec.static_bars(&paths::saliency(m, seed), &run.saliency, color)?;
        let c = &run.trained.checkpoint;
        rec.bars_per_epoch(
            &paths::saliency_over_epochs(m, seed),
            &c.saliency_epochs,
            &c.saliency,
            color,
        )?;
        let (nodes, edges) = machine_graph(&run.greedy.machine, color);
        rec.static_graph(&paths::machine(m, seed), &nodes, &edges)?;
        let minimal = run.minimal.as_machine(&run.greedy.machine);
        let (nodes, edges) = machine_graph(&minimal, color);
        rec.static_graph(&paths::minimal_machine(m, seed), &nodes, &edges)?;
    }
    record_curves(
        &rec,
        &scenario.train.methods,
        outcomes,
        (&CURVES, scenario.train.epochs),
        |o, metric| o.curve(metric).to_vec(),
    )?;
    record_results(&rec, &scenario.train.methods, results, &["memory_states"])?;
    rec.markdown(paths::SUMMARY, summary_md)?;
    rec.finish()
}

fn record_map(rec: &Recorder, grid: &GridConfig) -> Result<()> {
    let (rows, cols) = (grid.rows as f32, grid.cols as f32);
    let mut lines = Vec::new();
    for r in 0..=grid.rows {
        let y = r as f32 + 0.5;
        lines.push(vec![[0.5, y], [cols + 0.5, y]]);
    }
    for c in 0..=grid.cols {
        let x = c as f32 + 0.5;
        lines.push(vec![[x, 0.5], [x, rows + 0.5]]);
    }
    let map = paths::map();
    rec.static_lines(&format!("{map}/cells"), &lines, [150, 150, 150], 0.01)?;
    let at = |c: [i32; 2]| [c[1] as f32, c[0] as f32];
    rec.static_points(
        &format!("{map}/markers"),
        &[at(grid.start), at(grid.goal)],
        &[[120, 120, 120], [60, 190, 80]],
        0.42,
        &["start", "goal"],
    )?;
    if !grid.obstacles.is_empty() {
        let pts: Vec<[f32; 2]> = grid.obstacles.iter().map(|&c| at(c)).collect();
        rec.static_points(
            &format!("{map}/obstacles"),
            &pts,
            &vec![[60, 60, 60]; pts.len()],
            0.45,
            &[],
        )?;
    }
    Ok(())
}

/// The machine as a graph: state nodes in visiting order, and one small node per
/// transition carrying its observation label (rerun's graph edges have no labels).
fn machine_graph(machine: &MooreMachine, color: Rgb) -> (Vec<GraphNode>, Vec<(String, String)>) {
    let mut order: Vec<Node> = Vec::new();
    for &n in &machine.sequence {
        if !order.contains(&n) {
            order.push(n);
        }
    }
    let pos = |n: Node| -> [f32; 2] {
        let i = order.iter().position(|&o| o == n).unwrap_or(0);
        [160.0 * i as f32, 0.0]
    };
    let id = |n: Node| match n {
        Node::Start => "S".to_owned(),
        Node::Terminal => "T".to_owned(),
        Node::Memory(i) => format!("m{i}"),
    };
    let mut nodes: Vec<GraphNode> = order
        .iter()
        .map(|&n| GraphNode {
            id: id(n),
            label: machine.node_label(n),
            position: pos(n),
            color: match n {
                Node::Memory(_) => color,
                _ => [140, 140, 140],
            },
            radius: 18.0,
        })
        .collect();
    let mut edges = Vec::new();
    for (k, (from, obs, to)) in machine.transitions.iter().enumerate() {
        let (a, b) = (pos(*from), pos(*to));
        let forward = b[0] > a[0];
        let bend = if forward {
            -45.0
        } else {
            45.0 + 12.0 * (k % 3) as f32
        };
        let label_id = format!("{}->{}", id(*from), id(*to));
        nodes.push(GraphNode {
            id: label_id.clone(),
            label: obs.clone(),
            position: [(a[0] + b[0]) / 2.0, bend],
            color: [200, 200, 200],
            radius: 4.0,
        });
        edges.push((id(*from), label_id.clone()));
        edges.push((label_id, id(*to)));
    }
    (nodes, edges)
}
