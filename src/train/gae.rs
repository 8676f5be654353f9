//! Generalised advantage estimation (Schulman et al., ICLR 2016), as cleanrl's PPO
//! computes it, on a batch laid out as the rollouts are (`[t * batch + n]`): rewards are
//! the negated step costs, a finished episode's later steps carry nothing, and an
//! episode cut at the horizon while running is bootstrapped from the value of the
//! state it reached.

/// Advantages `A_t` and the value targets `R_t = A_t + V(s_t)` of every step.
#[derive(Clone, Debug, PartialEq)]
pub struct Advantages {
    /// `A_t`, `[t * batch + n]` (0 where the episode was over).
    pub advantages: Vec<f64>,
    /// `A_t + V(s_t)`, the value head's target.
    pub returns: Vec<f64>,
}

/// `delta_t = r_t + gamma V(s_{t+1}) (1 - done_{t+1}) - V(s_t)` and
/// `A_t = delta_t + gamma lambda (1 - done_{t+1}) A_{t+1}`, over `steps` steps of
/// `batch` episodes: `rewards[k]`, `values[k]` and `live[k]` at `k = t * batch + n`
/// (`live`: the episode was running at step `t`, so `r_t` is the policy's), and
/// `last_values[n]` the value of the state each episode reached after the last step
/// (used only where it is still running; 0 where the horizon is the episode's true
/// end, as in every kind here, whose episodes run whole within one rollout).
pub fn gae(
    batch: usize,
    steps: usize,
    (rewards, values, live): (&[f64], &[f64], &[bool]),
    last_values: &[f64],
    (gamma, lambda): (f64, f64),
) -> Advantages {
    let len = batch * steps;
    assert!(
        rewards.len() == len && values.len() == len && live.len() == len,
        "one reward, value and live flag per step and episode"
    );
    assert_eq!(last_values.len(), batch, "one bootstrap value per episode");
    let mut advantages = vec![0.0; len];
    for (n, &last_value) in last_values.iter().enumerate() {
        let mut next_advantage = 0.0;
        for t in (0..steps).rev() {
            let k = t * batch + n;
            if !live[k] {
                next_advantage = 0.0;
                continue;
            }
            // Whether the episode still runs at step t + 1: then its value is the
            // bootstrap; at the horizon, the value of the state it reached.
            let (next_live, next_value) = match t + 1 < steps {
                true => (live[k + batch], values[k + batch]),
                false => (true, last_value),
            };
            let carry = if next_live { 1.0 } else { 0.0 };
            let delta = rewards[k] + gamma * next_value * carry - values[k];
            next_advantage = delta + gamma * lambda * carry * next_advantage;
            advantages[k] = next_advantage;
        }
    }
    let returns = advantages
        .iter()
        .zip(values)
        .zip(live)
        .map(|((a, v), &l)| if l { a + v } else { 0.0 })
        .collect();
    Advantages {
        advantages,
        returns,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_a_hand_computed_case() {
        // One episode of three steps that ends after the second (its goal), one cut
        // at the horizon while running; gamma 0.9, lambda 0.5.
        let (g, l) = (0.9, 0.5);
        // Layout [t * 2 + n]: episode 0 then 1 at each step.
        let rewards = [1.0, 0.0, 2.0, 1.0, 0.0, -1.0];
        let values = [0.5, 0.2, 0.4, 0.3, 9.0, 0.6];
        let live = [true, true, true, true, false, true];
        let last = [7.0, 0.8];
        let a = gae(2, 3, (&rewards, &values, &live), &last, (g, l));
        // Episode 0: step 1 is its last (step 2 not live): delta_1 = 2 - 0.4 = 1.6, A_1 = 1.6;
        // delta_0 = 1 + 0.9 * 0.4 - 0.5 = 0.86, A_0 = 0.86 + 0.45 * 1.6 = 1.58.
        // Episode 1: delta_2 = -1 + 0.9 * 0.8 - 0.6 = -0.88, A_2 = -0.88;
        // delta_1 = 1 + 0.9 * 0.6 - 0.3 = 1.24, A_1 = 1.24 + 0.45 * -0.88 = 0.844;
        // delta_0 = 0 + 0.9 * 0.3 - 0.2 = 0.07, A_0 = 0.07 + 0.45 * 0.844 = 0.4498.
        let want = [1.58, 0.4498, 1.6, 0.844, 0.0, -0.88];
        for (k, (x, w)) in a.advantages.iter().zip(want).enumerate() {
            assert!((x - w).abs() < 1e-12, "step {k}: {x} vs {w}");
        }
        let targets = [2.08, 0.6498, 2.0, 1.144, 0.0, -0.28];
        for (k, (x, w)) in a.returns.iter().zip(targets).enumerate() {
            assert!((x - w).abs() < 1e-12, "return {k}: {x} vs {w}");
        }
    }

    #[test]
    fn lambda_one_gives_the_discounted_return_minus_the_value() {
        let rewards = [1.0, 2.0, 3.0];
        let values = [0.1, 0.2, 0.3];
        let a = gae(1, 3, (&rewards, &values, &[true; 3]), &[0.0], (0.5, 1.0));
        let returns = [1.0 + 0.5 * 2.0 + 0.25 * 3.0, 2.0 + 0.5 * 3.0, 3.0];
        for t in 0..3 {
            assert!((a.advantages[t] - (returns[t] - values[t])).abs() < 1e-12);
            assert!((a.returns[t] - returns[t]).abs() < 1e-12);
        }
    }
}
