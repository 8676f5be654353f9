//! The grid scenario (paper section 5.1): train PG and AMR-PG on every seed, recover
//! each policy's Moore machine, print the table and write the recording.

use super::{jobs, progress, run_jobs, Job, RunOptions, RunSummary, SeedResult};
use crate::analysis::{effective_dimension, saliency, stats, MooreMachine, TraceStep};
use crate::env::grid::{GridBatch, ACTION_NAMES, OBS_DIM};
use crate::env::Env;
use crate::error::{Error, Result};
use crate::policy::{Activation, Architecture, Categorical, Tape};
use crate::record::blueprint::{layout, LayoutSpec};
use crate::record::{paths, GraphNode, Recorder, Rgb, SeriesStyle};
use crate::report;
use crate::scenario::{EnvConfig, GridConfig, Method, Scenario};
use crate::train::{rollout, Actions, Learner, Rollouts};
use rand::rngs::StdRng;
use rand::SeedableRng;
use std::time::Instant;

/// Colour of each method in every view (the paper's figure 4: PG orange, AMR-PG blue).
pub fn method_color(m: Method) -> Rgb {
    match m {
        Method::Pg => [235, 130, 30],
        Method::Amr => [40, 110, 230],
    }
}

/// A lighter shade of a method's colour, for the per-seed curves behind the mean.
fn faded(c: Rgb) -> Rgb {
    c.map(|v| ((v as u16 + 2 * 255) / 3) as u8)
}

/// Training curves of a grid run: `(metric, title)`.
pub const CURVES: [(&str, &str); 4] = [
    ("cost", "Mean trajectory cost (sampled rollouts)"),
    (
        "group_lasso",
        "sqrt(g) ||W_m||_2,1 (penalty without lambda)",
    ),
    ("effective_dims", "Effective memory dimension (100x rule)"),
    ("memory_states", "Memory states of the greedy policy"),
];

/// The network of section 5.1: `[y; m] -> softmax(beta W_m [y; m]) = m -> linear -> softmax`.
pub fn architecture(scenario: &Scenario) -> Architecture {
    Architecture::new(
        OBS_DIM,
        &[],
        scenario.policy.memory_dim,
        Activation::Softmax {
            beta: scenario.policy.beta,
        },
        ACTION_NAMES.len(),
    )
}

/// `m_{-1}`: one-hot on memory state 0, the start state S.
pub fn initial_memory(memory_dim: usize) -> Vec<f32> {
    let mut m = vec![0.0; memory_dim];
    m[0] = 1.0;
    m
}

/// One greedy episode, read as a Moore machine.
#[derive(Clone, Debug)]
pub struct GreedyEpisode {
    /// Cells visited, `x_0 .. x_T`.
    pub cells: Vec<[i32; 2]>,
    /// `m_t` for every step, row-major `T x D`.
    pub memory: Vec<f32>,
    /// The recovered machine.
    pub machine: MooreMachine,
    /// Trajectory cost.
    pub cost: f64,
    /// Whether the goal was reached.
    pub success: bool,
}

/// Runs the greedy policy (argmax memory is read off, argmax action is taken) once.
pub fn greedy_episode(
    grid: &GridConfig,
    arch: &Architecture,
    params: &[f32],
    initial: &[f32],
) -> GreedyEpisode {
    let mut env = GridBatch::new(grid, 1);
    let horizon = env.horizon();
    let mut tape = Tape::new(arch, 1, horizon);
    let mut out = Rollouts::new(1, horizon, OBS_DIM);
    let mut cells = Vec::with_capacity(horizon + 1);
    let mut labels = Vec::with_capacity(horizon + 1);
    let mut y = [0.0f32; OBS_DIM];
    rollout(
        &mut env,
        &Categorical {
            n: ACTION_NAMES.len(),
        },
        arch,
        params,
        &mut tape,
        initial,
        Actions::<StdRng, usize>::Greedy,
        &mut out,
        |_, e| {
            cells.push(e.cell(0));
            e.observe(0, &mut y);
            labels.push(observation_label(&y));
        },
    );
    let d = arch.memory_dim;
    let mut memory = Vec::with_capacity(horizon * d);
    let mut trace = Vec::with_capacity(horizon);
    for t in 0..horizon {
        let m = tape.memory_row(arch, t, 0);
        memory.extend_from_slice(m);
        trace.push(TraceStep {
            observation: labels[t].clone(),
            memory: argmax(m),
            action: ACTION_NAMES[out.actions[t]].to_owned(),
            chosen: out.chosen[t],
        });
    }
    let success = out.at_goal[0];
    // The goal is observed in the state reached last; that observation leads to T.
    let goal_label = labels.last().cloned().unwrap_or_default();
    GreedyEpisode {
        machine: MooreMachine::from_trace(&trace, success.then_some(goal_label.as_str())),
        cells,
        memory,
        cost: out.costs[0],
        success,
    }
}

