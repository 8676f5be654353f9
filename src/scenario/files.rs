//! Reading scenario files: `base = "other.toml"` chains merged table by table (key by
//! key; arrays and values replaced whole), then parsed and validated.

use super::check::Checker;
use super::raw::RawScenario;
use super::Scenario;
use crate::error::{Error, Result};
use std::path::Path;

/// Reads, parses and validates a scenario file.
///
/// A file may start from another with `base = "other.toml"` (relative to its own
/// folder): tables merge key by key, anything else the file sets replaces the base's.
/// The evaluation-only maze scenarios use this so that their training part, and so
/// their checkpoints, are exactly those of `maze.toml`.
pub fn load(path: &Path) -> Result<Scenario> {
    let text = read(path)?;
    let table: toml::Table = toml::from_str(&text).map_err(|e| parse_error(path, e))?;
    if !table.contains_key("base") {
        return parse(&text, path);
    }
    let base = table
        .get("base")
        .and_then(|b| b.as_str())
        .map(|b| path.parent().unwrap_or(Path::new(".")).join(b));
    let merged = with_base(path, table, 0)?;
    let raw: RawScenario = toml::Value::Table(merged)
        .try_into()
        .map_err(|e| parse_error(path, e))?;
    let mut s = Checker { path }.scenario(raw)?;
    s.base = base;
    Ok(s)
}

/// A file's table with its `base` chain merged in (the `base` key itself removed).
pub fn merged_table(path: &Path) -> Result<toml::Table> {
    let text = read(path)?;
    let table: toml::Table = toml::from_str(&text).map_err(|e| parse_error(path, e))?;
    with_base(path, table, 0)
}

/// Validates a merged scenario table; `path` names it in messages.
pub fn from_table(table: toml::Table, path: &Path) -> Result<Scenario> {
    let raw: RawScenario = toml::Value::Table(table)
        .try_into()
        .map_err(|e| parse_error(path, e))?;
    Checker { path }.scenario(raw)
}

fn read(path: &Path) -> Result<String> {
    std::fs::read_to_string(path).map_err(|source| Error::Io {
        path: path.to_owned(),
        source,
    })
}

fn parse_error(path: &Path, e: impl std::fmt::Display) -> Error {
    Error::Parse {
        path: path.to_owned(),
        message: e.to_string(),
    }
}

fn with_base(path: &Path, mut table: toml::Table, depth: usize) -> Result<toml::Table> {
    let Some(base) = table.remove("base") else {
        return Ok(table);
    };
    let Some(base) = base.as_str() else {
        return Err(Error::Invalid {
            path: path.to_owned(),
            key: "base".into(),
            message: "must be the path of another scenario file, as a string".into(),
        });
    };
    if depth >= 4 {
        return Err(Error::Invalid {
            path: path.to_owned(),
            key: "base".into(),
            message: "bases nest more than 4 deep (is there a cycle?)".into(),
        });
    }
    let base_path = path.parent().unwrap_or(Path::new(".")).join(base);
    let base_text = read(&base_path)?;
    let base_table: toml::Table =
        toml::from_str(&base_text).map_err(|e| parse_error(&base_path, e))?;
    let mut merged = with_base(&base_path, base_table, depth + 1)?;
    merge(&mut merged, table);
    Ok(merged)
}

fn merge(into: &mut toml::Table, from: toml::Table) {
    for (k, v) in from {
        match (into.get_mut(&k), v) {
            (Some(toml::Value::Table(a)), toml::Value::Table(b)) => merge(a, b),
            (_, v) => {
                into.insert(k, v);
            }
        }
    }
}

/// Parses and validates scenario text; `path` is used in messages and to resolve nothing else.
pub fn parse(text: &str, path: &Path) -> Result<Scenario> {
    let raw: RawScenario = toml::from_str(text).map_err(|e| parse_error(path, e))?;
    Checker { path }.scenario(raw)
}
