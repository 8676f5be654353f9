//! The machine each task is known to need, as a table over carried states, and the
//! names the recording gives observations and actions.

use crate::scenario::Task;

/// A machine as a list of transitions `(state, observation id, action, next state)`,
/// with a name per state.
pub struct Machine {
    /// Each state's name.
    pub states: Vec<String>,
    /// `(state, observation id, action, next state)`.
    pub transitions: Vec<(usize, usize, usize, usize)>,
}

/// The observation with id `o` (the hot index, +4 under the repeat-first flag).
pub fn observation_name(task: Task, o: usize) -> String {
    match task {
        Task::TMaze { .. } => ["up", "down", "corridor", "junction"]
            .get(o)
            .map_or_else(|| format!("obs {o}"), |s| (*s).to_owned()),
        Task::RepeatFirst if o >= 4 => format!("{} (first)", o - 4),
        _ => o.to_string(),
    }
}

/// The action `a`.
pub fn action_name(task: Task, a: usize) -> String {
    match task {
        Task::TMaze { .. } => ["forward", "up", "down"]
            .get(a)
            .map_or_else(|| format!("action {a}"), |s| (*s).to_owned()),
        _ => a.to_string(),
    }
}

/// The machine with the task's minimal number of carried states (the state before
/// the first step merges with one of them: its observations are never seen again, or,
/// for repeat-previous, its first `d` actions are not scored).
pub fn known(task: Task) -> Machine {
    let mut transitions = Vec::new();
    let states: Vec<String> = match task {
        Task::TMaze { .. } => {
            for s in 0..2 {
                transitions.push((s, 0, 0, 0));
                transitions.push((s, 1, 0, 1));
                transitions.push((s, 2, 0, s));
                transitions.push((s, 3, 1 + s, s));
            }
            vec!["cue up".into(), "cue down".into()]
        }
        Task::Parity | Task::Count { .. } => {
            let n = task.minimal_states();
            for s in 0..n {
                for b in 0..2 {
                    let next = (s + b) % n;
                    transitions.push((s, b, next, next));
                }
            }
            (0..n).map(|s| format!("{s} ones")).collect()
        }
        Task::RepeatFirst => {
            for s in 0..4 {
                for o in 0..4 {
                    transitions.push((s, o + 4, o, o));
                    transitions.push((s, o, s, s));
                }
            }
            (0..4).map(|s| format!("first {s}")).collect()
        }
        Task::RepeatPrevious { delay } => {
            // A state holds the last `delay` symbols, the oldest as the top digit.
            let n = 4usize.pow(delay as u32);
            let top = n / 4;
            for s in 0..n {
                for o in 0..4 {
                    transitions.push((s, o, s / top, (s % top) * 4 + o));
                }
            }
            (0..n)
                .map(|s| {
                    (0..delay)
                        .rev()
                        .map(|k| ((s / 4usize.pow(k as u32)) % 4).to_string())
                        .collect::<Vec<_>>()
                        .join("")
                })
                .collect()
        }
    };
    Machine {
        states,
        transitions,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::env::tasks::TaskBatch;
    use crate::env::Env;
    use rand::SeedableRng;

    /// Every known machine, run from its state 0 on random episodes, earns every
    /// reward; its state count is the task's minimum.
    #[test]
    fn every_known_machine_solves_its_task() {
        for task in [
            Task::TMaze { length: 7 },
            Task::RepeatPrevious { delay: 1 },
            Task::RepeatPrevious { delay: 2 },
            Task::RepeatPrevious { delay: 3 },
            Task::RepeatFirst,
            Task::Parity,
            Task::Count { modulo: 3 },
            Task::Count { modulo: 5 },
        ] {
            let m = known(task);
            assert_eq!(m.states.len(), task.minimal_states(), "{task:?}");
            let mut rng = rand::rngs::StdRng::seed_from_u64(3);
            let mut b = TaskBatch::new(task, 40, &mut rng);
            let mut y = vec![0.0f32; task.obs_dim()];
            let mut state = vec![0usize; b.batch()];
            for _ in 0..task.horizon() {
                for (i, s) in state.iter_mut().enumerate() {
                    if !b.live(i) {
                        continue;
                    }
                    b.observe(i, &mut y);
                    let hot = y[..y.len().min(4)].iter().position(|&v| v == 1.0).unwrap();
                    let o = hot + if y.len() == 5 && y[4] == 1.0 { 4 } else { 0 };
                    let &(_, _, a, next) = m
                        .transitions
                        .iter()
                        .find(|t| t.0 == *s && t.1 == o)
                        .unwrap_or_else(|| panic!("{task:?}: no step from {s} under {o}"));
                    b.step(i, a);
                    *s = next;
                }
            }
            assert!((0..b.batch()).all(|i| b.at_goal(i)), "{task:?}");
        }
    }
}
