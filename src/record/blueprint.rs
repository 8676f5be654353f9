//! The layout a recording opens with: an overview tab (paths of every seed, training
//! curves, results, summary) and one tab per seed comparing the methods side by side.

use super::paths;
use crate::scenario::Method;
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
    /// Whether runs have a recovered Moore machine to show.
    pub machines: bool,
    /// Per-seed results shown as bar charts in the overview: `(metric, title)`.
    pub result_bars: &'a [(&'a str, &'a str)],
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
            if spec.machines {
                views.push(
                    GraphView::new(format!("{who}: Moore machine"))
                        .with_origin(paths::machine(m, seed))
                        .into(),
                );
                views.push(
                    GraphView::new(format!("{who}: minimised Moore machine"))
                        .with_origin(paths::minimal_machine(m, seed))
                        .into(),
                );
            }
            Vertical::new(views).into()
        })
        .collect();
    Horizontal::new(columns)
        .with_name(format!("seed {seed}"))
        .into()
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
}

/// The maze blueprint: overview (curves, Table 1, saliency), training rollouts over
/// epochs, then one tab per suite with maze 0 of the first seed, methods side by side.
pub fn maze_layout(spec: &MazeLayoutSpec) -> Blueprint {
    let seed = spec.seed;
    let curves = curve_views(spec.curves);
    let saliency: Vec<ContainerLike> = spec
        .methods
        .iter()
        .map(|&m| {
            BarChartView::new(format!("{} seed {seed}: memory saliency", m.label()))
                .with_origin(paths::saliency(m, seed))
                .into()
        })
        .collect();
    let overview = Horizontal::new([
        Grid::new(curves).with_grid_columns(2).into(),
        Vertical::new([
            TextDocumentView::new("Table 1 and verdicts")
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
    let samples: Vec<ContainerLike> = spec
        .methods
        .iter()
        .map(|&m| {
            Spatial2DView::new(format!(
                "{} seed {seed}: sampled training rollouts (scrub the epoch timeline)",
                m.label()
            ))
            .with_origin("/")
            .with_contents([
                format!("+ /{}/**", paths::TRAINING_MAP),
                format!("+ /{}", paths::training_samples(m, seed)),
            ])
            .into()
        })
        .collect();
    let mut tabs: Vec<ContainerLike> = vec![
        overview,
        Horizontal::new(samples)
            .with_name("Training rollouts")
            .into(),
    ];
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
        tabs.push(Horizontal::new(columns).with_name(*suite).into());
    }
    Blueprint::new(Tabs::new(tabs)).with_time_panel(TimePanel::new().with_timeline(paths::EPOCH))
}
