"""PyTorch reference of one vision AMR-PG epoch, for `amr bench` to compare against.

Same network as the Rust trainer: an H x W x 4 frame -> conv 32@8/4, 64@4/2, 64@3/2
(ReLU, valid padding) -> FC 256 tanh = y_t; m_t = tanh(W_m [y_t; m_{t-1}]) (100, no
bias); a linear head of 4 (two means, two log-variances). An epoch as PyTorch code
would write it: the rollout, step by step without autograd (the CNN on the batch's
frames, then the memory); the update, the CNN with autograd on all the epoch's frames
at once, the memory chain through time, log-probabilities times advantages, the
group-LASSO penalty, backward and one Adam step. Frames and actions are random: only
the time is measured. Prints `rollout_forward_seconds`, `update_seconds` and
`epoch_seconds` (medians after a warm-up), one per line.
"""
import argparse
import statistics
import time

import torch
from torch import nn


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--size", type=int, default=128)
    p.add_argument("--batch", type=int, default=3)
    p.add_argument("--horizon", type=int, default=200)
    p.add_argument("--memory", type=int, default=100)
    p.add_argument("--reps", type=int, default=3)
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--mkldnn", type=int, default=1)
    a = p.parse_args()
    torch.manual_seed(0)
    torch.set_num_threads(a.threads)
    torch.backends.mkldnn.enabled = bool(a.mkldnn)
    convs = nn.Sequential(
        nn.Conv2d(4, 32, 8, 4), nn.ReLU(),
        nn.Conv2d(32, 64, 4, 2), nn.ReLU(),
        nn.Conv2d(64, 64, 3, 2), nn.ReLU(),
        nn.Flatten(),
    )
    with torch.no_grad():
        flat = convs(torch.zeros(1, 4, a.size, a.size)).shape[1]
    fc = nn.Linear(flat, 256)
    wm = nn.Linear(256 + a.memory, a.memory, bias=False)
    head = nn.Linear(a.memory, 4)
    params = [*convs.parameters(), *fc.parameters(), *wm.parameters(), *head.parameters()]
    opt = torch.optim.Adam(params, lr=1e-4)
    frames = torch.rand(a.horizon, a.batch, 4, a.size, a.size)
    u = torch.randn(a.horizon, a.batch, 2)
    w = torch.randn(a.batch)

    def encode(x):
        return torch.tanh(fc(convs(x)))

    def rollout():
        with torch.no_grad():
            m = torch.zeros(a.batch, a.memory)
            for t in range(a.horizon):
                y = encode(frames[t])
                m = torch.tanh(wm(torch.cat([y, m], dim=1)))
                z = head(m)
                _ = z[:, :2] + torch.exp(0.5 * z[:, 2:]) * torch.randn(a.batch, 2)

    def update():
        y = encode(frames.reshape(-1, 4, a.size, a.size)).reshape(a.horizon, a.batch, 256)
        m = torch.zeros(a.batch, a.memory)
        logp = 0.0
        for t in range(a.horizon):
            m = torch.tanh(wm(torch.cat([y[t], m], dim=1)))
            z = head(m)
            mean, var = z[:, :2], torch.exp(z[:, 2:]) + 0.01
            logp = logp + (-(u[t] - mean) ** 2 / (2 * var) - 0.5 * torch.log(var)).sum(dim=1)
        loss = (logp * w).mean() + 0.5 * wm.weight.norm(dim=1).sum()
        opt.zero_grad()
        loss.backward()
        opt.step()

    times = {"rollout": [], "update": []}
    for rep in range(a.reps + 1):
        t0 = time.perf_counter()
        rollout()
        t1 = time.perf_counter()
        update()
        t2 = time.perf_counter()
        if rep > 0:
            times["rollout"].append(t1 - t0)
            times["update"].append(t2 - t1)
    r = statistics.median(times["rollout"])
    u_ = statistics.median(times["update"])
    print(f"torch {torch.__version__}, {a.threads} thread(s), mkldnn {a.mkldnn}, {a.size}x{a.size}")
    print(f"rollout_forward_seconds {r:.4f}")
    print(f"update_seconds {u_:.4f}")
    print(f"epoch_seconds {r + u_:.4f}")


if __name__ == "__main__":
    main()
