//! `amr results`: per-seed results read back from a recording's `results/` entities
//! (the `seed` timeline) or from a per-seed CSV, narrowed, and printed for people (a
//! table with mean ± std over seeds) or for scripts (CSV, one row per cell, method,
//! seed and suite; JSON, the same rows as objects).

pub mod csv;

use crate::analysis::stats::mean_std;
use crate::error::{Error, Result};
use crate::record::paths;
use crate::record::reader::read_scalars;
use std::collections::BTreeMap;
use std::fmt::Write;
use std::path::Path;

/// How `amr results` prints.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    /// Method x suite x metric, per seed and mean ± std.
    Table,
    /// One row per method, seed and suite; one column per metric.
    Csv,
    /// The CSV rows as an array of objects.
    Json,
    /// The table as Markdown, for documents.
    Markdown,
}

/// One row: a sweep cell (empty outside a sweep), a method, a seed, a suite (empty for
/// the grid) and its metrics.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct ResultRow {
    /// The sweep cell's name (`lambda=0.1`), or empty for a plain run.
    pub cell: String,
    /// Method key (`pg`, `amr`).
    pub method: String,
    /// Training seed.
    pub seed: i64,
    /// Suite name, or empty where results have no suite (the grid).
    pub suite: String,
    /// `metric -> value`.
    pub metrics: BTreeMap<String, f64>,
}

impl ResultRow {
    /// The row's group in tables: `method`, or `method@cell` in a sweep.
    pub fn label(&self) -> String {
        if self.cell.is_empty() {
            self.method.clone()
        } else {
            format!("{}@{}", self.method, self.cell)
        }
    }
}

/// Every per-seed result of a recording; an error naming the file when it is not a
/// recording or holds none.
pub fn read(path: &Path) -> Result<Vec<ResultRow>> {
    let series = read_scalars(path, "results", paths::SEED).map_err(|e| {
        Error::Usage(format!(
            "{}: not a recording amr can read ({e})",
            path.display()
        ))
    })?;
    let mut rows: BTreeMap<(String, i64, String), BTreeMap<String, f64>> = BTreeMap::new();
    for (entity, values) in series {
        let parts: Vec<&str> = entity.trim_start_matches('/').split('/').collect();
        let (method, suite, metric) = match parts.as_slice() {
            ["results", m, metric] => (*m, "", *metric),
            ["results", m, suite, metric] => (*m, *suite, *metric),
            _ => continue,
        };
        for (seed, v) in values {
            rows.entry((method.to_owned(), seed, suite.to_owned()))
                .or_default()
                .insert(metric.to_owned(), v);
        }
    }
    if rows.is_empty() {
        return Err(Error::Usage(format!(
            "{}: holds no per-seed results (no scalars under /results on the `seed` timeline)",
            path.display()
        )));
    }
    // PG before AMR-PG, as everywhere else.
    let order = |m: &str| crate::scenario::Method::from_key(m).map(|m| m as usize);
    let mut out: Vec<ResultRow> = rows
        .into_iter()
        .map(|((method, seed, suite), metrics)| ResultRow {
            cell: String::new(),
            method,
            seed,
            suite,
            metrics,
        })
        .collect();
    out.sort_by(|a, b| {
        (&a.suite, order(&a.method), &a.method, a.seed).cmp(&(
            &b.suite,
            order(&b.method),
            &b.method,
            b.seed,
        ))
    });
    Ok(out)
}

/// The rows of a per-seed CSV as `amr results --format csv` or `amr sweep` writes it
/// (a sweep's rows name their cell); an error names the file and line.
pub fn read_csv(path: &Path) -> Result<Vec<ResultRow>> {
    let text = std::fs::read_to_string(path).map_err(|source| Error::Io {
        path: path.to_owned(),
        source,
    })?;
    let bad =
        |line: usize, what: String| Error::Usage(format!("{}:{line}: {what}", path.display()));
    let mut lines = text.lines();
    let header: Vec<String> = csv::split(lines.next().unwrap_or_default());
    let col = |name: &str| header.iter().position(|h| h == name);
    let (Some(mc), Some(sc), Some(uc)) = (col("method"), col("seed"), col("suite")) else {
        return Err(bad(
            1,
            "expected a header with method, seed and suite columns".into(),
        ));
    };
    let cell = col("cell");
    let first_metric = uc + 1;
    let mut rows = Vec::new();
    for (i, line) in lines.enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let f = csv::split(line);
        if f.len() != header.len() {
            return Err(bad(
                i + 2,
                format!("{} fields, the header has {}", f.len(), header.len()),
            ));
        }
        let seed = f[sc]
            .parse()
            .map_err(|_| bad(i + 2, format!("seed `{}` is not an integer", f[sc])))?;
        let mut metrics = BTreeMap::new();
        for (name, v) in header[first_metric..].iter().zip(&f[first_metric..]) {
            if v.is_empty() {
                continue;
            }
            let v: f64 = v
                .parse()
                .map_err(|_| bad(i + 2, format!("{name} = `{v}` is not a number")))?;
            metrics.insert(name.clone(), v);
        }
        rows.push(ResultRow {
            cell: cell.map(|c| f[c].clone()).unwrap_or_default(),
            method: f[mc].clone(),
            seed,
            suite: f[uc].clone(),
            metrics,
        });
    }
    if rows.is_empty() {
        return Err(bad(2, "no rows".into()));
    }
    Ok(rows)
}

