"""PyTorch's GRU / LSTM on a case given as JSON on stdin, for tests/cells.rs.

Input: {"cell": "gru"|"lstm", "inputs": I, "hidden": H, "batch": B, "steps": T,
"params": [...] (weight_ih, weight_hh, bias_ih, bias_hh, flat, PyTorch's layout),
"x": [...] (T x B x I), "h0": [...], "c0": [...] (lstm), "w": [...] (T x B x H)}.
Output: {"h": h_1..h_T flat, "grad": d(sum w . h)/d params in the same order,
"dx": d/dx, "dh0": d/dh0}, all in float64.
"""
import json
import sys
import warnings

# torch warns at import when numpy is absent; nothing here needs numpy.
warnings.filterwarnings("ignore", message="Failed to initialize NumPy")

import torch  # noqa: E402


def main():
    case = json.load(sys.stdin)
    n_in, n_h = case["inputs"], case["hidden"]
    b, t = case["batch"], case["steps"]
    cls = {"gru": torch.nn.GRU, "lstm": torch.nn.LSTM}[case["cell"]]
    net = cls(n_in, n_h).double()
    flat = torch.tensor(case["params"], dtype=torch.float64)
    at = 0
    for name in ["weight_ih_l0", "weight_hh_l0", "bias_ih_l0", "bias_hh_l0"]:
        p = getattr(net, name)
        n = p.numel()
        with torch.no_grad():
            p.copy_(flat[at : at + n].view_as(p))
        at += n
    assert at == flat.numel(), "parameter count"
    x = torch.tensor(case["x"], dtype=torch.float64).view(t, b, n_in).requires_grad_()
    h0 = torch.tensor(case["h0"], dtype=torch.float64).view(1, b, n_h).requires_grad_()
    if case["cell"] == "lstm":
        c0 = torch.tensor(case["c0"], dtype=torch.float64).view(1, b, n_h)
        out, _ = net(x, (h0, c0))
    else:
        out, _ = net(x, h0)
    w = torch.tensor(case["w"], dtype=torch.float64).view(t, b, n_h)
    (out * w).sum().backward()
    grad = torch.cat(
        [getattr(net, n).grad.reshape(-1) for n in ["weight_ih_l0", "weight_hh_l0", "bias_ih_l0", "bias_hh_l0"]]
    )
    json.dump(
        {
            "h": out.detach().reshape(-1).tolist(),
            "grad": grad.tolist(),
            "dx": x.grad.reshape(-1).tolist(),
            "dh0": h0.grad.reshape(-1).tolist(),
        },
        sys.stdout,
    )


if __name__ == "__main__":
    main()
