//! The layout a recording opens with: an overview tab (paths of every seed, training
//! curves, results, summary) and one tab per seed comparing the methods side by side.

use super::paths;
use crate::method::Method;
use rerun::blueprint::{
    BarChartView, Blueprint, ContainerLike, GraphView, Grid, Horizontal, Spatial2DView, Tabs,
    TensorView, TextDocumentView, TimePanel, TimeSeriesView, Vertical,
};

/// How many seeds get their own tab (the rest are still in the entity tree).
pub const MAX_SEED_TABS: usize = 20;

/// What the layout shows.
pub struct LayoutSpec<'a> {
    /// Methods, in column order.
    pub methods: &'a [Method],
    /// Seeds trained.
    pub seeds: &'a [u64],
    /// Training curves: `(metric key under curves/, view title)`.
    pub curves: &'a [(&'a str, &'a str)],
    /// The machines runs have to show, if any.
    pub machines: Option<MachineViews<'a>>,
    /// Per-seed results shown as bar charts in the overview: `(metric, title)`.
    pub result_bars: &'a [(&'a str, &'a str)],
}

/// The titles of a seed tab's machine views.
#[derive(Clone, Copy)]
pub struct MachineViews<'a> {
    /// The machine read off the greedy policy.
    pub found: &'a str,
    /// The same minimised.
    pub minimised: &'a str,
    /// The machine the task is known to need, at [`paths::known_machine`], if any.
    pub known: Option<&'a str>,
}

/// One time-series view per training-curve metric: `(metric key, title)`.
fn curve_views(curves: &[(&str, &str)]) -> Vec<ContainerLike> {
    curves
        .iter()
        .map(|(metric, title)| {
            TimeSeriesView::new(*title)
                .with_origin(paths::curve_root(metric))
                .into()
        })
        .collect()
}

/// Builds the blueprint.
pub fn layout(spec: &LayoutSpec) -> Blueprint {
    let mut tabs: Vec<ContainerLike> = vec![overview(spec)];
    for &seed in spec.seeds.iter().take(MAX_SEED_TABS) {
        tabs.push(seed_tab(spec, seed));
    }
    Blueprint::new(Tabs::new(tabs)).with_time_panel(TimePanel::new().with_timeline(paths::EPOCH))
}

fn overview(spec: &LayoutSpec) -> ContainerLike {
    let worlds: Vec<ContainerLike> = spec
        .methods
        .iter()
        .map(|&m| {
            Spatial2DView::new(format!("{}: greedy paths, all seeds", m.label()))
                .with_origin(paths::WORLD)
                .with_contents([
                    format!("+ /{}/**", paths::map()),
                    format!("+ /{}/**", paths::world_method(m)),
                ])
                .into()
        })
        .collect();
    let curves = curve_views(spec.curves);
    let mut side: Vec<ContainerLike> = vec![TextDocumentView::new("Summary")
        .with_origin(paths::SUMMARY)
        .into()];
    for (metric, title) in spec.result_bars {
        for &m in spec.methods {
            side.push(
                BarChartView::new(format!("{}: {title}", m.label()))
                    .with_origin(paths::result_bars(metric, m))
                    .into(),
            );
        }
    }
    let n_bars = side.len() - 1;
    let shares: Vec<f32> = std::iter::once(2.0 * n_bars.max(1) as f32)
        .chain(std::iter::repeat_n(1.0, n_bars))
        .collect();
    Horizontal::new([
        Vertical::new(worlds).into(),
        Grid::new(curves).with_grid_columns(2).into(),
        Vertical::new(side).with_row_shares(shares).into(),
    ])
    .with_column_shares([1.0, 2.0, 1.3])
    .with_name("Overview")
    .into()
}