/// Every metric name, in first-seen order.
pub fn metric_names<'a>(rows: impl IntoIterator<Item = &'a ResultRow>) -> Vec<String> {
    let mut names: Vec<String> = Vec::new();
    for r in rows {
        for k in r.metrics.keys() {
            if !names.contains(k) {
                names.push(k.clone());
            }
        }
    }
    names
}

/// The rows of the given suites (all if empty) with only the given metrics (all if
/// empty); a name that no row has is an error listing the names there are.
pub fn select(
    rows: Vec<ResultRow>,
    metrics: &[String],
    suites: &[String],
) -> std::result::Result<Vec<ResultRow>, String> {
    let known = metric_names(&rows);
    if let Some(m) = metrics.iter().find(|m| !known.contains(m)) {
        return Err(format!(
            "no metric `{m}` (--metrics); it has: {}",
            known.join(", ")
        ));
    }
    let mut names: Vec<&str> = rows.iter().map(|r| r.suite.as_str()).collect();
    names.sort();
    names.dedup();
    if let Some(x) = suites.iter().find(|x| !names.contains(&x.as_str())) {
        return Err(format!(
            "no suite `{x}` (--suites); it has: {}",
            names.join(", ")
        ));
    }
    Ok(rows
        .into_iter()
        .filter(|r| suites.is_empty() || suites.contains(&r.suite))
        .map(|mut r| {
            if !metrics.is_empty() {
                r.metrics.retain(|k, _| metrics.contains(k));
            }
            r
        })
        .collect())
}

/// The (suite, label) pairs of the rows, in first-seen order: one block of a table each.
fn groups(rows: &[ResultRow]) -> Vec<(String, String)> {
    let mut groups: Vec<(String, String)> = Vec::new();
    for r in rows {
        let g = (r.suite.clone(), r.label());
        if !groups.contains(&g) {
            groups.push(g);
        }
    }
    groups
}

