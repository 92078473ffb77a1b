"""`make bench`: one run, one table. Writes results/bench.json and results/bench.md.

Measures, in the same process and run (ratios are only meaningful within one run):
  - env steps/s, step alone and step + observe, for several batch sizes, and the slow
    per-cell reference env of tests/reference.py on one map;
  - the env's other paths (range sensor, 4 drones) at B = 1024;
  - training samples/s (rollout + update) of each architecture at the default num_envs, and
    of the MLP and CNN-MLP with the speed options train.compile and train.autocast=bf16;
  - wall time of a 1000-episode myopic evaluation.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

import torch

from rl_mapping.config import ArchConfig, EnvConfig, TrainApp, TrainConfig
from rl_mapping.env import fused
from rl_mapping.env.mapping_env import MappingEnv
from rl_mapping.learners.a2c import train, train_many
from rl_mapping.policies.evaluation import evaluate
from rl_mapping.policies.registry import make_policy
from rl_mapping.runinfo import cpu_name, git_revision, write_json
from scripts.bench_page import headline, markdown


def sync(device: torch.device) -> None:
    if device.type == "cuda":
        torch.cuda.synchronize(device)


def reset_seconds(batch: int, device: torch.device) -> float:
    """Seconds to start `batch` episodes (drawn per episode, once every 300 steps)."""
    env = MappingEnv(EnvConfig(), batch, device)
    env.reset(seed=0)
    sync(device)
    start = time.perf_counter()
    env.reset(seed=1)
    sync(device)
    return time.perf_counter() - start


def env_rate(
    batch: int,
    device: torch.device,
    observe: bool,
    steps: int,
    compiled=False,
    kernel: str | None = None,
    **env_options,
) -> float:
    """Env-steps per second (batch × steps / s; with D drones, drone-steps) over `steps` steps
    after a warm-up (which compiles, with `compiled`: the eager step's maths and the
    observation through torch.compile, a lever measured, not the default); the reset is not
    timed. `kernel`: MappingEnv's (None: the default, "auto", which fuses small batches)."""
    cfg = EnvConfig(episode_length=steps + 20, **env_options)
    env = MappingEnv(cfg, batch, device, "eager" if compiled else kernel)
    if compiled:
        env._advance = torch.compile(env._advance, dynamic=False)  # type: ignore[method-assign]
        env.observer = torch.compile(env.observer, dynamic=False)  # type: ignore[assignment]
    env.reset(seed=0)
    gen = torch.Generator().manual_seed(0)
    actions = torch.randint(4, (steps + 20, env.rows), generator=gen).to(device)
    out = torch.empty(env.rows, env.channels, cfg.window, cfg.window, device=device)
    for t in range(20):
        env.step(actions[t])
        if observe:
            env.observe(out)
    sync(device)
    start = time.perf_counter()
    for t in range(20, steps + 20):
        env.step(actions[t])
        if observe:
            env.observe(out)
    sync(device)
    return env.rows * steps / (time.perf_counter() - start)


def observe_rate(batch: int, device: torch.device, calls: int) -> float:
    """Observations per second of `observe` alone (no step between calls) at a mid-episode
    belief: separates the observation writes from the step's gathers in the roofline."""
    env = MappingEnv(EnvConfig(), batch, device)
    env.reset(seed=0)
    for action in torch.randint(4, (20, batch), generator=torch.Generator().manual_seed(0)):
        env.step(action.to(device))
    out = torch.empty(env.rows, env.channels, env.cfg.window, env.cfg.window, device=device)
    env.observe(out)
    sync(device)
    start = time.perf_counter()
    for _ in range(calls):
        env.observe(out)
    sync(device)
    return batch * calls / (time.perf_counter() - start)


def reference_rate(steps: int = 300) -> float | None:
    try:
        from tests.reference import ReferenceEnv
    except ImportError:  # run from outside the repository
        return None
    env = MappingEnv(EnvConfig(), 1)
    env.reset(seed=0)
    ref = ReferenceEnv(env.maps[0].tolist(), tuple(env.pose[0].tolist()))
    noise = env.sensor_noise[0, :, 0].tolist()
    gen = torch.Generator().manual_seed(0)
    actions = torch.randint(4, (steps,), generator=gen).tolist()
    start = time.perf_counter()
    for t in range(steps):
        ref.step(actions[t], noise[t])
    return steps / (time.perf_counter() - start)


