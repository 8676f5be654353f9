"""cleanrl's PPO loss (ppo_atari_lstm.py) on head outputs given as JSON on stdin, for
tests/pytorch.rs: a categorical policy's logits z (N x A) and values v (N), with the
batch's actions, old log-probabilities, advantages, old values and returns.
Output: the loss's terms and d loss / d z, d loss / d v, in float64.
"""
import json
import sys
import warnings

# torch warns at import when numpy is absent; nothing here needs numpy.
warnings.filterwarnings("ignore", message="Failed to initialize NumPy")

import torch  # noqa: E402


def main():
    c = json.load(sys.stdin)
    n, a = c["n"], c["actions_n"]
    f64 = lambda k: torch.tensor(c[k], dtype=torch.float64)
    z = f64("z").view(n, a).requires_grad_()
    v = f64("v").requires_grad_()
    actions = torch.tensor(c["actions"], dtype=torch.int64)
    dist = torch.distributions.Categorical(logits=z)
    logratio = dist.log_prob(actions) - f64("old_logp")
    ratio = logratio.exp()
    adv, clip = f64("adv"), c["clip"]
    pg_loss = torch.max(-adv * ratio, -adv * torch.clamp(ratio, 1 - clip, 1 + clip)).mean()
    ret, old_v = f64("returns"), f64("old_v")
    v_clipped = old_v + torch.clamp(v - old_v, -clip, clip)
    v_loss = 0.5 * torch.max((v - ret) ** 2, (v_clipped - ret) ** 2).mean()
    entropy = dist.entropy().mean()
    loss = pg_loss - c["ent_coef"] * entropy + c["vf_coef"] * v_loss
    loss.backward()
    json.dump(
        {
            "pg": [pg_loss.item()],
            "v": [v_loss.item()],
            "entropy": [entropy.item()],
            "approx_kl": [((ratio - 1) - logratio).mean().item()],
            "clipfrac": [((ratio - 1.0).abs() > clip).double().mean().item()],
            "dz": z.grad.reshape(-1).tolist(),
            "dv": v.grad.tolist(),
        },
        sys.stdout,
    )


if __name__ == "__main__":
    main()
