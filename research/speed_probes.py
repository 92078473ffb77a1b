"""Probes of speed round three's levers (docs/performance.md), measured in one run, one
thread, beside today's code.

1. The one-env step: the eager env, the bench's compiled lever (the env's own methods under
   torch.compile) and the default, one kernel a step built ahead of time
   (rl_mapping/env/fused.py), against the Python reference; then fused over eager at
   B = 1, 2, 4 and 8 (where `fused.FUSED_ROWS` stops).
2. Stacked learners. `stacked_logits` gives S CNN-MLP or MLP nets' logits in one grouped
   convolution or batched matmul a layer (their weights stacked), against S batch-1 forwards;
   `restack` is the copy of the weights that each update would need.
3. Where a paper-profile update goes (one learner, one env): its 20 batch-1 acting calls
   (eager, through torch.compile, and with oneDNN's convolutions off) and its A2C update
   (the bootstrap, forward and backward of 20 observations, the clip and the Adam step).

    python -m research.speed_probes
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

import torch
from torch import nn

from rl_mapping.config import ArchConfig, TrainApp, TrainConfig
from rl_mapping.learners import a2c
from rl_mapping.learners.acting import act
from rl_mapping.learners.learner import Progress, Rollout, make_learner
from rl_mapping.learners.nets import build
from scripts.bench import env_rate, reference_rate


def one_env(steps: int = 2000) -> dict[str, float]:
    """µs a step + observation at B = 1: the Python reference, the eager env, the bench's
    compiled lever (the env's own methods under torch.compile), and the default (the fused
    kernel of rl_mapping/env/fused.py)."""
    cpu = torch.device("cpu")
    return {
        "reference": 1e6 / max(reference_rate(300) or 0.0 for _ in range(3)),
        "eager": 1e6 / max(env_rate(1, cpu, True, steps, kernel="eager") for _ in range(3)),
        "compiled_methods": 1e6 / env_rate(1, cpu, True, steps, compiled=True),
        "fused (the default)": 1e6 / max(env_rate(1, cpu, True, steps) for _ in range(3)),
    }


def crossover(batches=(1, 2, 4, 8), steps: int = 1200) -> dict[int, float]:
    """Step + observe of the fused path over the eager one at each batch (the best of three
    each): where `fused.FUSED_ROWS` should stop."""
    cpu = torch.device("cpu")
    best = {
        kernel: {
            b: max(env_rate(b, cpu, True, steps // b, kernel=kernel) for _ in range(3))
            for b in batches
        }
        for kernel in ("fused", "eager")
    }
    return {b: best["fused"][b] / best["eager"][b] for b in batches}


def stacked_logits(layers, heads, obs: torch.Tensor, S: int) -> torch.Tensor:
    """S nets' logits, learner s on rows s·b … (s+1)·b − 1 of obs `[S·b, C, W, W]`."""
    b = obs.shape[0] // S
    x = obs.view(S, b, *obs.shape[1:]).transpose(0, 1).reshape(b, -1, *obs.shape[2:])
    for module, weight, bias in layers:
        if isinstance(module, nn.Conv2d):  # grouped: learner s owns channel group s
            x = torch.conv2d(x, weight, bias, module.stride, groups=S)
        elif isinstance(module, nn.ReLU):
            x = torch.relu(x)
        elif isinstance(module, nn.Flatten):
            x = x.reshape(b, S, -1).transpose(0, 1)  # [S, b, F]
        else:
            x = torch.baddbmm(bias, x, weight)
    return torch.baddbmm(heads[1], x, heads[0]).reshape(S * b, -1)


def restack(nets):
    """The S nets' weights stacked: conv weights along their output channels, linear ones
    as `[S, in, out]` for a batched matmul."""
    layers = []
    for modules in zip(*(list(net.trunk.children()) for net in nets), strict=True):
        m = modules[0]
        if isinstance(m, nn.Conv2d):
            w = torch.cat([k.weight.contiguous() for k in modules])
            layers.append((m, w, torch.cat([k.bias for k in modules])))
        elif isinstance(m, nn.Linear):
            w = torch.stack([k.weight.t() for k in modules])
            layers.append((m, w, torch.stack([k.bias for k in modules])[:, None, :]))
        else:
            layers.append((m, None, None))
    heads = (
        torch.stack([n.policy.weight.t() for n in nets]),
        torch.stack([n.policy.bias for n in nets])[:, None, :],
    )
    return layers, heads


def timed(fn, calls: int) -> float:
    for _ in range(20):
        fn()
    start = time.perf_counter()
    for _ in range(calls):
        fn()
    return (time.perf_counter() - start) / calls * 1e6