def copy_bandwidth(device: torch.device, mib: int = 256) -> float:
    """Bytes moved per second (read + write) by a float32 tensor copy."""
    src = torch.ones(mib * 2**18, device=device)
    dst = torch.empty_like(src)
    dst.copy_(src)
    sync(device)
    start = time.perf_counter()
    for _ in range(5):
        dst.copy_(src)
    sync(device)
    return 5 * 2 * src.numel() * 4 / (time.perf_counter() - start)


def matmul_flops(device: torch.device, n: int = 2048) -> float:
    """float32 FLOP/s of an n×n matmul."""
    a = torch.randn(n, n, device=device)
    b = torch.randn(n, n, device=device)
    a @ b
    sync(device)
    start = time.perf_counter()
    for _ in range(5):
        a @ b
    sync(device)
    return 5 * 2 * n**3 / (time.perf_counter() - start)


def train_flops_per_sample(arch: str) -> float:
    """FLOPs of one training sample: 3 × the forward pass's 2·MACs (backward ≈ 2 × forward)."""
    from rl_mapping.learners.nets import build
    from scripts.bench_recipe import forward_macs

    window = EnvConfig().window
    return 3 * 2 * forward_macs(build(ArchConfig(name=arch), window, 4), (2, window, window))


def train_rate(arch: str, device: torch.device, updates: int, **options) -> float:
    """Samples/s of A2C (rollout + forward + backward + Adam step) at the paper's settings;
    `options`: TrainConfig speed options (compile, autocast). The warm-up run (compilation
    included) is not timed."""
    app = TrainApp(
        arch=ArchConfig(name=arch),
        train=TrainConfig(
            num_envs=16, eval_episodes=0, progress=False, checkpoint_every=10**9, **options
        ),
        device=str(device),
    )
    with tempfile.TemporaryDirectory() as tmp:
        train(app, Path(tmp) / "warm-up", max_updates=2)
        _, result = train(app, Path(tmp) / "run", max_updates=updates)
    return result["samples_per_second"]


def paper_update_seconds(arch: str, learners: int, device: torch.device, updates: int) -> float:
    """Seconds per update of the paper's setting (one env per learner, 20-step rollouts) with
    `learners` seeds trained in one batch (`onpolicy.train_many`): each learner one update."""
    apps = [
        TrainApp(
            arch=ArchConfig(name=arch),
            train=TrainConfig(eval_episodes=0, progress=False, checkpoint_every=10**9),
            seed=s,
            device=str(device),
        )
        for s in range(learners)
    ]
    with tempfile.TemporaryDirectory() as tmp:
        dirs = [Path(tmp) / f"l{s}" for s in range(learners)]
        train_many(apps, dirs, max_updates=2)
        dirs = [Path(tmp) / f"m{s}" for s in range(learners)]
        start = time.perf_counter()
        train_many(apps, dirs, max_updates=updates)
    return (time.perf_counter() - start) / updates


def side_by_side_update_seconds(updates: int) -> dict[str, float]:
    """`make train-paper`'s setting: the MLP's and the CNN-MLP's three seeds in two processes
    at once, one thread each (the CPU's cores shared as that target shares them).
    → seconds per update of each."""
    code = (
        "import json, sys, torch; from scripts.bench import paper_update_seconds; "
        "print(json.dumps(paper_update_seconds(sys.argv[1], 3, torch.device('cpu'), "
        f"{updates})))"
    )
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    jobs = {
        arch: subprocess.Popen(
            [sys.executable, "-c", code, arch], env=env, stdout=subprocess.PIPE, text=True
        )
        for arch in ("mlp", "cnn")
    }
    return {
        arch: float(job.communicate()[0].strip().splitlines()[-1]) for arch, job in jobs.items()
    }


