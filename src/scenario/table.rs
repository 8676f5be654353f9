//! The one merge of the schema's TOML tables, below both its users: a file over its
//! `base` (files.rs) and a setting written at an old place over the new one
//! (renamed.rs), so both merge alike.

/// Merges `from` over `into`: tables key by key, anything else replaced.
pub(super) fn merge(into: &mut toml::Table, from: toml::Table) {
    for (k, v) in from {
        match (into.get_mut(&k), v) {
            (Some(toml::Value::Table(a)), toml::Value::Table(b)) => merge(a, b),
            (_, v) => {
                into.insert(k, v);
            }
        }
    }
}
