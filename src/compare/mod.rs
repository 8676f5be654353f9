//! Several recorded runs side by side in one recording (`amr compare`): the same
//! suite's episode of each (map and path, camera, memory), their training curves in
//! shared views and their results in one table. Each source is copied whole under its
//! own prefix, so everything it holds stays browsable.

mod columns;
mod scene;
mod table;

use columns::{column, curves, views};
use scene::{choose, title};
use table::{results_table, summary_markdown};

use crate::error::{Error, Result};
use crate::record::blueprint::{compare_layout, CompareColumn};
use crate::record::{reader, Recorder, Rgb};
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

/// Most columns one comparison lays out side by side.
pub const MAX_COLUMNS: usize = 8;

/// A legend colour per column (the copied curves of two runs would share theirs).
const PALETTE: [Rgb; MAX_COLUMNS] = [
    [31, 119, 180],
    [214, 39, 40],
    [44, 160, 44],
    [255, 127, 14],
    [148, 103, 189],
    [140, 86, 75],
    [227, 119, 194],
    [127, 127, 127],
];

/// What to compare and how to show it.
pub struct CompareSpec {
    /// The recordings, in column order.
    pub recordings: Vec<PathBuf>,
    /// A name per recording (empty: the file stems).
    pub labels: Vec<String>,
    /// The suite whose episode is drawn (`None`: `testing`, else the first recorded).
    pub suite: Option<String>,
    /// Which recorded episode of the suite, counted from 0.
    pub episode: usize,
    /// Only these policies (`pg`, `amr`, `amr-pruned`, ...); empty: every one recorded.
    pub policies: Vec<String>,
    /// The seed shown; `None`: each policy's first recorded seed.
    pub seed: Option<u64>,
    /// Where the comparison is written.
    pub out: PathBuf,
}

/// One compared recording: where it is, its name and the prefix its copy sits under.
struct Source {
    path: PathBuf,
    label: String,
    prefix: String,
    /// Entity paths without their leading `/`.
    entities: BTreeSet<String>,
}

/// One evaluation episode drawn in a recording: `world/{scene}/{policy}/seed_NN/path`,
/// the scene being `{suite}/{episode}` (maze, vision) or empty (grid).
#[derive(Clone, Debug, PartialEq, Eq, PartialOrd, Ord)]
struct Drawn {
    scene: Vec<String>,
    policy: String,
    seed: u64,
}

/// A column chosen for the layout, before it is given its source's prefix.
struct Chosen {
    source: usize,
    drawn: Drawn,
}

/// Writes the comparison and returns its path and the results table it shows (also
/// what the command prints).
pub fn compare(spec: &CompareSpec) -> Result<(PathBuf, String)> {
    let sources = sources(spec)?;
    let mut chosen = Vec::new();
    for (i, s) in sources.iter().enumerate() {
        for drawn in choose(s, spec)? {
            chosen.push(Chosen { source: i, drawn });
        }
    }
    if chosen.len() > MAX_COLUMNS {
        return Err(Error::Usage(format!(
            "{} columns to lay out ({} recordings x their policies); at most {MAX_COLUMNS}: choose with --policies or --seed",
            chosen.len(),
            sources.len()
        )));
    }
    let titles: Vec<String> = chosen.iter().map(|c| title(&sources, c)).collect();
    let table = results_table(&sources, &chosen, &titles);
    let columns: Vec<CompareColumn> = chosen
        .iter()
        .zip(&titles)
        .map(|(c, t)| column(&sources[c.source], &c.drawn, t))
        .collect();
    let curves = curves(&sources, &chosen);
    let summary = "compare/summary";
    let layout = compare_layout(&columns, &views(&curves), &format!("/{summary}"));
    let name = titles.join(" vs ");
    let rec = Recorder::create(&spec.out, &name, None, layout, None)?;
    for s in &sources {
        rec.copy_recording(&s.path, &s.prefix)?;
    }
    for c in &curves {
        let name = format!("{}: {}", titles[c.column], c.metric);
        rec.restyle_series(&c.entity, &name, PALETTE[c.column])?;
    }
    rec.markdown(summary, &summary_markdown(&sources, &titles, &table))?;
    Ok((rec.finish()?, table))
}

/// Reads each recording's entity list and gives it a label and a prefix.
fn sources(spec: &CompareSpec) -> Result<Vec<Source>> {
    let n = spec.recordings.len();
    if n < 2 {
        return Err(Error::Usage("compare needs at least two recordings".into()));
    }
    if !spec.labels.is_empty() && spec.labels.len() != n {
        return Err(Error::Usage(format!(
            "{} --label for {n} recordings: give one per recording, in order, or none",
            spec.labels.len()
        )));
    }
    let mut out: Vec<Source> = Vec::new();
    for (i, path) in spec.recordings.iter().enumerate() {
        if path.extension().and_then(|e| e.to_str()) != Some("rrd") {
            return Err(Error::Usage(format!(
                "{}: not a recording (compare reads .rrd files written by amr run or a sweep job)",
                path.display()
            )));
        }
        if same_file(path, &spec.out) {
            return Err(Error::Usage(format!(
                "--out {}: that is one of the compared recordings",
                spec.out.display()
            )));
        }
        if let Some(j) = spec.recordings[..i].iter().position(|p| same_file(p, path)) {
            return Err(Error::Usage(format!(
                "{} is given twice (recordings {} and {}); to compare its policies, give it once with --policies",
                path.display(),
                j + 1,
                i + 1
            )));
        }
        if !path.is_file() {
            return Err(Error::Usage(format!(
                "{}: no such recording",
                path.display()
            )));
        }
        let entities = reader::entities(path)?
            .into_keys()
            .map(|e| e.trim_start_matches('/').to_owned())
            .collect();
        let label = match spec.labels.get(i) {
            Some(l) if l.trim().is_empty() => {
                return Err(Error::Usage(format!(
                    "--label {}: a label cannot be empty",
                    i + 1
                )))
            }
            Some(l) => l.clone(),
            None => path
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| format!("run {}", i + 1)),
        };
        let mut prefix = entity_name(&label);
        if out.iter().any(|s| s.prefix == prefix) {
            prefix = format!("{prefix}-{}", i + 1);
        }
        out.push(Source {
            path: path.clone(),
            label,
            prefix,
            entities,
        });
    }
    Ok(out)
}

fn same_file(a: &Path, b: &Path) -> bool {
    match (a.canonicalize(), b.canonicalize()) {
        (Ok(x), Ok(y)) => x == y,
        _ => a == b,
    }
}

/// A label as one entity-path part: lower case, letters, digits, `-` and `_`.
fn entity_name(label: &str) -> String {
    let mut s: String = label
        .to_lowercase()
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '_' {
                c
            } else {
                '-'
            }
        })
        .collect();
    while s.contains("--") {
        s = s.replace("--", "-");
    }
    let s = s.trim_matches('-').to_owned();
    if s.is_empty() || s.starts_with("__") {
        "run".to_owned()
    } else {
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labels_become_entity_names() {
        assert_eq!(
            entity_name("Camera row, ground = false"),
            "camera-row-ground-false"
        );
        assert_eq!(
            entity_name("0012-ground=false-amr-seed0"),
            "0012-ground-false-amr-seed0"
        );
        assert_eq!(entity_name("__x"), "run");
        assert_eq!(entity_name("!!"), "run");
    }
}