def env_section(device: torch.device, gpu: bool, quick: bool) -> dict[str, Any]:
    """Env steps per second by batch size, two env variants, and the pure-Python reference."""
    batches = [1, 64, 1024, 4096] + ([16384] if gpu else [])
    steps = 30 if quick else 200
    rows = []
    for batch in batches:
        n = steps if batch > 1 else 5 * steps
        # B = 1 takes ~1 s a figure: the best of five (the reference's too) against noise
        tries = 5 if batch == 1 else 1
        rows.append(
            {
                "batch": batch,
                "step": max(env_rate(batch, device, False, n) for _ in range(tries)),
                "step_observe": max(env_rate(batch, device, True, n) for _ in range(tries)),
                "reset_seconds": reset_seconds(batch, device),
            }
        )
        if batch <= fused.FUSED_ROWS and not gpu:  # the default there is the fused kernel
            rows[-1]["step_observe_eager"] = max(
                env_rate(batch, device, True, n, kernel="eager") for _ in range(tries)
            )
        if batch <= 64:  # where op overhead, not bandwidth, bounds a step
            rows[-1]["step_observe_compiled"] = env_rate(batch, device, True, n, compiled=True)
        if batch == 1:  # the threads lever: tiny ops in one thread (a process per core)
            threads = torch.get_num_threads()
            torch.set_num_threads(1)
            rows[-1]["step_observe_one_thread"] = max(
                env_rate(batch, device, True, n) for _ in range(tries)
            )
            torch.set_num_threads(threads)
        print(
            f"env B={batch:>5}: step {rows[-1]['step']:>12,.0f}/s   "
            f"step+observe {rows[-1]['step_observe']:>12,.0f}/s"
        )
    variants: dict[str, dict[str, Any]] = {
        "range sensor": {"sensor": "range", "num_actions": 6},
        "4 drones": {"num_agents": 4},
    }
    env_variants = {}
    for name, env_options in variants.items():
        env_variants[name] = env_rate(1024, device, True, steps, **env_options)
        print(f"env B= 1024, {name}: step+observe {env_variants[name]:>12,.0f}/s")
    reference = max(reference_rate(60 if quick else 300) or 0.0 for _ in range(5)) or None
    if reference:
        print(f"reference env (1 map, Python loops): {reference:,.0f} steps/s")
    return {
        "env": rows,
        "reference_steps_per_second": reference,
        "env_variants_step_observe_1024": env_variants,
    }


def training_section(device: torch.device, gpu: bool, quick: bool) -> dict[str, Any]:
    """Training samples per second of each arch (16 lock-step envs), with the speed options,
    and the paper's setting (one env per learner) in ms per update for 1 and 3 seeds."""
    updates = {"mlp": 30, "cnn": 15, "resnet": 2 if not gpu else 30}
    if quick:
        updates = {k: 2 for k in updates}
    training = {}
    for arch, n in updates.items():
        training[arch] = train_rate(arch, device, n)
        print(f"train {arch:>6}: {training[arch]:,.0f} samples/s ({n} updates of 16×20)")
    options: dict[str, dict[str, Any]] = {
        "compile": {"compile": True},
        "bf16": {"autocast": "bf16"},
    }
    option_rates: dict[str, dict[str, float]] = {}
    for arch in ("mlp", "cnn", *(["resnet"] if gpu else [])):
        option_rates[arch] = {}
        for name, option in options.items():
            option_rates[arch][name] = train_rate(arch, device, updates[arch], **option)
            ratio = option_rates[arch][name] / training[arch]
            print(
                f"train {arch:>6} {name}: {option_rates[arch][name]:,.0f} samples/s ({ratio:.2f}×)"
            )
    paper: dict[str, dict[str, float]] = {}
    for arch in ("mlp", "cnn"):
        for learners in (1, 3):
            # the batches of 3 give the floor (bench_page.floor_line): 300 updates, as below
            timed = 10 if quick else (300 if learners == 3 else 60)
            seconds = paper_update_seconds(arch, learners, device, timed)
            paper.setdefault(arch, {})[str(learners)] = seconds
            print(f"paper setting, {arch} × {learners}: {seconds * 1e3:.1f} ms per update")
    # 300 updates (~40 s): on this VM 60 updates' pace swung by a quarter between runs whose
    # 10,000-update slices agreed within 5%
    side_by_side = {} if gpu else side_by_side_update_seconds(10 if quick else 300)
    for arch, seconds in side_by_side.items():
        print(f"paper setting side by side, {arch} × 3: {seconds * 1e3:.1f} ms per update")
    return {
        "train_samples_per_second": training,
        "train_options_samples_per_second": option_rates,
        "paper_update_seconds": paper,
        "paper_side_by_side_update_seconds": side_by_side,
    }


