//! Reading a `.rrd` back with rerun's own decoder (tests and `amr results`).

use crate::error::{Error, Result};
use rerun::log::Chunk;
use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

/// Calls `each` with every chunk of the recording store (the blueprint's are skipped).
pub(crate) fn for_each_chunk(path: &Path, mut each: impl FnMut(&Chunk)) -> Result<()> {
    use rerun::external::re_log_encoding::DecoderApp;
    use rerun::log::LogMsg;
    let err = |e: &dyn std::fmt::Display| Error::Recording(format!("{}: {e}", path.display()));
    let file = std::fs::File::open(path).map_err(|e| err(&e))?;
    for msg in DecoderApp::decode_eager(std::io::BufReader::new(file)).map_err(|e| err(&e))? {
        let LogMsg::ArrowMsg(store_id, arrow_msg) = msg.map_err(|e| err(&e))? else {
            continue;
        };
        if store_id.is_recording() {
            each(&Chunk::from_arrow_msg(&arrow_msg).map_err(|e| err(&e))?);
        }
    }
    Ok(())
}

/// Every scalar series under `prefix` that has an index on `timeline`:
/// entity path (with leading `/`) -> `(time, value)` sorted by time.
pub fn read_scalars(
    path: &Path,
    prefix: &str,
    timeline: &str,
) -> Result<BTreeMap<String, Vec<(i64, f64)>>> {
    let component = rerun::Scalars::descriptor_scalars().component;
    let timeline = rerun::TimelineName::try_new(timeline)
        .map_err(|e| Error::Recording(format!("{}: {e}", path.display())))?;
    let prefix = rerun::EntityPath::from(prefix);
    let mut out: BTreeMap<String, Vec<(i64, f64)>> = BTreeMap::new();
    for_each_chunk(path, |chunk| {
        if !chunk.entity_path().starts_with(&prefix) {
            return;
        }
        let rows = chunk
            .iter_component_indices(timeline, component)
            .zip(chunk.iter_slices::<f64>(component));
        for ((t, _row), values) in rows {
            out.entry(chunk.entity_path().to_string())
                .or_default()
                .extend(values.iter().map(|v| (t.as_i64(), *v)));
        }
    })?;
    for v in out.values_mut() {
        v.sort_by_key(|(t, _)| *t);
    }
    Ok(out)
}

/// Every entity path in a recording (with leading `/`; the blueprint's excluded) with
/// the timelines its data sits on; `static` for data logged as static.
pub fn entities(path: &Path) -> Result<BTreeMap<String, BTreeSet<String>>> {
    let mut out: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for_each_chunk(path, |chunk| {
        let timelines = out.entry(chunk.entity_path().to_string()).or_default();
        if chunk.is_static() {
            timelines.insert("static".to_owned());
        }
        timelines.extend(chunk.timelines().keys().map(|t| t.to_string()));
    })?;
    Ok(out)
}
