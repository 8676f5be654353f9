//! Old spellings of scenario settings, still read: each is rewritten to today's in the
//! parsed file before validation and reported as a notice naming the file, so that a
//! scenario written for an earlier version runs as it did and says what to change.
//! Among them are the sections only some kinds have, which once stood at the top level
//! and now live in the kind's section (`[prune]` is `[maze.prune]`).

use crate::error::{Error, Result};
use std::path::Path;

/// `(table, old key, new key)`: a key that was renamed within its table.
const KEYS: [(&str, &str, &str); 1] = [("evaluate", "samples", "episodes_per_maze")];

/// `(table, key, old value, new value)`: a string value that was renamed.
const VALUES: [(&str, &str, &str, &str); 1] =
    [("maze.sensor.camera", "pixel_sample", "centre", "center")];

/// Rewrites the old spellings in one file's table; returns a notice per rewrite.
pub(super) fn upgrade(table: &mut toml::Table, path: &Path) -> Vec<String> {
    let mut notices = Vec::new();
    for (at, old, new) in KEYS {
        let Some(t) = table_at(table, at) else {
            continue;
        };
        if !t.contains_key(old) {
            continue;
        }
        if t.contains_key(new) {
            // Both given: leave both, so that validation refuses the old one by name.
            continue;
        }
        if let Some(v) = t.remove(old) {
            t.insert(new.to_owned(), v);
            notices.push(format!(
                "{}: `[{at}] {old}` is now `{new}` (read as it; rename the key)",
                path.display()
            ));
        }
    }
    for (at, key, old, new) in VALUES {
        let Some(t) = table_at(table, at) else {
            continue;
        };
        if t.get(key).and_then(|v| v.as_str()) == Some(old) {
            t.insert(key.to_owned(), toml::Value::String(new.to_owned()));
            notices.push(format!(
                "{}: `[{at}] {key} = \"{old}\"` is now \"{new}\" (read as it; change the value)",
                path.display()
            ));
        }
    }
    notices
}

/// The table at a dotted path, if every part of it is a table.
fn table_at<'t>(table: &'t mut toml::Table, dotted: &str) -> Option<&'t mut toml::Table> {
    let mut t = table;
    for part in dotted.split('.') {
        t = t.get_mut(part)?.as_table_mut()?;
    }
    Some(t)
}

/// A top-level section or key that moved into the kinds' sections.
struct Moved {
    /// Where it was (dotted).
    from: &'static str,
    /// Where it is, under the kind's section (dotted).
    to: &'static str,
    /// The kinds that have it.
    kinds: &'static [&'static str],
    /// Why the other kinds do not.
    elsewhere: &'static str,
}

/// The path classifier's keys, once in `[analysis]`, now in `[maze.routes]`.
const ROUTES: &str = "the path classifier reads maze paths";

const MOVED: [Moved; 12] = [
    Moved {
        from: "suites",
        to: "suites",
        kinds: &["maze"],
        elsewhere: "a [vision] scenario lists [[vision.suites]]; the grid reads its greedy Moore machine",
    },
    Moved {
        from: "evaluate",
        to: "evaluate",
        kinds: &["maze", "vision"],
        elsewhere: "the grid reads its greedy Moore machine",
    },
    Moved {
        from: "prune",
        to: "prune",
        kinds: &["maze", "vision"],
        elsewhere: "the grid's softmax memory gives a dead dimension a nonzero share, so removing it changes the policy",
    },
    Moved {
        from: "record.first_tab",
        to: "first_tab",
        kinds: &["maze"],
        elsewhere: "a [vision] recording opens on its testing suite",
    },
    Moved { from: "analysis.wall_band", to: "routes.wall_band", kinds: &["maze"], elsewhere: ROUTES },
    Moved { from: "analysis.wall_fraction", to: "routes.wall_fraction", kinds: &["maze"], elsewhere: ROUTES },
    Moved { from: "analysis.corridor", to: "routes.corridor", kinds: &["maze"], elsewhere: ROUTES },
    Moved { from: "analysis.left_wall_x", to: "routes.left_wall_x", kinds: &["maze"], elsewhere: ROUTES },
    Moved { from: "analysis.top_wall_y", to: "routes.top_wall_y", kinds: &["maze"], elsewhere: ROUTES },
    Moved { from: "analysis.strategy_within", to: "routes.strategy_within", kinds: &["maze"], elsewhere: ROUTES },
    Moved { from: "analysis.path_rule", to: "routes.path_rule", kinds: &["maze"], elsewhere: ROUTES },
    Moved { from: "analysis.route_obstacle", to: "routes.route_obstacle", kinds: &["maze"], elsewhere: ROUTES },
];

