//! The policy and value terms of PPO's loss (Schulman et al. 2017, as cleanrl's
//! `ppo_atari_lstm.py` writes them), on head outputs, with their gradients: the
//! groundwork of a PPO learner. Every function averages over the steps it counts.

use crate::linalg::Real;
use crate::policy::ActionHead;

/// What the clipped surrogate reports besides its value (cleanrl's diagnostics).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SurrogateStats {
    /// `mean max(-A r, -A clip(r, 1 - eps, 1 + eps))`, `r = exp(log pi - log pi_old)`.
    pub loss: f64,
    /// Share of counted steps whose ratio left `[1 - eps, 1 + eps]`.
    pub clip_fraction: f64,
    /// `mean (r - 1) - log r`, the low-variance estimate of KL(old || new).
    pub approx_kl: f64,
}

/// The clipped surrogate of PPO on `steps` rows of head outputs `z` (`steps x dim`):
/// the actions taken, their log-probabilities under the policy that acted, their
/// advantages and whether each step counts. Adds its gradient with respect to `z`,
/// times `scale`, into `dz`: `-A r d log pi / dz` where the unclipped term is the
/// larger, nothing where the clipped one is (its ratio is a constant there).
pub fn clipped_surrogate<R: Real, H: ActionHead>(
    head: &H,
    z: &[R],
    actions: &[H::Action],
    (old_log_prob, advantages, counted): (&[f64], &[f64], &[bool]),
    clip: f64,
    scale: f64,
    dz: &mut [R],
) -> SurrogateStats {
    let d = head.dim();
    let steps = actions.len();
    assert!(
        z.len() == steps * d && dz.len() == steps * d,
        "one head row per step"
    );
    let n = counted.iter().filter(|&&c| c).count().max(1) as f64;
    let mut s = SurrogateStats::default();
    for k in (0..steps).filter(|&k| counted[k]) {
        let zk = &z[k * d..(k + 1) * d];
        let log_ratio = head.log_prob(zk, actions[k]).to_f64() - old_log_prob[k];
        let ratio = log_ratio.exp();
        let a = advantages[k];
        let unclipped = -a * ratio;
        let clipped = -a * ratio.clamp(1.0 - clip, 1.0 + clip);
        s.loss += unclipped.max(clipped) / n;
        if (ratio - 1.0).abs() > clip {
            s.clip_fraction += 1.0 / n;
        }
        s.approx_kl += ((ratio - 1.0) - log_ratio) / n;
        // The max takes the unclipped branch where it is the larger (ties included:
        // there the two agree and the clipped one is flat only outside the range).
        if unclipped >= clipped {
            let w = R::from_f64(-a * ratio * scale / n);
            head.add_grad_log_prob(zk, actions[k], w, &mut dz[k * d..(k + 1) * d]);
        }
    }
    s
}

