//! One column of the layout per chosen episode, and the training curves they share.

use super::scene::{is_map_of, run_part};
use super::{Chosen, Drawn, Source};
use crate::record::blueprint::CompareColumn;
use std::collections::BTreeMap;

pub(super) fn column(s: &Source, d: &Drawn, title: &str) -> CompareColumn {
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
pub(super) fn is_curve_of(entity: &str, d: &Drawn) -> bool {
    let parts: Vec<&str> = entity.split('/').collect();
    parts.len() == 4
        && parts[0] == "curves"
        && parts[2] == d.policy
        && parts[3] == crate::record::paths::seed_key(d.seed)
}

/// One training curve of a column, as copied into the comparison.
pub(super) struct ColumnCurve {
    /// Index into the columns.
    pub(super) column: usize,
    /// Today's name of the curve (a recording written before the sampled curves were
    /// renamed shares the view of the same curve under its new name).
    pub(super) metric: String,
    /// Its entity in the comparison (leading `/`, under the source's prefix).
    pub(super) entity: String,
}

/// Every column's training curves.
pub(super) fn curves(sources: &[Source], chosen: &[Chosen]) -> Vec<ColumnCurve> {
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
pub(super) fn views(curves: &[ColumnCurve]) -> Vec<(String, Vec<String>)> {
    let mut by: BTreeMap<String, Vec<String>> = BTreeMap::new();
    for c in curves {
        by.entry(c.metric.clone())
            .or_default()
            .push(c.entity.clone());
    }
    by.into_iter().collect()
}
