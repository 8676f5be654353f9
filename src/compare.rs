//! Several recorded runs side by side in one recording (`amr compare`): the same
//! suite's episode of each (map and path, camera, memory), their training curves in
//! shared views and their results in one table. Each source is copied whole under its
//! own prefix, so everything it holds stays browsable.

use crate::error::{Error, Result};
use crate::record::blueprint::{compare_layout, CompareColumn};
use crate::record::{reader, Recorder, Rgb};
use crate::results::{self, ResultRow};
use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write;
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

/// Every episode a recording draws (`world/.../{policy}/seed_NN/path`).
fn drawn(s: &Source) -> Vec<Drawn> {
    let mut out: Vec<Drawn> = s
        .entities
        .iter()
        .filter_map(|e| {
            let parts: Vec<&str> = e.split('/').collect();
            let n = parts.len();
            if n < 4 || parts[0] != "world" || parts[n - 1] != "path" {
                return None;
            }
            let seed = parts[n - 2].strip_prefix("seed_")?.parse().ok()?;
            Some(Drawn {
                scene: parts[1..n - 3].iter().map(|p| p.to_string()).collect(),
                policy: parts[n - 3].to_owned(),
                seed,
            })
        })
        .collect();
    out.sort();
    out.dedup();
    out
}

/// The episodes of a recording the spec selects: one per policy, at the chosen suite,
/// episode and seed.
fn choose(s: &Source, spec: &CompareSpec) -> Result<Vec<Drawn>> {
    let file = s.path.display();
    let all = drawn(s);
    if all.is_empty() {
        return Err(Error::Usage(format!(
            "{file}: no evaluation episode is drawn in it (compare reads recordings written by amr run or a sweep job)"
        )));
    }
    let suites: Vec<&str> = dedup(
        all.iter()
            .filter_map(|d| d.scene.first().map(String::as_str)),
    );
    let suite: Option<&str> = match &spec.suite {
        Some(x) if suites.contains(&x.as_str()) => Some(x.as_str()),
        Some(x) if suites.is_empty() => {
            return Err(Error::Usage(format!(
                "{file}: --suite {x}: this recording has no suites (a grid run)"
            )))
        }
        Some(x) => {
            return Err(Error::Usage(format!(
                "{file}: no suite `{x}` is drawn (--suite); it has: {}",
                suites.join(", ")
            )))
        }
        None if suites.contains(&"testing") => Some("testing"),
        None => suites.first().copied(),
    };
    let in_suite: Vec<&Drawn> = all
        .iter()
        .filter(|d| d.scene.first().map(String::as_str) == suite)
        .collect();
    let episodes: Vec<&str> = dedup(
        in_suite
            .iter()
            .filter_map(|d| d.scene.get(1).map(String::as_str)),
    );
    let episode = match suite {
        None => None,
        Some(x) => Some(*episodes.get(spec.episode).ok_or_else(|| {
            Error::Usage(format!(
                "{file}: --episode {}: suite `{x}` has {} recorded episodes ({}), counted from 0",
                spec.episode,
                episodes.len(),
                episodes.join(", ")
            ))
        })?),
    };
    let here: Vec<&Drawn> = in_suite
        .into_iter()
        .filter(|d| d.scene.get(1).map(String::as_str) == episode)
        .collect();
    let mut policies: Vec<&str> = dedup(here.iter().map(|d| d.policy.as_str()));
    // The methods in their usual order (PG, AMR-PG), then reduced policies by name.
    policies.sort_by_key(|p| {
        let rank = crate::method::Method::from_key(p).map_or(2, |m| m as usize);
        (rank, p.to_string())
    });
    if let Some(p) = spec
        .policies
        .iter()
        .find(|p| !policies.contains(&p.as_str()))
    {
        return Err(Error::Usage(format!(
            "{file}: no policy `{p}` is drawn (--policies); it has: {}",
            policies.join(", ")
        )));
    }
    let mut out = Vec::new();
    for p in policies {
        if !spec.policies.is_empty() && !spec.policies.iter().any(|x| x == p) {
            continue;
        }
        let seeds: Vec<u64> = here
            .iter()
            .filter(|d| d.policy == p)
            .map(|d| d.seed)
            .collect();
        let seed = match spec.seed {
            Some(k) if seeds.contains(&k) => k,
            Some(k) => {
                return Err(Error::Usage(format!(
                    "{file}: --seed {k}: policy `{p}` has seeds {} drawn",
                    seeds
                        .iter()
                        .map(u64::to_string)
                        .collect::<Vec<_>>()
                        .join(", ")
                )))
            }
            None => seeds[0],
        };
        let found = here.iter().find(|d| d.policy == p && d.seed == seed);
        out.extend(found.map(|d| (*d).clone()));
    }
    Ok(out)
}

/// The distinct values in first-seen order.
fn dedup<'a>(items: impl Iterator<Item = &'a str>) -> Vec<&'a str> {
    let mut out: Vec<&str> = Vec::new();
    for x in items {
        if !out.contains(&x) {
            out.push(x);
        }
    }
    out
}

