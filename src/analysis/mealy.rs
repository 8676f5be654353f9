//! The machine of the memory carried from step to step, read off a policy's episodes:
//! a state is the (quantised) memory carried into a step, `m_{t-1}`; the table maps
//! (state, observation) to (action, next state). That is a Mealy machine: its action
//! depends on the state and the observation, so it counts the states a task needs to
//! carry (the T-maze's 2), where a Moore machine over `m_t`, which also holds the
//! current observation, needs more.
//!
//! Pairs never visited are don't-cares: two states may merge when they agree on every
//! observation both have seen, and their successors there may merge too. The smallest
//! such partition that is closed (every class's successors under an observation lie in
//! one class) is found by search; past a budget the answer is the partition that
//! treats an unvisited pair as a distinct output, which is always closed, and is
//! marked as not proven minimal.

use super::moore::relabel;

/// One step of an episode as the machine reads it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MealyStep {
    /// The carried state (an id of the quantised `m_{t-1}`).
    pub state: usize,
    /// The observation (an id).
    pub observation: usize,
    /// The action the policy took.
    pub action: usize,
    /// The carried state of the next step (the quantised `m_t`).
    pub next: usize,
}

/// A deterministic table over dense state and observation ids.
#[derive(Clone, Debug, PartialEq)]
pub struct MealyMachine {
    states: usize,
    observations: usize,
    /// `table[s * observations + o]`: the action and the next state, if visited.
    table: Vec<Option<(usize, usize)>>,
    /// Steps whose (state, observation) had been seen before with another action or
    /// next state (the quantisation merged memories the policy tells apart); the first
    /// one seen is kept.
    pub conflicts: usize,
}

/// A partition of a machine's states into the classes of a smaller equivalent one.
#[derive(Clone, Debug, PartialEq)]
pub struct Minimised {
    /// Each state's class.
    pub class: Vec<usize>,
    /// Number of classes: the minimised machine's states.
    pub count: usize,
    /// Whether the search proved no smaller closed partition exists.
    pub proven: bool,
}

impl MealyMachine {
    /// The table of `steps`, whose state and observation ids are below `states` and
    /// `observations`.
    pub fn from_steps(steps: &[MealyStep], states: usize, observations: usize) -> Self {
        let mut m = MealyMachine {
            states,
            observations,
            table: vec![None; states * observations],
            conflicts: 0,
        };
        for s in steps {
            let cell = &mut m.table[s.state * observations + s.observation];
            match cell {
                None => *cell = Some((s.action, s.next)),
                Some(e) if *e != (s.action, s.next) => m.conflicts += 1,
                Some(_) => {}
            }
        }
        m
    }

    /// Number of states.
    pub fn states(&self) -> usize {
        self.states
    }

    /// The action and next state of `state` under `observation`, if visited.
    pub fn step(&self, state: usize, observation: usize) -> Option<(usize, usize)> {
        self.table[state * self.observations + observation]
    }

    /// Which pairs of states can never share a class: a defined observation with other
    /// actions, or with successors that cannot (the fixpoint of that rule).
    fn incompatible(&self) -> Vec<Vec<bool>> {
        let n = self.states;
        let mut bad = vec![vec![false; n]; n];
        let mut changed = true;
        while changed {
            changed = false;
            for p in 0..n {
                for q in p + 1..n {
                    if bad[p][q] {
                        continue;
                    }
                    let clash =
                        (0..self.observations).any(|o| match (self.step(p, o), self.step(q, o)) {
                            (Some((a, x)), Some((b, y))) => a != b || (x != y && bad[x][y]),
                            _ => false,
                        });
                    if clash {
                        (bad[p][q], bad[q][p]) = (true, true);
                        changed = true;
                    }
                }
            }
        }
        bad
    }

    /// Whether `class` (every state's) makes a deterministic machine: in each class,
    /// under each observation, the visited successors lie in one class.
    pub fn is_closed(&self, class: &[usize]) -> bool {
        let count = class.iter().max().map_or(0, |m| m + 1);
        let mut to = vec![None; count * self.observations];
        for s in 0..self.states {
            for o in 0..self.observations {
                if let Some((_, next)) = self.step(s, o) {
                    let slot = &mut to[class[s] * self.observations + o];
                    match slot {
                        None => *slot = Some(class[next]),
                        Some(c) if *c != class[next] => return false,
                        Some(_) => {}
                    }
                }
            }
        }
        true
    }

    /// The smallest closed partition of compatible states, searched up to `budget`
    /// assignments; past it, [`MealyMachine::refined`].
    pub fn minimise(&self, budget: usize) -> Minimised {
        let bad = self.incompatible();
        let n = self.states;
        let mut spent = 0;
        for k in 1..=n {
            let mut class = vec![usize::MAX; n];
            match self.search(&bad, k, 0, &mut class, &mut spent, budget) {
                Some(true) => {
                    return Minimised {
                        count: class.iter().max().map_or(0, |m| m + 1),
                        class,
                        proven: true,
                    }
                }
                Some(false) => {}
                None => break,
            }
        }
        let mut m = self.refined();
        m.proven = false;
        m
    }