fn seed_tab(spec: &LayoutSpec, seed: u64) -> ContainerLike {
    let columns: Vec<ContainerLike> = spec
        .methods
        .iter()
        .map(|&m| {
            let who = format!("{} seed {seed}", m.label());
            let mut views: Vec<ContainerLike> = vec![
                Spatial2DView::new(format!("{who}: greedy path"))
                    .with_origin(paths::WORLD)
                    .with_contents([
                        format!("+ /{}/**", paths::map()),
                        format!("+ /{}", paths::path(m, seed)),
                        format!("+ /{}", paths::robot(m, seed)),
                    ])
                    .into(),
                TensorView::new(format!("{who}: memory activation (step x dim)"))
                    .with_origin(paths::memory_activation(m, seed))
                    .into(),
                BarChartView::new(format!("{who}: memory saliency"))
                    .with_origin(paths::saliency(m, seed))
                    .into(),
            ];
            if let Some(titles) = spec.machines {
                views.push(
                    GraphView::new(format!("{who}: {}", titles.found))
                        .with_origin(paths::machine(m, seed))
                        .into(),
                );
                views.push(
                    GraphView::new(format!("{who}: {}", titles.minimised))
                        .with_origin(paths::minimal_machine(m, seed))
                        .into(),
                );
                if let Some(known) = titles.known {
                    views.push(
                        GraphView::new(known)
                            .with_origin(paths::known_machine())
                            .into(),
                    );
                }
            }
            Vertical::new(views).into()
        })
        .collect();
    Horizontal::new(columns)
        .with_name(format!("seed {seed}"))
        .into()
}

/// The overview tab of a kind with suites (training curves, the summary, each method's
/// saliency bars) and the tab of sampled training `what` (rollouts, paths) over epochs.
fn overview_and_samples(
    methods: &[Method],
    seed: u64,
    curves: &[(&str, &str)],
    summary: &str,
    what: &str,
) -> (ContainerLike, ContainerLike) {
    let saliency: Vec<ContainerLike> = methods
        .iter()
        .map(|&m| {
            BarChartView::new(format!("{} seed {seed}: memory saliency", m.label()))
                .with_origin(paths::saliency(m, seed))
                .into()
        })
        .collect();
    let overview = Horizontal::new([
        Grid::new(curve_views(curves)).with_grid_columns(2).into(),
        Vertical::new([
            TextDocumentView::new(summary)
                .with_origin(paths::SUMMARY)
                .into(),
            Horizontal::new(saliency).into(),
        ])
        .with_row_shares([2.0, 1.0])
        .into(),
    ])
    .with_column_shares([1.2, 1.0])
    .with_name("Overview")
    .into();
    let samples: Vec<ContainerLike> = methods
        .iter()
        .map(|&m| {
            Spatial2DView::new(format!(
                "{} seed {seed}: sampled training {what} (scrub the epoch timeline)",
                m.label()
            ))
            .with_origin("/")
            .with_contents([
                format!("+ /{}/**", paths::TRAINING_MAP),
                format!("+ /{}", paths::training_paths(m, seed)),
            ])
            .into()
        })
        .collect();
    let samples = Horizontal::new(samples)
        .with_name(format!("Training {what}"))
        .into();
    (overview, samples)
}

/// What the maze layout shows.
pub struct MazeLayoutSpec<'a> {
    /// Methods, in column order.
    pub methods: &'a [Method],
    /// The seed shown in the per-suite tabs.
    pub seed: u64,
    /// Suite names, one tab each.
    pub suites: &'a [&'a str],
    /// Training curves: `(metric, title)`.
    pub curves: &'a [(&'a str, &'a str)],
    /// Reduced policies shown after the methods in the suite tabs: `(name, label)`,
    /// e.g. `("amr-pruned", "AMR-PG pruned")`.
    pub reduced: &'a [(String, String)],
    /// The suite whose tab comes first (the viewer opens on it), if not the overview.
    pub first: Option<&'a str>,
}

