//! What a run hands back and prints: per-seed results, verdicts, where the recording
//! went; the settings header of every summary; the `results/` entities.

use crate::error::Result;
use crate::record::style::method_color;
use crate::record::{paths, Recorder, SeriesStyle};
use crate::scenario::{Method, Scenario};
use std::fmt::Write;
use std::path::PathBuf;
use std::time::Duration;

/// One result row: a method, a seed, and named metrics.
#[derive(Clone, Debug, PartialEq)]
pub struct SeedResult {
    /// The method.
    pub method: Method,
    /// The seed.
    pub seed: u64,
    /// `(metric, value)` exactly as recorded under `results/`.
    pub metrics: Vec<(String, f64)>,
}

impl SeedResult {
    /// The value of one metric.
    pub fn get(&self, metric: &str) -> Option<f64> {
        self.metrics
            .iter()
            .find(|(k, _)| k == metric)
            .map(|(_, v)| *v)
    }
}

/// What a run produced.
#[derive(Clone, Debug)]
pub struct RunSummary {
    /// Per-seed metrics.
    pub results: Vec<SeedResult>,
    /// One verdict line per method.
    pub verdicts: Vec<String>,
    /// Where the recording went.
    pub recording: PathBuf,
    /// Wall-clock time of the whole run.
    pub elapsed: Duration,
    /// Of which writing the recording.
    pub recording_time: Duration,
    /// Training time summed over the jobs, each counted whole even when it was resumed
    /// or loaded from its checkpoint (a grid job, never saved, counts this run's time).
    pub train_seconds: f64,
}

impl RunSummary {
    /// Prints the tables and the verdicts, then (unless `quiet`) where the recording is
    /// and how long it all took.
    pub fn print(&self, tables: &[String], quiet: bool) {
        for t in tables {
            println!("{t}");
        }
        for v in &self.verdicts {
            println!("{v}");
        }
        if quiet {
            return;
        }
        let r = self.recording.display();
        println!("recording: {r}   (open with: rerun {r})");
        println!(
            "elapsed: {:.2} s (writing the recording: {:.2} s)",
            self.elapsed.as_secs_f64(),
            self.recording_time.as_secs_f64()
        );
    }
}

/// What a kind reports at the end of a run.
pub struct Report {
    /// The tables printed, in order.
    pub tables: Vec<String>,
    /// One verdict line per method (and more).
    pub verdicts: Vec<String>,
    /// The recording's summary.
    pub markdown: String,
}

/// Writes the recording with `write` (timed), assembles the summary and prints the
/// kind's `report` (only the results under `--quiet`, nothing when silent): the last
/// step of the scenario driver.
pub fn finish(
    started: std::time::Instant,
    train_seconds: f64,
    results: Vec<SeedResult>,
    report: Report,
    options: &super::RunOptions,
    write: impl FnOnce(&[SeedResult]) -> Result<PathBuf>,
) -> Result<RunSummary> {
    let record_started = std::time::Instant::now();
    let recording = write(&results)?;
    let summary = RunSummary {
        results,
        verdicts: report.verdicts,
        recording,
        elapsed: started.elapsed(),
        recording_time: record_started.elapsed(),
        train_seconds,
    };
    if !options.silent() {
        summary.print(&report.tables, options.quiet());
    }
    Ok(summary)
}

/// Title, description, the training settings, the verdicts and the paper's claim.
pub fn header(scenario: &Scenario, extra: &str, verdicts: &[String], paper: &str) -> String {
    let tc = &scenario.train;
    let mut md = String::new();
    let _ = writeln!(md, "# {}\n\n{}\n", scenario.name, scenario.description);
    let _ = writeln!(
        md,
        "epochs {}, rollouts {}, learning rate {}, lambda {}, memory {}, {extra}, gradient {}, seeds {}..{}\n",
        tc.epochs,
        tc.rollouts,
        tc.learning_rate,
        tc.lambda,
        scenario.policy.memory_dim,
        tc.gradient,
        scenario.seeds.start,
        scenario.seeds.start + scenario.seeds.count
    );
    if tc.ppo.is_some() {
        // The methods' rows are PPO (lambda 0) and AMR-PPO.
        let _ = writeln!(md, "learner: PPO (PG rows: PPO; AMR-PG rows: AMR-PPO)\n");
    }
    let _ = writeln!(md, "## Verdict\n");
    for v in verdicts {
        let _ = writeln!(md, "- {v}");
    }
    let _ = writeln!(md, "- paper: {paper}\n");
    md
}