    /// Assigns states `s..` to at most `k` classes, each new class opened in order;
    /// `Some(true)`: a closed partition is in `class`; `None`: the budget ran out.
    fn search(
        &self,
        bad: &[Vec<bool>],
        k: usize,
        s: usize,
        class: &mut [usize],
        spent: &mut usize,
        budget: usize,
    ) -> Option<bool> {
        if s == class.len() {
            return Some(self.is_closed(class));
        }
        *spent += 1;
        if *spent > budget {
            return None;
        }
        let open = class[..s]
            .iter()
            .filter(|&&c| c != usize::MAX)
            .max()
            .map_or(0, |m| m + 1);
        for c in 0..open.min(k) + usize::from(open < k) {
            if (0..s).any(|p| class[p] == c && bad[p][s]) {
                continue;
            }
            class[s] = c;
            match self.search(bad, k, s + 1, class, spent, budget)? {
                true => return Some(true),
                false => class[s] = usize::MAX,
            }
        }
        Some(false)
    }

    /// The partition of partition refinement with an unvisited pair as an output of
    /// its own (as the grid's Moore machine is minimised): always closed, minimal when
    /// every pair was visited.
    pub fn refined(&self) -> Minimised {
        let n = self.states;
        let mut class = relabel(
            (0..n)
                .map(|s| {
                    (0..self.observations)
                        .map(|o| self.step(s, o).map(|e| e.0))
                        .collect::<Vec<_>>()
                })
                .collect(),
        );
        loop {
            let keys: Vec<Vec<Option<usize>>> = (0..n)
                .map(|s| {
                    let mut k = vec![Some(class[s])];
                    k.extend((0..self.observations).map(|o| self.step(s, o).map(|e| class[e.1])));
                    k
                })
                .collect();
            let refined = relabel(keys);
            let done = refined.iter().max() == class.iter().max();
            class = refined;
            if done {
                break;
            }
        }
        Minimised {
            count: class.iter().max().map_or(0, |m| m + 1),
            class,
            proven: true,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn step(state: usize, observation: usize, action: usize, next: usize) -> MealyStep {
        MealyStep {
            state,
            observation,
            action,
            next,
        }
    }

    #[test]
    fn parity_carried_in_four_states_minimises_to_two() {
        // State = (parity, t mod 2) as 2 * parity + t % 2: twice the states it needs.
        let mut steps = Vec::new();
        for s in 0..4 {
            for bit in 0..2 {
                let parity = (s / 2 + bit) % 2;
                steps.push(step(s, bit, parity, 2 * parity + (s % 2 + 1) % 2));
            }
        }
        let m = MealyMachine::from_steps(&steps, 4, 2);
        let min = m.minimise(10_000);
        assert_eq!((min.count, min.proven), (2, true));
        assert_eq!(min.class[0], min.class[1]);
        assert_ne!(min.class[0], min.class[2]);
        assert_eq!(m.refined().count, 2);
    }

    #[test]
    fn unvisited_pairs_are_dont_cares_and_disagreeing_states_stay_apart() {
        // A T-maze-like trace: state 0 at the start (sees only cues), states 1 and 2 the
        // two cues remembered, state 3 a copy of 1 that only ever saw the junction.
        let steps = [
            step(0, 0, 0, 1),
            step(0, 1, 0, 2),
            step(1, 2, 0, 1),
            step(1, 3, 1, 3),
            step(2, 2, 0, 2),
            step(2, 3, 2, 2),
            step(3, 3, 1, 3),
        ];
        let m = MealyMachine::from_steps(&steps, 4, 4);
        let min = m.minimise(10_000);
        // 0 merges with 1 (or 2: they never share an observation with it), 3 with 1;
        // 1 and 2 act differently at the junction and never merge.
        assert_eq!((min.count, min.proven), (2, true));
        assert_ne!(min.class[1], min.class[2]);
        assert!(m.is_closed(&min.class));
        // Treating the unvisited pairs as outputs keeps more states.
        assert!(m.refined().count > 2);
    }

    #[test]
    fn past_the_budget_the_refined_partition_is_closed_and_not_proven() {
        let steps: Vec<MealyStep> = (0..6).map(|s| step(s, s % 2, s % 3, (s + 1) % 6)).collect();
        let m = MealyMachine::from_steps(&steps, 6, 2);
        let min = m.minimise(1);
        assert!(!min.proven);
        assert!(m.is_closed(&min.class));
        let exact = m.minimise(1_000_000);
        assert!(exact.proven && exact.count <= min.count);
        // Conflicting visits are counted, the first one kept.
        let m = MealyMachine::from_steps(&[step(0, 0, 1, 0), step(0, 0, 2, 0)], 1, 1);
        assert_eq!((m.conflicts, m.step(0, 0)), (1, Some((1, 0))));
    }
}
