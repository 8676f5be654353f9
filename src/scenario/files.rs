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
    load_with(path, &Overrides::default())
}

/// Settings given beside a scenario file (command-line flags), as dotted keys of the
/// file (`train.epochs`). They are merged into the file's table *before* validation, so
/// that every default derived from them (the maze's hidden widths from
/// `policy.memory_dim`, say) follows them exactly as if the file had said so.
#[derive(Clone, Debug, Default)]
pub struct Overrides(Vec<(String, toml::Value)>);

impl Overrides {
    /// No overrides.
    pub fn new() -> Self {
        Overrides::default()
    }

    /// Sets the dotted `key` to `value` (the last setting of a key wins).
    pub fn set(mut self, key: &str, value: impl Into<toml::Value>) -> Self {
        self.0.push((key.to_owned(), value.into()));
        self
    }

    /// Sets `key` to a path, or says why it cannot (a path that is not UTF-8 cannot be
    /// written into TOML).
    pub fn set_path(self, key: &str, path: &Path) -> std::result::Result<Self, String> {
        let text = path
            .to_str()
            .ok_or_else(|| format!("{} is not valid UTF-8", path.display()))?;
        Ok(self.set(key, text))
    }

    /// Whether nothing is overridden.
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    /// Writes every override into `table`; a key that runs through something other
    /// than a table is an error naming it.
    pub fn apply(&self, table: &mut toml::Table) -> std::result::Result<(), String> {
        self.0
            .iter()
            .try_for_each(|(k, v)| set_key(table, k, v.clone()))
    }
}

/// Reads a scenario file, merges `overrides` into it, then parses and validates.
pub fn load_with(path: &Path, overrides: &Overrides) -> Result<Scenario> {
    let text = read(path)?;
    let mut table: toml::Table = toml::from_str(&text).map_err(|e| parse_error(path, e))?;
    let mut notices = super::renamed::upgrade(&mut table, path);
    if !table.contains_key("base") && overrides.is_empty() && notices.is_empty() {
        // Straight from the text: the parser's messages then carry line and column.
        return parse(&text, path);
    }
    let base = table
        .get("base")
        .and_then(|b| b.as_str())
        .map(|b| path.parent().unwrap_or(Path::new(".")).join(b));
    let mut merged = with_base(path, table, 0, &mut notices)?;
    overrides
        .apply(&mut merged)
        .map_err(|m| Error::Usage(format!("{}: {m}", path.display())))?;
    let mut s = from_table(merged, path)?;
    s.base = base;
    notices.append(&mut s.notices);
    s.notices = notices;
    Ok(s)
}

/// Sets the dotted `key` of `table` to `value`, creating tables on the way; a key
/// that runs through something other than a table is an error naming it.
pub fn set_key(
    table: &mut toml::Table,
    key: &str,
    value: toml::Value,
) -> std::result::Result<(), String> {
    let parts: Vec<&str> = key.split('.').collect();
    let mut t = table;
    for (i, p) in parts.iter().enumerate() {
        if p.is_empty() {
            return Err(format!("`{key}` has an empty segment"));
        }
        if i + 1 == parts.len() {
            t.insert((*p).to_owned(), value);
            return Ok(());
        }
        let next = t
            .entry((*p).to_owned())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        t = match next {
            toml::Value::Table(inner) => inner,
            _ => {
                return Err(format!(
                    "`{}` is not a table, so `{key}` cannot be set",
                    parts[..=i].join(".")
                ))
            }
        };
    }
    Ok(())
}

/// A file's table with its `base` chain merged in (the `base` key itself removed),
/// old spellings upgraded, and a notice for each of those.
pub fn merged_table(path: &Path) -> Result<(toml::Table, Vec<String>)> {
    let text = read(path)?;
    let mut table: toml::Table = toml::from_str(&text).map_err(|e| parse_error(path, e))?;
    let mut notices = super::renamed::upgrade(&mut table, path);
    let merged = with_base(path, table, 0, &mut notices)?;
    Ok((merged, notices))
}

/// Validates a merged scenario table; `path` names it in messages. Settings merged in
/// after the files (flags, sweep cells) may still use an old place of a kind's setting:
/// they are moved there, each with a notice.
pub fn from_table(mut table: toml::Table, path: &Path) -> Result<Scenario> {
    let beside = format!("{} (a setting given beside it)", path.display());
    let notices = super::renamed::move_into_kind(&mut table, path, None, true, &beside)?;
    let raw: RawScenario = toml::Value::Table(table)
        .try_into()
        .map_err(|e| parse_error(path, e))?;
    let mut s = Checker { path }.scenario(raw)?;
    s.notices = notices;
    Ok(s)
}

/// Moves one file's settings written at an old place into the kind's section: the
/// file's own, or `base_kind`, that of the files it is based on.
fn own_moves(
    table: &mut toml::Table,
    path: &Path,
    base_kind: Option<&'static str>,
) -> Result<Vec<String>> {
    let kind = super::renamed::kind_of(table).or(base_kind);
    super::renamed::move_into_kind(table, path, kind, false, &path.display().to_string())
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

/// Merges `table` over its `base` chain; old spellings in the bases are upgraded too,
/// each with a notice added to `notices`.
fn with_base(
    path: &Path,
    mut table: toml::Table,
    depth: usize,
    notices: &mut Vec<String>,
) -> Result<toml::Table> {
    let Some(base) = table.remove("base") else {
        notices.extend(own_moves(&mut table, path, None)?);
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
    // A base that cannot be read or parsed is an error of the file that names it.
    let in_base = |e: Error| Error::Invalid {
        path: path.to_owned(),
        key: "base".into(),
        message: e.to_string(),
    };
    let base_text = read(&base_path).map_err(in_base)?;
    let mut base_table: toml::Table =
        toml::from_str(&base_text).map_err(|e| in_base(parse_error(&base_path, e)))?;
    notices.extend(super::renamed::upgrade(&mut base_table, &base_path));
    let mut merged = with_base(&base_path, base_table, depth + 1, notices)?;
    notices.extend(own_moves(
        &mut table,
        path,
        super::renamed::kind_of(&merged),
    )?);
    super::table::merge(&mut merged, table);
    Ok(merged)
}

/// Parses and validates scenario text; `path` is used in messages and to resolve nothing else.
pub fn parse(text: &str, path: &Path) -> Result<Scenario> {
    let mut table: toml::Table = toml::from_str(text).map_err(|e| parse_error(path, e))?;
    let notices = own_moves(&mut table, path, None)?;
    if !notices.is_empty() {
        let mut s = from_table(table, path)?;
        s.notices = notices;
        return Ok(s);
    }
    // Straight from the text: the parser's messages then carry line and column.
    let raw: RawScenario = toml::from_str(text).map_err(|e| parse_error(path, e))?;
    Checker { path }.scenario(raw)
}
