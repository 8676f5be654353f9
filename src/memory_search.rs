//! The baseline the paper named but did not run: find the smallest memory size for
//! plain PG by bisection, training PG anew at every size tried, and compare the
//! bill with one AMR-PG run, which finds its size while it trains.

use crate::error::{Error, Result};
use crate::kinds::run_scenario;
use crate::run::{RunOptions, RunSummary};
use crate::scenario::{Method, Overrides, Scenario};
use std::fmt::Write;
use std::path::Path;
use std::time::Instant;

/// One size tried.
#[derive(Clone, Debug, PartialEq)]
pub struct Probe {
    /// Memory size k.
    pub memory_dim: usize,
    /// PG's mean cost over the scenario's seeds (the maze: on the test suite).
    pub cost: f64,
    /// Whether that cost is within the tolerance of the full size's.
    pub within: bool,
    /// Seconds of the run (training and evaluation; only what this run did).
    pub seconds: f64,
    /// Seconds of training summed over the seeds, resumed and reloaded runs counted whole.
    pub train_seconds: f64,
}

/// What the search found.
#[derive(Clone, Debug, PartialEq)]
pub struct Search {
    /// Every size tried, in order (the full size first).
    pub probes: Vec<Probe>,
    /// The smallest size within the tolerance.
    pub found: usize,
    /// AMR-PG at the full size: mean cost, mean effective dimension, training seconds.
    pub amr: (f64, f64, f64),
}

/// The cost a search compares: the mean over seeds of the result the kind names for
/// `metric` (`ScenarioKind::search_metric`: the grid's `cost`, the maze's test suite's).
fn mean_cost(scenario: &Scenario, summary: &RunSummary, method: Method, metric: &str) -> f64 {
    let key = crate::kinds::search_metric(scenario, metric).unwrap_or_default();
    let v: Vec<f64> = summary
        .results
        .iter()
        .filter(|r| r.method == method)
        .filter_map(|r| r.metrics.iter().find(|(k, _)| *k == key).map(|m| m.1))
        .collect();
    v.iter().sum::<f64>() / v.len().max(1) as f64
}

/// Where the sizes a search tries come from: the scenario file and the command line's
/// overrides, loaded again at every size so that whatever derives from
/// `policy.memory_dim` (the maze's hidden widths) follows it; recordings go to `out`.
pub struct Sizes<'a> {
    /// The scenario file.
    pub path: &'a Path,
    /// The command line's overrides of it.
    pub overrides: &'a Overrides,
    /// The folder of every size's recording.
    pub out: &'a Path,
}

impl Sizes<'_> {
    /// The scenario at memory size `k`, training `method` alone.
    fn at(&self, k: usize, method: Method) -> Result<Scenario> {
        let record = self.out.join(format!("{}-k{k}.rrd", method.key()));
        let o = self
            .overrides
            .clone()
            .set("policy.memory_dim", k as i64)
            .set("train.methods", vec![method.key()])
            .set_path("record.path", &record)
            .map_err(|m| Error::Usage(format!("{}: {m}", record.display())))?;
        crate::scenario::load_with(self.path, &o)
    }
}

