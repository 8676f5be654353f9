//! Old spellings of scenario settings, still read: each is rewritten to today's in the
//! parsed file before validation and reported as a notice naming the file, so that a
//! scenario written for an earlier version runs as it did and says what to change.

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
