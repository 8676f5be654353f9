//! Scenario kinds: one folder each (its training, analysis, report and recording),
//! every one a [`ScenarioKind`] run by the one driver ([`crate::run::driver`]), and
//! found from its section by [`dispatch`], the registry. What every kind shares (the
//! job driver, checkpoints, resume, the training loop) is in [`crate::train::job`] and
//! [`crate::run`].

pub mod grid;
pub mod maze;
pub mod tasks;
pub mod vision;

use crate::error::Result;
use crate::run::driver::{self, Inspect, ScenarioKind};
use crate::run::{RunOptions, RunSummary};
use crate::scenario::{EnvConfig, Method, Scenario};

/// Something done with a scenario's kind and the kind's own typed section: what
/// [`dispatch`] hands each kind.
pub trait OnKind {
    /// What it gives back.
    type Out;
    /// Does it with `kind`, whose section of the scenario is `cfg`.
    fn on<K: ScenarioKind>(self, kind: &K, cfg: &K::Config) -> Self::Out;
}

/// The registry: the one place a scenario's section becomes its kind. A new kind adds
/// its arm here and its variant to [`EnvConfig`].
pub fn dispatch<F: OnKind>(env: &EnvConfig, f: F) -> F::Out {
    match env {
        EnvConfig::Grid(cfg) => f.on(&grid::Grid, cfg),
        EnvConfig::Maze(cfg) => f.on(&maze::Maze, cfg),
        EnvConfig::Vision(cfg) => f.on(&vision::Vision, cfg),
        EnvConfig::Tasks(cfg) => f.on(&tasks::Tasks, cfg),
    }
}

/// The training key of `method`'s jobs in a validated scenario.
pub fn training_key(scenario: &Scenario, method: Method) -> String {
    struct Key<'a>(&'a Scenario, Method);
    impl OnKind for Key<'_> {
        type Out = String;
        fn on<K: ScenarioKind>(self, kind: &K, cfg: &K::Config) -> String {
            kind.training_key(self.0, cfg, self.1)
        }
    }
    dispatch(&scenario.env, Key(scenario, method))
}

/// The per-seed result `amr memory-search` compares for `metric`, or `None` where the
/// scenario's kind has no cost to bisect on.
pub fn search_metric(scenario: &Scenario, metric: &str) -> Option<String> {
    struct Metric<'a>(&'a str);
    impl OnKind for Metric<'_> {
        type Out = Option<String>;
        fn on<K: ScenarioKind>(self, kind: &K, cfg: &K::Config) -> Option<String> {
            kind.search_metric(cfg, self.0)
        }
    }
    dispatch(&scenario.env, Metric(metric))
}

/// Row shards one job of `scenario`'s kind uses when `available` threads are free: 1
/// for a kind whose networks are too small to split, so several of its jobs should
/// run side by side instead.
pub fn shards(scenario: &Scenario, available: usize) -> usize {
    struct Shards(usize);
    impl OnKind for Shards {
        type Out = usize;
        fn on<K: ScenarioKind>(self, kind: &K, _cfg: &K::Config) -> usize {
            kind.shards(self.0)
        }
    }
    dispatch(&scenario.env, Shards(available))
}

/// The report `ask` of `amr inspect` on `scenario`, refused by name where its kind has
/// none.
pub fn inspect(scenario: &Scenario, ask: &Inspect) -> Result<String> {
    struct Ask<'a>(&'a Scenario, &'a Inspect<'a>);
    impl OnKind for Ask<'_> {
        type Out = Option<Result<String>>;
        fn on<K: ScenarioKind>(self, kind: &K, cfg: &K::Config) -> Option<Result<String>> {
            kind.inspect(self.0, cfg, self.1)
        }
    }
    dispatch(&scenario.env, Ask(scenario, ask)).unwrap_or_else(|| {
        Err(crate::error::Error::Usage(format!(
            "{}: inspect {} has no report for a {} scenario",
            scenario.source.display(),
            ask.flag(),
            scenario.env.section()
        )))
    })
}

/// What a run would only find out at the end, checked before any work: where the
/// recording and the checkpoints go.
fn preflight(scenario: &Scenario) -> Result<()> {
    let invalid = |key: &str, message: String| crate::error::Error::Invalid {
        path: scenario.source.clone(),
        key: key.into(),
        message,
    };
    crate::run::writable_file(&scenario.record.path).map_err(|m| invalid("record.path", m))?;
    if let Some(dir) = scenario.saved_checkpoints() {
        crate::run::writable_dir(dir).map_err(|m| invalid("checkpoints", m))?;
    }
    Ok(())
}

/// Runs a validated scenario end to end.
pub fn run_scenario(scenario: &Scenario, options: &RunOptions) -> Result<RunSummary> {
    preflight(scenario)?;
    if !options.quiet() {
        for n in &scenario.notices {
            eprintln!("notice: {n}");
        }
    }
    struct Run<'a>(&'a Scenario, &'a RunOptions);
    impl OnKind for Run<'_> {
        type Out = Result<RunSummary>;
        fn on<K: ScenarioKind>(self, kind: &K, cfg: &K::Config) -> Result<RunSummary> {
            driver::run(kind, self.0, cfg, self.1)
        }
    }
    dispatch(&scenario.env, Run(scenario, options))
}