/// The rows in `format`.
pub fn render(rows: &[ResultRow], format: Format) -> String {
    let metrics = metric_names(rows);
    let mut out = String::new();
    match format {
        Format::Csv => {
            // The cell column only where there are cells, so a plain run's CSV keeps its shape.
            let cells = rows.iter().any(|r| !r.cell.is_empty());
            let head = ["cell", "method", "seed", "suite"];
            let head = &head[usize::from(!cells)..];
            out += &csv::line(head.iter().map(|s| s.to_string()).chain(metrics.clone()));
            for r in rows {
                let keys = [
                    r.cell.clone(),
                    r.method.clone(),
                    r.seed.to_string(),
                    r.suite.clone(),
                ];
                let vals = metrics
                    .iter()
                    .map(|m| csv::number(r.metrics.get(m).copied()));
                out += &csv::line(keys[usize::from(!cells)..].iter().cloned().chain(vals));
            }
        }
        Format::Json => {
            let objects: Vec<String> = rows
                .iter()
                .map(|r| {
                    let mut fields = Vec::new();
                    if !r.cell.is_empty() {
                        fields.push(format!("\"cell\": {}", json_string(&r.cell)));
                    }
                    fields.extend([
                        format!("\"method\": \"{}\"", r.method),
                        format!("\"seed\": {}", r.seed),
                        format!("\"suite\": \"{}\"", r.suite),
                    ]);
                    fields.extend(r.metrics.iter().map(|(k, &v)| {
                        // `Display` of an f64 is the shortest text that reads back as the same value.
                        let v = if v.is_finite() {
                            v.to_string()
                        } else {
                            "null".into()
                        };
                        format!("\"{k}\": {v}")
                    }));
                    format!("  {{{}}}", fields.join(", "))
                })
                .collect();
            let _ = writeln!(out, "[\n{}\n]", objects.join(",\n"));
        }
        Format::Table | Format::Markdown => {
            let md = format == Format::Markdown;
            let seeds: Vec<i64> = {
                let mut s: Vec<i64> = rows.iter().map(|r| r.seed).collect();
                s.sort();
                s.dedup();
                s
            };
            let head: Vec<String> = seeds.iter().map(|s| format!("seed {s}")).collect();
            if md {
                let _ = writeln!(
                    out,
                    "| suite | method | metric | {} | mean ± std |",
                    head.join(" | ")
                );
                let _ = writeln!(out, "|---|---|---|{}---|", "---|".repeat(head.len()));
            } else {
                let _ = writeln!(
                    out,
                    "{:<16} {:<7} {:<16} {} {:>18}",
                    "suite",
                    "method",
                    "metric",
                    head.iter().map(|h| format!("{h:>10}")).collect::<String>(),
                    "mean ± std"
                );
            }
            for (suite, method) in groups(rows) {
                let mine: Vec<&ResultRow> = rows
                    .iter()
                    .filter(|r| r.suite == suite && r.label() == method)
                    .collect();
                let suite = suite.as_str();
                for m in &metrics {
                    let per_seed: Vec<Option<f64>> = seeds
                        .iter()
                        .map(|s| {
                            mine.iter()
                                .find(|r| r.seed == *s)
                                .and_then(|r| r.metrics.get(m).copied())
                        })
                        .collect();
                    if per_seed.iter().all(Option::is_none) {
                        continue;
                    }
                    let present: Vec<f64> = per_seed.iter().flatten().copied().collect();
                    let (mean, std) = mean_std(&present);
                    let suite = if suite.is_empty() { "-" } else { suite };
                    if md {
                        let cells: Vec<String> = per_seed
                            .iter()
                            .map(|v| v.map_or("-".to_owned(), |v| format!("{v:.3}")))
                            .collect();
                        let _ = writeln!(
                            out,
                            "| {suite} | {method} | {m} | {} | {mean:.3} ± {std:.3} |",
                            cells.join(" | ")
                        );
                        continue;
                    }
                    let cells: String = per_seed
                        .iter()
                        .map(|v| match v {
                            Some(v) => format!("{:>10}", format!("{v:.3}")),
                            None => format!("{:>10}", "-"),
                        })
                        .collect();
                    let _ = writeln!(
                        out,
                        "{suite:<16} {method:<7} {m:<16} {cells} {:>18}",
                        format!("{mean:.3} ± {std:.3}")
                    );
                }
            }
        }
    }
    out
}

/// The rows as one line per method and suite with a column per metric, each the mean ±
/// std over the seeds (the compact view of a sweep: one line per cell and method);
/// `markdown` for documents.
pub fn render_means(rows: &[ResultRow], markdown: bool) -> String {
    let metrics = metric_names(rows);
    let mut table: Vec<Vec<String>> = vec![["method", "suite", "seeds"]
        .iter()
        .map(|s| s.to_string())
        .chain(metrics.iter().cloned())
        .collect()];
    for (suite, method) in groups(rows) {
        let mine: Vec<&ResultRow> = rows
            .iter()
            .filter(|r| r.suite == suite && r.label() == method)
            .collect();
        let mut line = vec![
            method,
            if suite.is_empty() {
                "-".to_owned()
            } else {
                suite
            },
            mine.len().to_string(),
        ];
        for m in &metrics {
            let v: Vec<f64> = mine
                .iter()
                .filter_map(|r| r.metrics.get(m).copied())
                .collect();
            line.push(if v.is_empty() {
                "-".to_owned()
            } else {
                let (mean, std) = mean_std(&v);
                format!("{mean:.3} ± {std:.3}")
            });
        }
        table.push(line);
    }
    let mut out = String::new();
    if markdown {
        for (i, line) in table.iter().enumerate() {
            let _ = writeln!(out, "| {} |", line.join(" | "));
            if i == 0 {
                let _ = writeln!(out, "|{}", "---|".repeat(line.len()));
            }
        }
        return out;
    }
    let widths: Vec<usize> = (0..table[0].len())
        .map(|c| {
            table
                .iter()
                .map(|l| l[c].chars().count())
                .max()
                .unwrap_or(0)
        })
        .collect();
    for line in &table {
        let cells: Vec<String> = line
            .iter()
            .zip(&widths)
            .enumerate()
            .map(|(c, (v, &w))| {
                let pad = w - v.chars().count();
                if c < 2 {
                    format!("{v}{}", " ".repeat(pad))
                } else {
                    format!("{}{v}", " ".repeat(pad))
                }
            })
            .collect();
        let _ = writeln!(out, "{}", cells.join("  ").trim_end());
    }
    out
}

/// `s` as a JSON string literal.
fn json_string(s: &str) -> String {
    let mut out = String::from("\"");
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            c if (c as u32) < 0x20 => out.push_str(&format!("\\u{:04x}", c as u32)),
            c => out.push(c),
        }
    }
    out.push('"');
    out
}