/// `y=0` / `y=1` for the goal indicator, plus the neighbour bits when any is set.
fn observation_label(y: &[f32; OBS_DIM]) -> String {
    let goal = if y[0] > 0.5 { "y=1" } else { "y=0" };
    if y[1..].iter().all(|&v| v == 0.0) {
        goal.to_owned()
    } else {
        let bits: String = y[1..]
            .iter()
            .map(|&v| if v > 0.5 { '1' } else { '0' })
            .collect();
        format!("{goal} occ={bits}")
    }
}

fn argmax(v: &[f32]) -> usize {
    let mut best = 0;
    for (i, &x) in v.iter().enumerate() {
        if x > v[best] {
            best = i;
        }
    }
    best
}

/// Everything one (method, seed) job produced.
#[derive(Clone, Debug)]
pub struct TrainedRun {
    /// Which job.
    pub job: Job,
    /// Epoch index of every curve point.
    pub epochs: Vec<i64>,
    /// Curves in the order of [`CURVES`].
    pub curves: [Vec<f64>; 4],
    /// Epochs at which saliency was snapshot.
    pub saliency_epochs: Vec<i64>,
    /// The snapshots.
    pub saliency_history: Vec<Vec<f64>>,
    /// Final saliency per memory dimension.
    pub saliency: Vec<f64>,
    /// Final effective memory dimension.
    pub effective_dims: usize,
    /// The final greedy episode.
    pub greedy: GreedyEpisode,
}

/// Trains one method on one seed.
pub fn train_one(
    scenario: &Scenario,
    job: &Job,
    on_epoch: &(dyn Fn() + Sync),
) -> Result<TrainedRun> {
    let EnvConfig::Grid(grid) = &scenario.env else {
        unreachable!("grid jobs run grid scenarios");
    };
    let arch = architecture(scenario);
    let tc = &scenario.train;
    // The one RNG of this job: it draws the initial weights, then every action.
    let mut rng = StdRng::seed_from_u64(job.seed);
    let params = arch.init_params::<f32>(&mut rng);
    let initial = initial_memory(arch.memory_dim);
    let mut learner = Learner::new(
        arch.clone(),
        params,
        Categorical {
            n: ACTION_NAMES.len(),
        },
        super::learner_config(tc, job.method),
        initial.clone(),
        tc.rollouts,
        grid.horizon,
    );
    let mut env = GridBatch::new(grid, tc.rollouts);
    let cols = arch.layers[arch.memory_layer()].inputs;
    let cutoff = scenario.analysis.saliency_cutoff;
    let mut run = TrainedRun {
        job: *job,
        epochs: Vec::with_capacity(tc.epochs),
        curves: Default::default(),
        saliency_epochs: Vec::new(),
        saliency_history: Vec::new(),
        saliency: Vec::new(),
        effective_dims: 0,
        greedy: greedy_episode(grid, &arch, &learner.params, &initial),
    };
    for epoch in 0..tc.epochs {
        let stats = learner
            .epoch(&mut env, &mut rng)
            .map_err(|what| Error::NonFinite {
                job: job.label(),
                epoch,
                what,
            })?;
        let sal = saliency(learner.memory_weights(), cols);
        let greedy = greedy_episode(grid, &arch, &learner.params, &initial);
        run.epochs.push(epoch as i64);
        run.curves[0].push(stats.mean_cost);
        run.curves[1].push(stats.group_lasso);
        run.curves[2].push(effective_dimension(&sal, cutoff) as f64);
        run.curves[3].push(greedy.machine.memory_states() as f64);
        if epoch % scenario.record.saliency_every == 0 || epoch + 1 == tc.epochs {
            run.saliency_epochs.push(epoch as i64);
            run.saliency_history.push(sal.clone());
        }
        run.greedy = greedy;
        run.saliency = sal;
        on_epoch();
    }
    run.effective_dims = effective_dimension(&run.saliency, cutoff);
    Ok(run)
}

/// The per-seed metrics recorded under `results/{method}/`.
pub fn seed_result(run: &TrainedRun) -> SeedResult {
    SeedResult {
        method: run.job.method,
        seed: run.job.seed,
        metrics: vec![
            (
                "memory_states".into(),
                run.greedy.machine.memory_states() as f64,
            ),
            ("cost".into(), run.greedy.cost),
            ("success".into(), if run.greedy.success { 1.0 } else { 0.0 }),
            ("effective_dims".into(), run.effective_dims as f64),
        ],
    }
}

