"""`make bench`'s reward-recipe section: the PPO recipe's samples/s on today's path (49×49
windows pooled in every epoch) against the fast path (PATHS), bf16 beside it, the round-two
recipe, two processes side by side (`make train-rl`), and each path's fp32 floor: the one-thread
matmul roofline over the FLOPs a sample costs (`flops_per_sample`, from the layer shapes).
`make bench-recipe` (python -m scripts.bench_recipe): this section alone, into results/bench.json.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

import torch

from rl_mapping.config import TrainApp
from rl_mapping.env.observation import observation_channels, observation_shape
from rl_mapping.learners import ppo
from rl_mapping.learners.a2c import train_many
from rl_mapping.learners.nets import build
from rl_mapping.run.recipes import recipe
from rl_mapping.runinfo import cpu_name, git_revision, write_json
from scripts.bench import matmul_flops
from scripts.bench_page import markdown

# name: (recipe, overrides). "full" is today's path, kept as the comparison row.
FAST = ("env.observation=multiscale", "algo.rollout_values=true")  # the recipe's fast path
PATHS: dict[str, tuple[str, tuple[str, ...]]] = {  # "full": today's path, the comparison row
    "full": ("ppo_reward", ()),
    "multiscale": ("ppo_reward", FAST[:1]),
    "fast": ("ppo_reward", FAST),
    "fast_bf16": ("ppo_reward", (*FAST, "train.autocast=bf16")),
    "v2": ("ppo_reward_v2", ()),
    "v2_fast": ("ppo_reward_v2", FAST[1:]),
    "v2_bf16": ("ppo_reward_v2", (*FAST[1:], "train.autocast=bf16")),
}
FP32 = ("full", "multiscale", "fast", "v2", "v2_fast")  # the paths with an fp32 floor
ROUNDS = 3


def path_app(name: str) -> TrainApp:
    recipe_name, overrides = PATHS[name]
    quiet = ("train.eval_every=0", "train.eval_episodes=0", "train.progress=false")
    return recipe(recipe_name, *overrides, *quiet, "train.average_last=0", "threads=1")


def forward_macs(net: torch.nn.Module, shape: tuple[int, ...]) -> int:
    """Multiply-adds of one forward pass of `net` on one observation of `shape`, counted by
    hooks from the layer shapes (linears: in·out; convs: out_h·out_w·k²·c_in·c_out)."""
    macs = 0

    def count(module, inputs, output):
        nonlocal macs
        if isinstance(module, torch.nn.Conv2d):
            k = module.kernel_size[0] * module.kernel_size[1]
            macs += output[0].numel() * k * module.in_channels
        elif isinstance(module, torch.nn.Linear):
            macs += module.in_features * module.out_features

    hooks = [m.register_forward_hook(count) for m in net.modules()]
    with torch.no_grad():
        net(torch.zeros(1, *shape))
    for hook in hooks:
        hook.remove()
    return macs


def flops_per_sample(app: TrainApp) -> float:
    """FLOPs the PPO recipe spends on one sample: the acting forward, the no-grad pass that
    reads V and log π of the rollout ((n + 1)/n observations a sample; with
    algo.rollout_values only the last, 1/n), and algo.epochs forward and backward passes
    (backward ≈ 2 × forward)."""
    n, env = app.train.n_steps, app.env
    net = build(app.arch, env.window, env.num_actions, observation_channels(env), env.levels)
    kept = getattr(app.algo, "rollout_values", False)  # then only the last observation's V
    passes = 1 + (1 / n if kept else (n + 1) / n) + 3 * app.algo.epochs
    return passes * 2.0 * forward_macs(net, observation_shape(env))


def path_rate(name: str, updates: int) -> float:
    """Training samples/s of path `name` of PATHS on one thread: `updates` updates timed after
    a 2-update warm-up (no held-out evaluations, no checkpoints but the last)."""
    app = path_app(name)
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    with tempfile.TemporaryDirectory() as tmp:
        train_many([app], [Path(tmp) / "warm-up"], max_updates=2, update_fn=ppo.update)
        (_, result), *_ = train_many([app], [Path(tmp) / "run"], None, updates, ppo.update)
    torch.set_num_threads(threads)
    return result["samples_per_second"]


def side_by_side(name: str, updates: int) -> list[float]:
    """Path `name` in two processes at once, one thread each: samples/s of each."""
    code = (
        "import json, sys; from scripts.bench_recipe import path_rate; "
        f"print(json.dumps(path_rate(sys.argv[1], {updates})))"
    )
    env, command = {**os.environ, "OMP_NUM_THREADS": "1"}, [sys.executable, "-c", code, name]
    jobs = [subprocess.Popen(command, env=env, stdout=subprocess.PIPE) for _ in range(2)]
    return [float(job.communicate()[0].decode().strip().splitlines()[-1]) for job in jobs]


def reward_recipe_section(quick: bool = False) -> dict[str, Any]:
    """The section `"reward_recipe"` of results/bench.json."""
    # ~15 s a path a round here: the v2 recipe's 7,680-sample updates take ~3 s each
    updates = {name: 2 if quick else 5 if name.startswith("v2") else 15 for name in PATHS}
    # This VM's pace swings by 10–15% between runs of a path: each path is timed `ROUNDS`
    # times, the rounds interleaved (every path once, then again), and its best round kept
    rates: dict[str, float] = {}
    for _ in range(1 if quick else ROUNDS):
        for name, n in updates.items():
            rates[name] = max(rates.get(name, 0.0), path_rate(name, n))
    for name, rate in rates.items():
        print(f"reward recipe {name:>10}: {rate:,.0f} samples/s (one thread, best round)")
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    flops = max(matmul_flops(torch.device("cpu")) for _ in range(3))  # the roofline: the best
    torch.set_num_threads(threads)
    per_sample = {name: flops_per_sample(path_app(name)) for name in FP32}
    floors = {name: flops / per_sample[name] for name in FP32}
    pair = side_by_side("fast", updates["fast"])
    print(f"matmul {flops / 1e9:.1f} GFLOP/s on one thread; floors {floors}; side by side {pair}")
    return {
        "samples_per_second": rates,
        "speedup": {name: rate / rates["full"] for name, rate in rates.items()},
        "matmul_flops_one_thread": flops,
        "flops_per_sample": per_sample,
        "floor_samples_per_second": floors["fast"],  # the fast path's own FLOPs
        "floors": floors,
        "floor_fraction": {name: rates[name] / floors[name] for name in FP32},
        "side_by_side_fast_samples_per_second": pair,
        "updates_timed": updates,
        "paths": {name: list(overrides) for name, (_, overrides) in PATHS.items()},
    }


def measured(quick: bool = False) -> dict[str, Any]:
    date = datetime.now(timezone.utc).isoformat(timespec="seconds")
    return {
        "date": date,
        "git": git_revision(),
        "device": cpu_name(),
        "torch": torch.__version__,
        "quick": quick,
    }  # noqa: E501


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--out", default="results")
    parser.add_argument("--quick", action="store_true")
    args = parser.parse_args()
    section = {**reward_recipe_section(args.quick), "measured": measured(args.quick)}
    path = Path(args.out) / "bench.json"
    record = json.loads(path.read_text()) if path.is_file() else {}
    write_json(path, {**record, "reward_recipe": section})
    if record:  # re-render the page with the section
        (Path(args.out) / "bench.md").write_text(markdown({**record, "reward_recipe": section}))


if __name__ == "__main__":
    main()