/// Bisects on PG's memory size in `1..=D` for the smallest whose cost is at most
/// `(1 + tolerance)` times the full size's (assuming cost does not improve as memory
/// shrinks), then runs AMR-PG once at the full size.
pub fn search(
    scenario: &Scenario,
    sizes: &Sizes,
    tolerance: f64,
    options: &RunOptions,
    mut report: impl FnMut(&Probe),
) -> Result<Search> {
    if crate::kinds::search_metric(scenario, "cost").is_none() {
        let section = scenario.env.section();
        return Err(crate::Error::Invalid {
            path: scenario.source.clone(),
            key: section.into(),
            message: format!("memory-search bisects on a positive cost (lower is better); a [{section}] scenario reports no such cost and is not supported"),
        });
    }
    let full = scenario.policy.memory_dim;
    let mut probes: Vec<Probe> = Vec::new();
    let mut probe = |k: usize, limit: Option<f64>| -> Result<Probe> {
        let s = sizes.at(k, Method::Pg)?;
        let started = Instant::now();
        let summary = run_scenario(&s, options)?;
        let cost = mean_cost(&s, &summary, Method::Pg, "cost");
        let p = Probe {
            memory_dim: k,
            cost,
            within: limit.is_none_or(|l| cost <= l),
            seconds: started.elapsed().as_secs_f64(),
            train_seconds: summary.train_seconds,
        };
        report(&p);
        probes.push(p.clone());
        Ok(p)
    };
    let reference = probe(full, None)?.cost;
    let limit = reference * (1.0 + tolerance);
    let (mut lo, mut hi) = (1, full);
    while lo < hi {
        let mid = (lo + hi) / 2;
        if probe(mid, Some(limit))?.within {
            hi = mid;
        } else {
            lo = mid + 1;
        }
    }
    let s = sizes.at(full, Method::Amr)?;
    let summary = run_scenario(&s, options)?;
    let amr = (
        mean_cost(&s, &summary, Method::Amr, "cost"),
        mean_cost(&s, &summary, Method::Amr, "effective_dims"),
        summary.train_seconds,
    );
    Ok(Search {
        probes,
        found: hi,
        amr,
    })
}

/// What the search compares, as its tables name it: `cost` (a suite's, for the
/// maze), or the tasks' `failure` (the share of episodes not solved).
pub fn bisected(scenario: &Scenario) -> String {
    let metric = crate::kinds::search_metric(scenario, "cost").unwrap_or_default();
    if metric.ends_with("cost") {
        "cost".to_owned()
    } else {
        metric
    }
}

/// The search as a table for people.
pub fn render(scenario: &Scenario, tolerance: f64, s: &Search) -> String {
    let what = bisected(scenario);
    let mut t = format!(
        "memory search on {} ({} seeds): PG's smallest memory within {:.0} % of the full size's {what}\n{:>8} {:>12} {:>8} {:>12}\n",
        scenario.name,
        scenario.seeds.count,
        100.0 * tolerance,
        "memory",
        format!("PG {what}"),
        "within",
        "training s"
    );
    for p in &s.probes {
        let _ = writeln!(
            t,
            "{:>8} {:>12.4} {:>8} {:>12.1}",
            p.memory_dim,
            p.cost,
            if p.within { "yes" } else { "no" },
            p.train_seconds
        );
    }
    let total: f64 = s.probes.iter().map(|p| p.train_seconds).sum();
    let _ = writeln!(
        t,
        "found: memory {} after {} PG runs, {:.1} s of training in all (summed over seeds)\nAMR-PG at memory {}: {what} {:.4}, effective dimension {:.1} (mean over seeds), {:.1} s of training in one run",
        s.found,
        s.probes.len(),
        total,
        scenario.policy.memory_dim,
        s.amr.0,
        s.amr.1,
        s.amr.2
    );
    t
}

/// The search as CSV, one row per run: PG at every size tried in order, then AMR-PG
/// (its `memory_dim` the full size, `effective_dims` the mean it ended with).
pub fn render_csv(scenario: &Scenario, tolerance: f64, s: &Search) -> String {
    use crate::results::csv;
    let mut t = csv::line([
        "method",
        "memory_dim",
        "cost",
        "within_tolerance",
        "tolerance",
        "effective_dims",
        "train_seconds",
        "seeds",
    ]);
    let (tol, seeds) = (tolerance.to_string(), scenario.seeds.count.to_string());
    for p in &s.probes {
        t += &csv::line([
            "pg".to_owned(),
            p.memory_dim.to_string(),
            p.cost.to_string(),
            u8::from(p.within).to_string(),
            tol.clone(),
            String::new(),
            p.train_seconds.to_string(),
            seeds.clone(),
        ]);
    }
    let (cost, dims, seconds) = s.amr;
    t += &csv::line([
        "amr".to_owned(),
        scenario.policy.memory_dim.to_string(),
        cost.to_string(),
        String::new(),
        tol,
        dims.to_string(),
        seconds.to_string(),
        seeds,
    ]);
    t
}