def roofline_section(device: torch.device, quick: bool, env: dict, training: dict) -> dict:
    """How close the env and the training come to this machine's copy and matmul rates."""
    bandwidth, flops = copy_bandwidth(device), matmul_flops(device)
    observe_alone = observe_rate(1024, device, 30 if quick else 200)
    obs_bytes = 2 * EnvConfig().window ** 2 * 4  # one float32 observation written
    at_1024 = next(r for r in env["env"] if r["batch"] == 1024)["step_observe"]
    print(f"copy bandwidth {bandwidth / 1e9:.1f} GB/s, matmul {flops / 1e9:.1f} GFLOP/s")
    rates = training["train_samples_per_second"]
    return {
        "copy_bytes_per_second": bandwidth,
        "matmul_flops": flops,
        "observe_write_fraction_at_1024": at_1024 * obs_bytes / bandwidth,
        "observe_alone_write_fraction_at_1024": observe_alone * obs_bytes / bandwidth,
        "train_flop_fraction": {
            arch: rate * train_flops_per_sample(arch) / flops for arch, rate in rates.items()
        },
    }


def evaluation_section(device: torch.device, quick: bool) -> dict[str, Any]:
    """Seconds to evaluate myopic (2 threads and 1) and each planner on the held-out maps."""
    episodes = 100 if quick else 1000
    myopic = evaluate(make_policy("myopic"), EnvConfig(), episodes, device=str(device))
    print(f"myopic evaluation, {episodes} episodes: {myopic['seconds']:.2f} s")
    planners = {}
    for name in ("frontier", "sweep", "horizon"):
        result = evaluate(make_policy(name), EnvConfig(), episodes, device=str(device))
        planners[name] = result["seconds"]
        print(f"{name} evaluation, {episodes} episodes: {planners[name]:.2f} s")
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    one_thread = evaluate(make_policy("myopic"), EnvConfig(), episodes, device=str(device))
    torch.set_num_threads(threads)
    print(f"myopic evaluation with 1 thread: {one_thread['seconds']:.2f} s")
    return {
        "myopic_eval": {
            "episodes": episodes,
            "seconds": myopic["seconds"],
            "seconds_one_thread": one_thread["seconds"],
        },
        "planner_eval_seconds": planners,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--device", default="cuda" if torch.cuda.is_available() else "cpu")
    parser.add_argument("--out", default="results")
    parser.add_argument("--quick", action="store_true", help="fewer steps (a smoke test)")
    parser.add_argument(
        "--slice",
        type=int,
        default=0,
        metavar="UPDATES",
        help="also time a slice of `make train-paper` this many updates long (its two batches "
        "side by side, as the prediction above is timed, ~40 min at 10,000 here)",
    )
    args = parser.parse_args()
    device = torch.device(args.device)
    gpu = device.type == "cuda"
    env = env_section(device, gpu, args.quick)
    training = training_section(device, gpu, args.quick)
    if args.slice and not gpu:  # the prediction's own setting, 150× longer
        training["paper_slice"] = {
            "updates": args.slice,
            "update_seconds": side_by_side_update_seconds(args.slice),
        }
        for arch, seconds in training["paper_slice"]["update_seconds"].items():
            print(f"paper slice of {args.slice} updates, {arch} × 3: {seconds * 1e3:.1f} ms")
    result = {
        "date": datetime.now(timezone.utc).isoformat(timespec="seconds"),
        "git": git_revision(),
        "device": torch.cuda.get_device_name(device) if gpu else cpu_name(),
        "cpu_threads": torch.get_num_threads(),
        "torch": torch.__version__,
        "quick": args.quick,
        **env,
        **training,
        **evaluation_section(device, args.quick),
        "roofline": roofline_section(device, args.quick, env, training),
    }
    if not gpu:  # the reward recipe's paths, one thread each (scripts/bench_recipe.py)
        from scripts.bench_recipe import measured, reward_recipe_section

        result["reward_recipe"] = {**reward_recipe_section(args.quick), "measured": measured()}
    out = Path(args.out)
    write_json(out / "bench.json", result)
    (out / "bench.md").write_text(markdown(result))
    (out / "bench_headline.md").write_text(headline(result))
    print(markdown(result))


if __name__ == "__main__":
    main()