/// The maze blueprint: overview (curves, Table 1, saliency), training rollouts over
/// epochs, then one tab per suite with maze 0 of the first seed, methods side by side.
pub fn maze_layout(spec: &MazeLayoutSpec) -> Blueprint {
    let seed = spec.seed;
    let (overview, samples) = overview_and_samples(
        spec.methods,
        seed,
        spec.curves,
        "Table 1 and verdicts",
        "rollouts",
    );
    let mut tabs: Vec<ContainerLike> = vec![overview, samples];
    for suite in spec.suites {
        let policies = spec
            .methods
            .iter()
            .map(|m| (m.key().to_owned(), m.label().to_owned()))
            .chain(spec.reduced.iter().cloned());
        let columns: Vec<ContainerLike> = policies
            .map(|(key, label)| {
                let who = format!("{label} seed {seed}, {suite}, maze 0");
                Vertical::new([
                    Spatial2DView::new(format!("{who}: path, robot, rays (step timeline)"))
                        .with_origin("/")
                        .with_contents([
                            format!("+ /{}/**", paths::suite_map(suite, 0)),
                            format!("+ /{}/**", paths::episode(suite, 0, &key, seed)),
                        ])
                        .into(),
                    TensorView::new(format!("{who}: memory activation (step x dim)"))
                        .with_origin(paths::episode_memory(suite, 0, &key, seed))
                        .into(),
                    TimeSeriesView::new(format!("{who}: most salient memory dims (step timeline)"))
                        .with_origin(paths::episode_salient(suite, 0, &key, seed))
                        .into(),
                ])
                .with_row_shares([2.0, 1.0, 1.0])
                .into()
            })
            .collect();
        let tab = Horizontal::new(columns).with_name(*suite).into();
        if spec.first == Some(*suite) {
            tabs.insert(0, tab);
        } else {
            tabs.push(tab);
        }
    }
    Blueprint::new(Tabs::new(tabs)).with_time_panel(TimePanel::new().with_timeline(paths::EPOCH))
}

/// What the vision layout shows.
pub struct VisionLayoutSpec<'a> {
    /// Methods, in column order.
    pub methods: &'a [Method],
    /// The seed shown in the per-suite tabs.
    pub seed: u64,
    /// Suite names, one tab each.
    pub suites: &'a [&'a str],
    /// Training curves: `(metric, title)`.
    pub curves: &'a [(&'a str, &'a str)],
    /// Methods whose pruned policy's path is drawn over the full one's on the map.
    pub pruned: &'a [Method],
}

/// The vision blueprint: overview (curves, table, saliency), sampled training paths,
/// then one tab per suite with episode 0 of the first seed, methods side by side:
/// what the camera saw, the depth the policy got, where it looked, the path on the
/// map and the memory heat map.
pub fn vision_layout(spec: &VisionLayoutSpec) -> Blueprint {
    let seed = spec.seed;
    let (overview, samples) = overview_and_samples(
        spec.methods,
        seed,
        spec.curves,
        "Results and verdicts",
        "paths",
    );
    let eyes = |suite: &str, with_bars: bool| -> Horizontal {
        let columns: Vec<ContainerLike> = spec
            .methods
            .iter()
            .map(|&m| {
                let who = format!("{} seed {seed}, {suite}, episode 0", m.label());
                let cam = paths::camera(suite, 0, m.key(), seed);
                let mut rows: Vec<ContainerLike> = vec![
                    Horizontal::new([
                        Spatial2DView::new(format!("{who}: camera"))
                            .with_origin(format!("/{cam}/rgb"))
                            .into(),
                        Spatial2DView::new("depth as the policy sees it")
                            .with_origin(format!("/{cam}/depth"))
                            .into(),
                        Spatial2DView::new("where it looks (input saliency)")
                            .with_origin(format!("/{cam}/looks"))
                            .into(),
                    ])
                    .into(),
                    Spatial2DView::new(format!("{who}: path (scrub the step timeline)"))
                        .with_origin("/")
                        .with_contents(
                            [
                                format!("+ /{}/**", paths::apartment(suite)),
                                format!("+ /{}/**", paths::vision_episode(suite, 0, m.key(), seed)),
                            ]
                            .into_iter()
                            .chain(spec.pruned.contains(&m).then(|| {
                                let key = paths::pruned(m);
                                format!("+ /{}/**", paths::vision_episode(suite, 0, &key, seed))
                            })),
                        )
                        .into(),
                    TensorView::new(format!("{who}: memory activation (dim x step)"))
                        .with_origin(paths::vision_memory(suite, 0, m.key(), seed))
                        .into(),
                ];
                if with_bars {
                    rows.push(
                        BarChartView::new(format!("{} seed {seed}: memory saliency", m.label()))
                            .with_origin(paths::saliency(m, seed))
                            .into(),
                    );
                }
                let shares: Vec<f32> = [1.3, 2.0, 1.0, 0.8][..rows.len()].to_vec();
                Vertical::new(rows).with_row_shares(shares).into()
            })
            .collect();
        Horizontal::new(columns)
    };
    // The tab a recording opens on shows what the robot saw, remembered and looked at.
    let first = spec
        .suites
        .iter()
        .find(|s| **s == "testing")
        .or(spec.suites.first())
        .copied()
        .unwrap_or("testing");
    let mut tabs: Vec<ContainerLike> = vec![
        eyes(first, true)
            .with_name(format!("Through the robot's eyes ({first})"))
            .into(),
        overview,
        samples,
    ];
    for suite in spec.suites {
        tabs.push(eyes(suite, false).with_name(*suite).into());
    }
    // Opened, the viewer jumps to the last epoch, where the evaluation episodes are
    // (by default it would play the epochs from the first, with no camera yet).
    Blueprint::new(Tabs::new(tabs)).with_time_panel(
        TimePanel::new()
            .with_timeline(paths::EPOCH)
            .with_play_state(rerun::blueprint::components::PlayState::Following),
    )
}