/// One line per method, e.g. `AMR-PG: 2-state machine in 20/20 seeds; ...`.
pub fn verdict(method: Method, runs: &[&TrainedRun]) -> String {
    let states: Vec<f64> = runs
        .iter()
        .map(|r| r.greedy.machine.memory_states() as f64)
        .collect();
    let n = runs.len();
    let two = runs
        .iter()
        .filter(|r| r.greedy.machine.memory_states() == 2 && r.greedy.success)
        .count();
    let goal = runs.iter().filter(|r| r.greedy.success).count();
    let (mean, _) = stats::mean_std(&states);
    let min = states.iter().copied().fold(f64::INFINITY, f64::min);
    let max = states.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    format!(
        "{}: 2-state machine reaching the goal in {two}/{n} seeds; {}-{} states, mean {mean:.2}; goal reached in {goal}/{n}",
        method.label(),
        min,
        max
    )
}

/// Trains, reports and records the grid scenario.
pub fn run(scenario: &Scenario, options: &RunOptions) -> Result<RunSummary> {
    let started = Instant::now();
    let EnvConfig::Grid(grid) = &scenario.env else {
        unreachable!("run_scenario dispatches on the environment");
    };
    let jobs = jobs(scenario);
    let bar = progress((jobs.len() * scenario.train.epochs) as u64, options.quiet);
    bar.set_message(format!("{}: {} jobs", scenario.name, jobs.len()));
    let tick = || bar.inc(1);
    // The grid's network is too small for row shards to pay: job workers only.
    let (workers, _) = super::thread_split(options.threads, jobs.len());
    let runs = run_jobs(&jobs, workers, |job| train_one(scenario, job, &tick))?;
    bar.finish_and_clear();

    let results: Vec<SeedResult> = runs.iter().map(seed_result).collect();
    let verdicts: Vec<String> = scenario
        .train
        .methods
        .iter()
        .map(|&m| {
            let rs: Vec<&TrainedRun> = runs.iter().filter(|r| r.job.method == m).collect();
            verdict(m, &rs)
        })
        .collect();
    let tables = report::grid_tables(scenario, &runs);
    let elapsed = started.elapsed();
    let summary_md = report::grid_markdown(scenario, &tables, &verdicts, elapsed);

    super::finish(started, results, verdicts, &tables, options.quiet, |r| {
        record(scenario, grid, &runs, r, &summary_md)
    })
}

fn record(
    scenario: &Scenario,
    grid: &GridConfig,
    runs: &[TrainedRun],
    results: &[SeedResult],
    summary_md: &str,
) -> Result<std::path::PathBuf> {
    let seeds: Vec<u64> = scenario.seeds.iter().collect();
    let rec = Recorder::create(
        &scenario.record.path,
        &scenario.name,
        layout(&LayoutSpec {
            methods: &scenario.train.methods,
            seeds: &seeds,
            curves: &CURVES,
            machines: true,
            result_bars: &[("memory_states", "memory states per seed")],
        }),
    )?;
    record_map(&rec, grid)?;
    let n_seeds = seeds.len() as f32;
    for (k, run) in runs.iter().enumerate() {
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
        rec.bars_per_epoch(
            &paths::saliency_over_epochs(m, seed),
            &run.saliency_epochs,
            &run.saliency_history,
            color,
        )?;
        let (nodes, edges) = machine_graph(&run.greedy.machine, color);
        rec.static_graph(&paths::machine(m, seed), &nodes, &edges)?;
        for (i, (metric, _)) in CURVES.iter().enumerate() {
            // One legend name per method: the plot legend groups series by name.
            rec.curve(
                &paths::curve(metric, m, seed),
                paths::EPOCH,
                &run.epochs,
                &run.curves[i],
                &SeriesStyle {
                    name: m.label().to_string(),
                    color: faded(color),
                    width: 1.0,
                },
            )?;
        }
    }
    for &m in &scenario.train.methods {
        let mine: Vec<&TrainedRun> = runs.iter().filter(|r| r.job.method == m).collect();
        for (i, (metric, _)) in CURVES.iter().enumerate() {
            let mean: Vec<f64> = (0..mine[0].epochs.len())
                .map(|e| mine.iter().map(|r| r.curves[i][e]).sum::<f64>() / mine.len() as f64)
                .collect();
            rec.curve(
                &paths::curve_mean(metric, m),
                paths::EPOCH,
                &mine[0].epochs,
                &mean,
                &SeriesStyle {
                    name: format!("{} mean over {} seeds", m.label(), mine.len()),
                    color: method_color(m),
                    width: 3.0,
                },
            )?;
        }
    }
    super::record_results(&rec, &scenario.train.methods, results, &["memory_states"])?;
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
    use crate::analysis::Node;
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
        crate::analysis::Node::Start => "S".to_owned(),
        crate::analysis::Node::Terminal => "T".to_owned(),
        crate::analysis::Node::Memory(i) => format!("m{i}"),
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