/// Logs every job's training curves on the `epoch` timeline, faded, one legend entry
/// per method, and each method's mean over its seeds on top; `curve` gives a job's
/// curve by name.
pub fn record_curves<O: AsRef<super::Job>>(
    rec: &Recorder,
    methods: &[Method],
    outcomes: &[O],
    (curves, epochs): (&[(&str, &str)], usize),
    curve: impl Fn(&O, &str) -> Vec<f64>,
) -> Result<()> {
    let steps: Vec<i64> = (0..epochs as i64).collect();
    for o in outcomes {
        let (m, seed) = (o.as_ref().method, o.as_ref().seed);
        for (metric, _) in curves {
            rec.curve(
                &paths::curve(metric, m, seed),
                paths::EPOCH,
                &steps,
                &curve(o, metric),
                &SeriesStyle {
                    name: m.label().to_string(),
                    color: crate::record::style::faded(method_color(m)),
                    width: 1.0,
                },
            )?;
        }
    }
    for &m in methods {
        let mine = super::of_method(outcomes, m);
        for (metric, _) in curves {
            let all: Vec<Vec<f64>> = mine.iter().map(|o| curve(o, metric)).collect();
            let mean: Vec<f64> = (0..epochs)
                .map(|e| all.iter().map(|c| c[e]).sum::<f64>() / all.len() as f64)
                .collect();
            rec.curve(
                &paths::curve_mean(metric, m),
                paths::EPOCH,
                &steps,
                &mean,
                &SeriesStyle {
                    name: format!("{} mean over {} seeds", m.label(), mine.len()),
                    color: method_color(m),
                    width: 3.0,
                },
            )?;
        }
    }
    Ok(())
}

/// Logs every per-seed metric of `results` at `results/{method}/{metric}` on the `seed`
/// timeline (metric names may carry a `suite/` prefix); also as static bars over seeds
/// for the metrics named in `bars`.
pub fn record_results(
    rec: &Recorder,
    methods: &[Method],
    results: &[SeedResult],
    bars: &[&str],
) -> Result<()> {
    for &m in methods {
        let rows: Vec<&SeedResult> = results.iter().filter(|r| r.method == m).collect();
        // A method without rows: an evaluation of the trained policies alone (`--partial`).
        if rows.is_empty() {
            continue;
        }
        let seeds: Vec<i64> = rows.iter().map(|r| r.seed as i64).collect();
        let color = method_color(m);
        for (metric, _) in &rows[0].metrics {
            let values: Vec<f64> = rows
                .iter()
                .map(|r| r.get(metric).unwrap_or(f64::NAN))
                .collect();
            let entity = match metric.split_once('/') {
                Some((suite, name)) => paths::result(m, Some(suite), name),
                None => paths::result(m, None, metric),
            };
            let style = SeriesStyle {
                name: format!("{} {metric}", m.label()),
                color,
                width: 2.0,
            };
            rec.curve(&entity, paths::SEED, &seeds, &values, &style)?;
            if bars.contains(&metric.as_str()) {
                rec.static_bars(&paths::result_bars(metric, m), &values, color)?;
            }
        }
    }
    Ok(())
}

/// A job's training in the recording, as every kind with sampled rollouts draws it: its
/// curves, its final saliency bars and their snapshots over epochs, and the sampled
/// training paths (lines of `sample_radius`), under `method` and `seed`.
pub fn record_training(
    rec: &Recorder,
    (method, seed): (Method, u64),
    checkpoint: &crate::train::checkpoint::Checkpoint,
    saliency: &[f64],
    sample_radius: f32,
) -> Result<()> {
    let (m, c) = (method, checkpoint);
    let color = method_color(m);
    for (name, values) in &c.curves {
        let epochs: Vec<i64> = (0..values.len() as i64).collect();
        rec.curve(
            &paths::curve(name, m, seed),
            paths::EPOCH,
            &epochs,
            values,
            &SeriesStyle {
                name: format!("{} seed {seed}", m.label()),
                color,
                width: 1.5,
            },
        )?;
    }
    rec.static_bars(&paths::saliency(m, seed), saliency, color)?;
    rec.bars_per_epoch(
        &paths::saliency_over_epochs(m, seed),
        &c.saliency_epochs,
        &c.saliency,
        color,
    )?;
    let (epochs, strips): (Vec<i64>, Vec<Vec<crate::record::Polyline>>) =
        c.training_paths.iter().cloned().unzip();
    rec.strips_per_epoch(
        &paths::training_paths(m, seed),
        &epochs,
        &strips,
        color,
        sample_radius,
    )
}
