"""PyTorch reference of one AMR-PG maze update, for `amr bench` to compare against.

Same shapes as the Rust trainer: [y; m] (69 + D) -> ELU -> tanh -> tanh (W_m, no bias)
-> Gaussian head, batched over all rollouts, horizon T, backpropagation through the
whole memory chain, group-LASSO penalty, one Adam step. Observations and actions are
random: only the time is measured. Prints `update_seconds` and `rollout_forward_seconds`
(medians after a warm-up) on their own lines.
"""
import argparse
import statistics
import time

import torch
from torch import nn


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--batch", type=int, default=250)
    p.add_argument("--horizon", type=int, default=80)
    p.add_argument("--memory", type=int, default=300)
    p.add_argument("--hidden", type=int, default=369)
    p.add_argument("--obs", type=int, default=69)
    p.add_argument("--reps", type=int, default=5)
    p.add_argument("--threads", type=int, default=2)
    a = p.parse_args()
    torch.manual_seed(0)
    torch.set_num_threads(a.threads)
    n_in = a.obs + a.memory
    l1 = nn.Linear(n_in, a.hidden)
    l2 = nn.Linear(a.hidden, a.hidden)
    wm = nn.Linear(a.hidden, a.memory, bias=False)
    head = nn.Linear(a.memory, 2)
    params = [*l1.parameters(), *l2.parameters(), *wm.parameters(), *head.parameters()]
    opt = torch.optim.Adam(params, lr=1e-4)
    y = torch.rand(a.horizon, a.batch, a.obs)
    u = torch.randn(a.horizon, a.batch)
    w = torch.randn(a.batch)

    def cell(yt, m):
        x = torch.cat([yt, m], dim=1)
        return torch.tanh(wm(torch.tanh(l2(nn.functional.elu(l1(x))))))

    def update():
        m = torch.zeros(a.batch, a.memory)
        logp = 0.0
        for t in range(a.horizon):
            m = cell(y[t], m)
            z = head(m)
            mean, var = 20.0 * z[:, 0], torch.exp(z[:, 1]) + 1e-3
            logp = logp - 0.5 * torch.log(2 * torch.pi * var) - (u[t] - mean) ** 2 / (2 * var)
        loss = (logp * w).mean() + 0.5 * (wm.weight.shape[1] ** 0.5) * wm.weight.norm(dim=1).sum()
        opt.zero_grad()
        loss.backward()
        opt.step()

    def rollout():
        with torch.no_grad():
            m = torch.zeros(a.batch, a.memory)
            for t in range(a.horizon):
                m = cell(y[t], m)
                head(m)

    for name, f in [("update_seconds", update), ("rollout_forward_seconds", rollout)]:
        f()
        times = []
        for _ in range(a.reps):
            t0 = time.perf_counter()
            f()
            times.append(time.perf_counter() - t0)
        print(f"{name} {statistics.median(times):.4f}")
    print(f"torch {torch.__version__}, threads {torch.get_num_threads()}")


if __name__ == "__main__":
    main()