/// `{label}: AMR-PG seed 3`.
fn title(sources: &[Source], c: &Chosen) -> String {
    let who = match crate::method::Method::from_key(&c.drawn.policy) {
        Some(m) => m.label().to_owned(),
        None => c.drawn.policy.clone(),
    };
    format!("{}: {who} seed {}", sources[c.source].label, c.drawn.seed)
}

/// Whether an entity belongs to the map a scene is drawn over: under `world`, no
/// policy's run in it, and not another episode's (a maze's map is the episode's own,
/// a vision apartment the suite's).
fn is_map_of(entity: &str, scene: &[String]) -> bool {
    let parts: Vec<&str> = entity.split('/').collect();
    if parts.first() != Some(&"world") || parts.iter().any(|p| p.starts_with("seed_")) {
        return false;
    }
    let rest = &parts[1..];
    if rest.is_empty() {
        return false;
    }
    for (j, s) in scene.iter().enumerate() {
        match rest.get(j) {
            None => return false,
            Some(p) if p == s => {}
            Some(p) => return j + 1 == scene.len() && !is_episode(p) && rest.len() > j + 1,
        }
    }
    // Within the scene: only the map, not a policy's subtree without runs below it.
    scene.is_empty() || rest.get(scene.len()) == Some(&"map")
}

/// `maze_03`, `episode_00`: one recorded episode of a suite.
fn is_episode(part: &str) -> bool {
    ["maze_", "episode_"].iter().any(|p| {
        part.strip_prefix(p)
            .is_some_and(|n| !n.is_empty() && n.bytes().all(|b| b.is_ascii_digit()))
    })
}

/// `{policy}/seed_NN`.
fn run_part(d: &Drawn) -> String {
    format!("{}/{}", d.policy, crate::record::paths::seed_key(d.seed))
}

fn column(s: &Source, d: &Drawn, title: &str) -> CompareColumn {
    let root = format!("/{}", s.prefix);
    let scene = d.scene.join("/");
    let under = |top: &str| -> String {
        if scene.is_empty() {
            format!("{top}/{}", run_part(d))
        } else {
            format!("{top}/{scene}/{}", run_part(d))
        }
    };
    let has = |e: &str| s.entities.contains(e);
    let activation = format!("{}/activation", under("memory"));
    let saliency = format!("memory/{}/saliency", run_part(d));
    let camera = under("camera");
    CompareColumn {
        title: title.to_owned(),
        map: s
            .entities
            .iter()
            .filter(|e| is_map_of(e, &d.scene))
            .map(|e| format!("{root}/{e}"))
            .collect(),
        episode: format!("{root}/{}", under("world")),
        camera: has(&format!("{camera}/rgb")).then(|| format!("{root}/{camera}")),
        activation: has(&activation).then(|| format!("{root}/{activation}")),
        saliency: has(&saliency).then(|| format!("{root}/{saliency}")),
        root,
    }
}

/// Whether an entity is one of the policy's training curves: `curves/{metric}/{policy}/seed_NN`.
fn is_curve_of(entity: &str, d: &Drawn) -> bool {
    let parts: Vec<&str> = entity.split('/').collect();
    parts.len() == 4
        && parts[0] == "curves"
        && parts[2] == d.policy
        && parts[3] == crate::record::paths::seed_key(d.seed)
}

/// One training curve of a column, as copied into the comparison.
struct ColumnCurve {
    /// Index into the columns.
    column: usize,
    /// Today's name of the curve (a recording written before the sampled curves were
    /// renamed shares the view of the same curve under its new name).
    metric: String,
    /// Its entity in the comparison (leading `/`, under the source's prefix).
    entity: String,
}

/// Every column's training curves.
fn curves(sources: &[Source], chosen: &[Chosen]) -> Vec<ColumnCurve> {
    let mut out = Vec::new();
    for (column, c) in chosen.iter().enumerate() {
        let s = &sources[c.source];
        for e in s.entities.iter().filter(|e| is_curve_of(e, &c.drawn)) {
            let stored = e.split('/').nth(1).unwrap_or("").to_owned();
            out.push(ColumnCurve {
                column,
                metric: crate::train::checkpoint::current_curve_name(stored),
                entity: format!("/{}/{e}", s.prefix),
            });
        }
    }
    out
}

/// `(metric, entities)`: one view per metric holding every column's curve of it.
fn views(curves: &[ColumnCurve]) -> Vec<(String, Vec<String>)> {
    let mut by: BTreeMap<String, Vec<String>> = BTreeMap::new();
    for c in curves {
        by.entry(c.metric.clone())
            .or_default()
            .push(c.entity.clone());
    }
    by.into_iter().collect()
}