/// The kind section a table gives, if any.
pub(super) fn kind_of(table: &toml::Table) -> Option<&'static str> {
    super::SECTIONS.into_iter().find(|k| table.contains_key(*k))
}

/// How a dotted setting is written in a file: `[[suites]]`, `[prune]`, `[record] first_tab`.
fn written(dotted: &str, value: &toml::Value) -> String {
    let is_tables = |v: &toml::Value| {
        v.as_array()
            .is_some_and(|a| !a.is_empty() && a.iter().all(|x| x.is_table()))
    };
    match (dotted.rsplit_once('.'), value) {
        (_, v) if is_tables(v) => format!("[[{dotted}]]"),
        (_, toml::Value::Table(_)) => format!("[{dotted}]"),
        (Some((table, key)), _) => format!("[{table}] {key}"),
        (None, _) => format!("`{dotted}`"),
    }
}

/// Moves the settings written at their old place into `kind`'s section (the table's
/// own kind section when `kind` is none). One file's settings (`merge` false): a file
/// that gives both places is refused, naming both. Settings merged in afterwards
/// (command-line flags, sweep cells; `merge` true) are merged over the new place, key
/// by key. `source` names where they came from in the notices.
pub(super) fn move_into_kind(
    table: &mut toml::Table,
    path: &Path,
    kind: Option<&'static str>,
    merge: bool,
    source: &str,
) -> Result<Vec<String>> {
    let Some(kind) = kind.or_else(|| kind_of(table)) else {
        // Validation says that an environment section is missing.
        return Ok(Vec::new());
    };
    let mut notices = Vec::new();
    for m in &MOVED {
        let (parent, key) = match m.from.rsplit_once('.') {
            Some((parent, key)) => (Some(parent), key),
            None => (None, m.from),
        };
        let holder = match parent {
            Some(p) => match table_at(table, p) {
                Some(t) => t,
                None => continue,
            },
            None => &mut *table,
        };
        let Some(value) = holder.remove(key) else {
            continue;
        };
        let old = written(m.from, &value);
        let new_dotted = format!("{kind}.{}", m.to);
        let new = written(&new_dotted, &value);
        if !m.kinds.contains(&kind) {
            let places: Vec<String> = m
                .kinds
                .iter()
                .map(|k| written(&format!("{k}.{}", m.to), &value))
                .collect();
            let kinds: Vec<String> = m.kinds.iter().map(|k| format!("[{k}]")).collect();
            return Err(Error::Invalid {
                path: path.to_owned(),
                key: m.from.to_owned(),
                message: format!(
                    "exists only in {} scenarios, as {}; this is a [{kind}] scenario: {}",
                    kinds.join(" and "),
                    places.join(" and "),
                    m.elsewhere
                ),
            });
        }
        let (to_parent, to_key) = new_dotted.rsplit_once('.').expect("a kind's key is dotted");
        let dest = table_or_new(table, to_parent).ok_or_else(|| Error::Invalid {
            path: path.to_owned(),
            key: to_parent.to_owned(),
            message: "must be a table".into(),
        })?;
        if dest.contains_key(to_key) && !merge {
            return Err(Error::Invalid {
                path: path.to_owned(),
                key: m.from.to_owned(),
                message: format!("is written both as {old} and as {new}: keep {new}"),
            });
        }
        // As a file merges over its base: tables key by key, anything else replaced.
        super::table::merge(dest, toml::Table::from_iter([(to_key.to_owned(), value)]));
        notices.push(format!(
            "{source}: {old} is now {new} (read as it; move it there)"
        ));
    }
    Ok(notices)
}

/// The table at a dotted path, tables created on the way; none if something else is there.
fn table_or_new<'t>(table: &'t mut toml::Table, dotted: &str) -> Option<&'t mut toml::Table> {
    let mut t = table;
    for part in dotted.split('.') {
        t = t
            .entry(part.to_owned())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()))
            .as_table_mut()?;
    }
    Some(t)
}