def best(fn, calls: int, repeats: int = 3) -> float:
    """The fastest of `repeats` windows of `timed` (this VM's pace drifts within a run)."""
    return min(timed(fn, calls) for _ in range(repeats))


@torch.no_grad()
def stacked_row(arch: str, b: int, S: int, calls: int) -> dict[str, float]:
    """µs of S forwards (separate, as the rollout runs them) against one stacked pass."""
    nets = [build(ArchConfig(name=arch), 49, 4) for _ in range(S)]
    obs = torch.randn(S * b, 2, 49, 49)
    parts = [obs[s * b : (s + 1) * b] for s in range(S)]
    layers, heads = restack(nets)
    lone = torch.cat([net(part)[0] for net, part in zip(nets, parts, strict=True)])
    return {
        "separate": timed(
            lambda: [net(part) for net, part in zip(nets, parts, strict=True)], calls
        ),
        "stacked": timed(lambda: stacked_logits(layers, heads, obs, S), calls),
        "restack": timed(lambda: restack(nets), 50),
        "max_logit_difference": float((stacked_logits(layers, heads, obs, S) - lone).abs().max()),
    }


@torch.no_grad()
def acting_row(arch: str, calls: int) -> dict[str, float]:
    """µs of one batch-1 `act` (forward, softmax, draw) as training runs it, through
    torch.compile, and with oneDNN off (aten's own convolutions); each path's largest logit
    difference from the default."""
    net, obs, noise = build(ArchConfig(name=arch), 49, 4), torch.randn(1, 2, 49, 49), torch.rand(1)
    compiled = torch.compile(net)
    logits = net(obs)[0]
    row = {
        "eager": best(lambda: act(net, obs, noise), calls),
        "compiled": best(lambda: act(compiled, obs, noise), calls),
        "compiled_difference": float((compiled(obs)[0] - logits).abs().max()),
    }
    before = torch.backends.mkldnn.set_flags(False)  # once, not a context a call (~400 µs)
    try:
        row["no_onednn"] = best(lambda: act(net, obs, noise), calls)
        row["no_onednn_difference"] = float((net(obs)[0] - logits).abs().max())
    finally:
        torch.backends.mkldnn.set_flags(*before)
    return row


def update_ms(arch: str, calls: int = 40) -> float:
    """ms of one learner's A2C update at the paper's setting (the library's `a2c.update`: V of
    the 21st observation, the returns, forward and backward of 20, the clip, the Adam step)."""
    app = TrainApp(arch=ArchConfig(name=arch), train=TrainConfig(progress=False))
    with tempfile.TemporaryDirectory() as tmp:
        learner = make_learner(app, Path(tmp), slice(0, 1), torch.device("cpu"))
    n = app.train.n_steps
    rollout = Rollout(
        torch.randn(n + 1, 1, 2, 49, 49),
        torch.randint(4, (n, 1)),
        torch.rand(n, 1),
        torch.zeros(n, 1, dtype=torch.bool),
    )
    progress = Progress()
    return best(lambda: a2c.update(learner, rollout, learner.run_dir, progress), calls) / 1e3


def main() -> None:
    torch.set_num_threads(1)
    device = open("/proc/cpuinfo").read().split("model name")[1].split("\n")[0].strip(": \t")
    print(f"one thread, {device}, torch {torch.__version__}")
    us = one_env()
    for name, value in us.items():
        ratio = us["reference"] / value
        print(f"B = 1, {name}: {value:.0f} µs a step (+ observation), {ratio:.2f}× the reference")
    ratios = ", ".join(f"B = {b} {r:.2f}×" for b, r in crossover().items())
    print(f"the fused path over the eager one: {ratios}")
    for arch, b in (("cnn", 1), ("cnn", 16), ("mlp", 1), ("mlp", 16)):
        row = stacked_row(arch, b, 3, 300)
        print(
            f"3 learners, {arch}, b = {b}: separate {row['separate']:.0f} µs, "
            f"stacked {row['stacked']:.0f} µs ({row['separate'] / row['stacked']:.2f}×), "
            "restacking the weights "
            f"{row['restack']:.0f} µs, logits differ by ≤ {row['max_logit_difference']:.1e}"
        )
    for arch in ("cnn", "mlp"):
        row, update = acting_row(arch, 300), update_ms(arch)
        print(
            f"one {arch} learner's update: 20 acting calls {20 * row['eager'] / 1e3:.1f} ms "
            f"({row['eager']:.0f} µs each), its A2C update {update:.1f} ms; acting through "
            f"torch.compile {row['compiled']:.0f} µs (logits differ by "
            f"{row['compiled_difference']:.1e}), without oneDNN {row['no_onednn']:.0f} µs "
            f"(by {row['no_onednn_difference']:.1e})"
        )


if __name__ == "__main__":
    main()