/// The metrics a sweep is read by first, in this order: their paths over the cells
/// open the recording (in the grid's results or the maze's `testing` suite).
const HEADLINE: [&str; 8] = [
    "cost",
    "success",
    "effective_dims",
    "effective_dims_late_median",
    "pruned_memory_dim",
    "memory_states",
    "wall_following",
    "diagonal",
];

/// The headline `(suite, metric)` pairs present in the rows.
fn headline(pairs: &[(String, String)]) -> Vec<(String, String)> {
    let suite = if pairs.iter().any(|(s, _)| s == "testing") {
        "testing"
    } else {
        pairs.first().map_or("", |(s, _)| s.as_str())
    };
    HEADLINE
        .iter()
        .filter_map(|m| pairs.iter().find(|(s, k)| s == suite && k == m).cloned())
        .collect()
}

fn path_view((suite, metric): &(String, String)) -> ContainerLike {
    TimeSeriesView::new(format!(
        "{suite} {metric}: every seed, by cell (x = cell #)"
    ))
    .with_origin(format!("/{}", paths::sweep_by_cell(suite, metric)))
    .into()
}

/// A sweep's layout: the headline metrics against the cells with the summary, a bar
/// chart per `(suite, metric)` pair and method, every seed's spread, and the
/// training curves of every cell.
pub fn sweep_layout(pairs: &[(String, String)], methods: &[Method]) -> Blueprint {
    // The sweep is read along its cells: the headline paths first, on the cell timeline.
    let first: ContainerLike = Grid::new(
        std::iter::once(
            TextDocumentView::new("Sweep")
                .with_origin(format!("/{}", paths::SWEEP_SETTINGS))
                .into(),
        )
        .chain(headline(pairs).iter().map(path_view))
        .collect::<Vec<ContainerLike>>(),
    )
    .into();
    let bars: Vec<ContainerLike> = pairs
        .iter()
        .flat_map(|(suite, metric)| {
            methods.iter().map(move |&m| {
                let title = if suite.is_empty() {
                    format!("{metric}, {} (mean over seeds, by cell)", m.label())
                } else {
                    format!("{suite} {metric}, {} (mean over seeds, by cell)", m.label())
                };
                BarChartView::new(title)
                    .with_origin(format!("/{}", paths::sweep_overview(suite, metric, m)))
                    .into()
            })
        })
        .collect();
    let overview: ContainerLike = Grid::new(bars).into();
    let spread: ContainerLike = Grid::new(pairs.iter().map(path_view).collect::<Vec<_>>()).into();
    let curves: ContainerLike =
        TimeSeriesView::new("Training curves, every cell (on the epoch timeline)")
            .with_origin(format!("/{}", paths::SWEEP_CURVES))
            .into();
    Blueprint::new(Tabs::new(vec![first, overview, spread, curves]))
        .with_time_panel(TimePanel::new().with_timeline(paths::CELL))
}