/// The columns' per-seed results, one row per suite and metric and one column per
/// compared policy, as Markdown.
fn results_table(sources: &[Source], chosen: &[Chosen], titles: &[String]) -> String {
    let mut read: BTreeMap<usize, Vec<ResultRow>> = BTreeMap::new();
    for c in chosen {
        if let std::collections::btree_map::Entry::Vacant(v) = read.entry(c.source) {
            // A recording without results (e.g. one written live and stopped) still compares.
            v.insert(results::read(&sources[c.source].path).unwrap_or_default());
        }
    }
    // Each column's rows (one per suite), found once.
    let rows: Vec<Vec<&ResultRow>> = chosen
        .iter()
        .map(|c| {
            read[&c.source]
                .iter()
                .filter(|r| r.method == c.drawn.policy && r.seed == c.drawn.seed as i64)
                .collect()
        })
        .collect();
    let mut keys: Vec<(String, String)> = Vec::new();
    for column in &rows {
        for r in column {
            for m in r.metrics.keys() {
                let k = (r.suite.clone(), m.clone());
                if !keys.contains(&k) {
                    keys.push(k);
                }
            }
        }
    }
    let cell = |column: &[&ResultRow], suite: &str, metric: &str| -> Option<f64> {
        column
            .iter()
            .find(|r| r.suite == suite)
            .and_then(|r| r.metrics.get(metric).copied())
    };
    // A policy's memory measures repeat in every suite: shown once where they agree.
    let whole_policy = |metric: &str| -> bool {
        if !metric.starts_with("effective_dims") {
            return false;
        }
        let suites: Vec<&String> = keys
            .iter()
            .filter(|k| k.1 == metric)
            .map(|k| &k.0)
            .collect();
        suites.len() > 1
            && rows.iter().all(|column| {
                let mut values = suites.iter().filter_map(|s| cell(column, s, metric));
                let first = values.next();
                values.all(|v| Some(v) == first)
            })
    };
    let mut out = String::new();
    let _ = writeln!(out, "| suite | metric | {} |", titles.join(" | "));
    let _ = writeln!(out, "|---|---|{}", "---|".repeat(titles.len()));
    let row = |out: &mut String, place: &str, suite: &str, metric: &str| {
        let cells: Vec<String> = rows
            .iter()
            .map(|column| cell(column, suite, metric).map_or("-".to_owned(), number))
            .collect();
        let _ = writeln!(out, "| {place} | {metric} | {} |", cells.join(" | "));
    };
    let mut once: Vec<&(String, String)> = Vec::new();
    for k in keys.iter().filter(|k| whole_policy(&k.1)) {
        if !once.iter().any(|o| o.1 == k.1) {
            once.push(k);
        }
    }
    for (suite, metric) in &once {
        row(&mut out, "every suite", suite, metric);
    }
    for (suite, metric) in keys.iter().filter(|k| !whole_policy(&k.1)) {
        // The grid's results have no suite.
        let place = if suite.is_empty() {
            "-"
        } else {
            suite.as_str()
        };
        row(&mut out, place, suite, metric);
    }
    out
}

/// Counts as integers, the rest with four significant digits.
fn number(v: f64) -> String {
    if v.fract() == 0.0 && v.abs() < 1e9 {
        format!("{v:.0}")
    } else if v.abs() >= 100.0 {
        format!("{v:.2}")
    } else {
        format!("{v:.4}")
    }
}

fn summary_markdown(sources: &[Source], titles: &[String], table: &str) -> String {
    let mut out = String::from("# Side by side\n\n");
    for s in sources {
        let _ = writeln!(
            out,
            "- **{}**: `{}` (under `/{}`)",
            s.label,
            s.path.display(),
            s.prefix
        );
    }
    let _ = writeln!(out, "\nColumns: {}.\n\n{table}", titles.join("; "));
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_maze_episode_is_drawn_over_its_own_map_only() {
        let scene = vec!["testing".to_owned(), "maze_00".to_owned()];
        assert!(is_map_of("world/testing/maze_00/map/boxes", &scene));
        assert!(!is_map_of("world/testing/maze_01/map/boxes", &scene));
        assert!(!is_map_of("world/testing/maze_00/amr/seed_00/path", &scene));
        assert!(!is_map_of("world/new-colours/maze_00/map/boxes", &scene));
        assert!(!is_map_of("training/map/boxes", &scene));
    }

    #[test]
    fn a_vision_episode_is_drawn_over_its_suites_apartment() {
        let scene = vec!["testing".to_owned(), "episode_00".to_owned()];
        assert!(is_map_of("world/testing/apartment/walls", &scene));
        assert!(!is_map_of("world/widened/apartment/walls", &scene));
        assert!(!is_map_of(
            "world/testing/episode_01/amr/seed_00/path",
            &scene
        ));
    }

    #[test]
    fn a_grid_path_is_drawn_over_the_grid() {
        assert!(is_map_of("world/map/cells", &[]));
        assert!(!is_map_of("world/amr/seed_00/path", &[]));
    }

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
