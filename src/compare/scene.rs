//! Which recorded episode each compared recording shows: its suite, episode, policies
//! and seed, and the map it is drawn over.

use super::{Chosen, CompareSpec, Drawn, Source};
use crate::error::{Error, Result};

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
pub(super) fn choose(s: &Source, spec: &CompareSpec) -> Result<Vec<Drawn>> {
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
pub(super) fn title(sources: &[Source], c: &Chosen) -> String {
    let who = match crate::method::Method::from_key(&c.drawn.policy) {
        Some(m) => m.label().to_owned(),
        None => c.drawn.policy.clone(),
    };
    format!("{}: {who} seed {}", sources[c.source].label, c.drawn.seed)
}

/// Whether an entity belongs to the map a scene is drawn over: under `world`, no
/// policy's run in it, and not another episode's (a maze's map is the episode's own,
/// a vision apartment the suite's).
pub(super) fn is_map_of(entity: &str, scene: &[String]) -> bool {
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
            Some(p) => {
                return j + 1 == scene.len()
                    && !crate::record::paths::is_episode(p)
                    && rest.len() > j + 1
            }
        }
    }
    // Within the scene: only the map, not a policy's subtree without runs below it.
    scene.is_empty() || rest.get(scene.len()) == Some(&"map")
}

/// `{policy}/seed_NN`.
pub(super) fn run_part(d: &Drawn) -> String {
    format!("{}/{}", d.policy, crate::record::paths::seed_key(d.seed))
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
}