/// The value loss `mean 1/2 (v - R)^2` over counted steps, or with `clip`
/// `mean 1/2 max((v - R)^2, (v_old + clip(v - v_old, -c, c) - R)^2)`; adds its gradient
/// with respect to `v`, times `scale`, into `dv`.
pub fn value_loss(
    values: &[f64],
    (old_values, returns, counted): (&[f64], &[f64], &[bool]),
    clip: Option<f64>,
    scale: f64,
    dv: &mut [f64],
) -> f64 {
    let n = counted.iter().filter(|&&c| c).count().max(1) as f64;
    let mut loss = 0.0;
    for k in (0..values.len()).filter(|&k| counted[k]) {
        let (v, r) = (values[k], returns[k]);
        let plain = (v - r).powi(2);
        let (term, grad) = match clip {
            None => (plain, v - r),
            Some(c) => {
                let old = old_values[k];
                let moved = old + (v - old).clamp(-c, c);
                let clipped = (moved - r).powi(2);
                // The clipped value is flat in v outside [old - c, old + c].
                let inside = (v - old).abs() < c;
                if plain >= clipped {
                    (plain, v - r)
                } else {
                    (clipped, if inside { moved - r } else { 0.0 })
                }
            }
        };
        loss += 0.5 * term / n;
        dv[k] += scale * grad / n;
    }
    loss
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::policy::Categorical;
    use crate::testing::{assert_close, numeric_gradient as numeric};

    #[test]
    fn the_surrogates_gradient_matches_finite_differences_clipped_or_not() {
        let head = Categorical { n: 3 };
        let z = [
            0.3, -0.2, 0.5, 1.0, 0.1, -0.7, -0.4, 0.2, 0.9, 0.0, 0.0, 0.3,
        ];
        let actions = [0, 2, 1, 2];
        let counted = [true, true, true, false];
        // The surrogate at `z` with these old log-probabilities and advantages, its
        // gradient into `dz`.
        let surrogate = |old: &[f64], adv: &[f64], z: &[f64], dz: &mut [f64]| {
            clipped_surrogate(&head, z, &actions, (old, adv, &counted), 0.2, 1.0, dz)
        };
        let check = |old: &[f64], adv: &[f64]| {
            let mut dz = vec![0.0; 12];
            let s = surrogate(old, adv, &z, &mut dz);
            let loss = |z: &[f64]| surrogate(old, adv, z, &mut [0.0; 12]).loss;
            assert_close(&dz, &numeric(&loss, &z), 1e-7, "d surrogate / dz");
            (s, dz)
        };
        let now: Vec<f64> = (0..4)
            .map(|k| head.log_prob(&z[k * 3..k * 3 + 3], actions[k]))
            .collect();
        // Old log-probabilities: step 0 near the new one (ratio inside the range),
        // steps 1 and 2 far (ratio clipped on one side or the other), step 3 not counted.
        // Step 1: ratio e^0.6 = 1.82 > 1.2 with A > 0: clipped, flat; step 2: ratio
        // e^-0.7 = 0.50 < 0.8 with A < 0: clipped, flat; step 0 inside: unclipped.
        let (s, dz) = check(
            &[now[0] + 0.05, now[1] - 0.6, now[2] + 0.7, now[3]],
            &[1.5, 0.8, -1.2, 3.0],
        );
        assert!((s.clip_fraction - 2.0 / 3.0).abs() < 1e-12);
        assert!(dz[3..12].iter().all(|&g| g == 0.0));
        assert!(dz[..3].iter().any(|&g| g != 0.0));
        assert!(s.approx_kl > 0.0);
        // Where the clipped branch is the smaller one the ratio is not cut off: a
        // ratio far above the range with A < 0 keeps its gradient.
        let (_, dz) = check(
            &[now[0] - 0.9, now[1], now[2], now[3]],
            &[-1.0, 0.0, 0.0, 0.0],
        );
        assert!(dz[..3].iter().any(|&g| g != 0.0));
    }

    #[test]
    fn the_value_losss_gradient_matches_finite_differences_clipped_or_not() {
        let v = [0.5, 2.0, -1.0, 0.3];
        let old = [0.4, 1.0, -0.95, 0.0];
        let ret = [1.0, 0.0, -3.0, 9.0];
        let counted = [true, true, true, false];
        for clip in [None, Some(0.2)] {
            let f = |v: &[f64]| value_loss(v, (&old, &ret, &counted), clip, 1.0, &mut [0.0; 4]);
            let mut dv = [0.0; 4];
            value_loss(&v, (&old, &ret, &counted), clip, 1.0, &mut dv);
            assert_close(&dv, &numeric(&f, &v), 1e-6, &format!("dv, clip {clip:?}"));
            assert_eq!(dv[3], 0.0);
        }
        // With the clip: v = 2 moved far from old = 1 toward a target of 0 and further:
        // plain (2 - 0)^2 = 4 beats the clipped (1.2 - 0)^2, so its gradient is plain.
        let mut dv = [0.0; 4];
        value_loss(&v, (&old, &ret, &counted), Some(0.2), 1.0, &mut dv);
        assert!((dv[1] - 2.0 / 3.0).abs() < 1e-12);
    }
}
