"""f32 GEMM rate of PyTorch's CPU BLAS (MKL) at the maze network's shapes, for README
"Performance": `x @ w.T` (250x369 @ 369x369) and `dZ^T X` (369x20000 @ 20000x369),
best of 7, on 1 and 2 threads."""
import time

import torch


def best(f, iters=30, reps=7):
    f()
    t = float("inf")
    for _ in range(reps):
        s = time.perf_counter()
        for _ in range(iters):
            f()
        t = min(t, (time.perf_counter() - s) / iters)
    return t


for threads in (1, 2):
    torch.set_num_threads(threads)
    x, w = torch.rand(250, 369), torch.rand(369, 369)
    dz, xs = torch.rand(20000, 369), torch.rand(20000, 369)
    fwd = best(lambda: x @ w.T)
    wgrad = best(lambda: dz.T @ xs, iters=3)
    print(
        f"torch {torch.__version__}, {threads} thread(s), MKL {torch.backends.mkl.is_available()}: "
        f"250x369x369 {2 * 250 * 369 * 369 / fwd / 1e9:.1f} GFLOP/s, "
        f"369x20000x369 {2 * 369 * 20000 * 369 / wgrad / 1e9:.1f} GFLOP/s"
    )