/// One column of a side-by-side comparison: a policy of one of the compared
/// recordings, its entities already under that recording's prefix (leading `/`).
pub struct CompareColumn {
    /// Shown above the column's views.
    pub title: String,
    /// The compared recording's root, e.g. `/camera-row` (the 2-D views' origin, so
    /// that its `world` transform applies).
    pub root: String,
    /// The map's entities (walls, obstacles, goal) the path is drawn over.
    pub map: Vec<String>,
    /// The policy's episode subtree: path, robot, rays.
    pub episode: String,
    /// What its camera saw (`rgb`, `depth`, `looks` below it), for a vision run.
    pub camera: Option<String>,
    /// Its memory activation heat map in the episode, if recorded.
    pub activation: Option<String>,
    /// Its memory saliency bars, if recorded.
    pub saliency: Option<String>,
}

/// The comparison's layout: the columns side by side (map and path, camera, memory),
/// then the training curves of every column in one view per metric, then the summary.
pub fn compare_layout(
    columns: &[CompareColumn],
    curves: &[(String, Vec<String>)],
    summary: &str,
) -> Blueprint {
    let side: Vec<ContainerLike> = columns
        .iter()
        .map(|c| {
            let mut rows: Vec<(ContainerLike, f32)> = Vec::new();
            if let Some(cam) = &c.camera {
                let eye = |part: &str, title: String| -> ContainerLike {
                    Spatial2DView::new(title)
                        .with_origin(format!("{cam}/{part}"))
                        .into()
                };
                rows.push((
                    Horizontal::new([
                        eye("rgb", format!("{}: camera", c.title)),
                        eye("depth", "depth".to_owned()),
                        eye("looks", "where it looks".to_owned()),
                    ])
                    .into(),
                    1.3,
                ));
            }
            let contents: Vec<String> = c
                .map
                .iter()
                .cloned()
                .chain(std::iter::once(format!("{}/**", c.episode)))
                .map(|e| format!("+ {e}"))
                .collect();
            rows.push((
                Spatial2DView::new(format!("{}: path (step timeline)", c.title))
                    .with_origin(c.root.clone())
                    .with_contents(contents)
                    .into(),
                2.0,
            ));
            if let Some(a) = &c.activation {
                rows.push((
                    TensorView::new(format!("{}: memory activation", c.title))
                        .with_origin(a.clone())
                        .into(),
                    1.0,
                ));
            }
            if let Some(s) = &c.saliency {
                rows.push((
                    BarChartView::new(format!("{}: memory saliency", c.title))
                        .with_origin(s.clone())
                        .into(),
                    0.8,
                ));
            }
            let shares: Vec<f32> = rows.iter().map(|r| r.1).collect();
            Vertical::new(rows.into_iter().map(|r| r.0).collect::<Vec<_>>())
                .with_row_shares(shares)
                .into()
        })
        .collect();
    let curve_views: Vec<ContainerLike> = curves
        .iter()
        .map(|(metric, entities)| {
            TimeSeriesView::new(format!("{metric} (epoch timeline)"))
                .with_origin("/")
                .with_contents(entities.iter().map(|e| format!("+ {e}")))
                .into()
        })
        .collect();
    let tabs: Vec<ContainerLike> = vec![
        Horizontal::new(side).with_name("Side by side").into(),
        Grid::new(curve_views).with_name("Training curves").into(),
        TextDocumentView::new("Results side by side")
            .with_origin(summary.to_owned())
            .into(),
    ];
    Blueprint::new(Tabs::new(tabs)).with_time_panel(TimePanel::new().with_timeline(paths::STEP))
}
