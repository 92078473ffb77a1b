"""The evaluation harness: any policy, the same held-out maps, the same metrics.

Episode i of an evaluation with seed s is held-out episode `eval_episode(i)` of seed s
(rl_mapping.env.seeding): its map, pose and noise depend on (s, i) alone, so the returns do not
depend on `batch_size`, and no training run ever draws that map.
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np
import torch
from tqdm import tqdm

from rl_mapping.config import EnvConfig
from rl_mapping.env.mapping_env import MappingEnv
from rl_mapping.env.seeding import EVAL_EPISODES, eval_episode
from rl_mapping.policies.baselines import Policy


def summarize(returns: np.ndarray) -> dict[str, Any]:
    """Mean, standard deviation (numpy's, ddof 0), standard error and normal 95% CI."""
    n = len(returns)
    mean, std = float(returns.mean()), float(returns.std())
    sem = float(returns.std(ddof=1) / math.sqrt(n)) if n > 1 else float("nan")
    return {"mean": mean, "std": std, "sem": sem, "ci95": [mean - 1.96 * sem, mean + 1.96 * sem]}


def pooled(results: list[dict[str, Any]]) -> dict[str, Any]:
    """The seeds-to-row statistics every table shares: `results` (one evaluation per training
    seed, each with its `returns` on the same maps) pooled map by map (`summarize`, the 10th
    percentile) beside the spread of the seeds' means, and their mean coverage, map accuracy
    and evaluation seconds where every result has them."""
    returns = np.concatenate([np.asarray(r["returns"]) for r in results])
    seed_means = [float(r["mean"]) for r in results]
    row = {
        **summarize(returns),
        "p10": float(np.percentile(returns, 10)),
        "maps": len(results[0]["returns"]),
        "seeds": len(results),
        "seed_means": seed_means,
        "seed_mean": float(np.mean(seed_means)),
        "seed_std": float(np.std(seed_means)),
        "seed_range": [min(seed_means), max(seed_means)],
    }
    for key in ("coverage", "map_accuracy"):
        if all(key in r for r in results):
            row[key] = float(np.mean([r[key] for r in results]))
    if all("seconds" in r for r in results):
        row["seconds"] = float(sum(r["seconds"] for r in results))
    return row


def evaluation_bytes(env_cfg: EnvConfig, batch: int) -> int:
    """The largest buffers of `batch` envs stepped together: the float32 observations
    `[B·D, C, W, W]` (every channel; the windows a multi-scale observation pools are kept
    too) and the episodes' sensor and policy noise `[B, T, D, K + 1]` (K cells read a step)."""
    from rl_mapping.env.observation import observation_channels, observation_shape
    from rl_mapping.env.sensors import SENSORS

    W, D, T = env_cfg.window, env_cfg.num_agents, env_cfg.episode_length
    K = SENSORS[env_cfg.sensor](env_cfg).offsets.shape[1]
    floats = observation_channels(env_cfg) * W * W
    if env_cfg.observation == "multiscale":
        floats += math.prod(observation_shape(env_cfg))
    return 4 * batch * D * (floats + T * (K + 1))


@torch.no_grad()
def evaluate(
    policy: Policy,
    env_cfg: EnvConfig,
    episodes: int = 1000,
    seed: int = 0,
    batch_size: int = 1000,
    device: str = "cpu",
    progress: bool = False,
    desc: str = "eval",
    start: int = 0,
) -> dict[str, Any]:
    """Run `policy` for full episodes on held-out maps start..start+episodes−1 of `seed`
    (a map's return does not depend on the others run beside it, so a range can be cut into
    pieces: `make verify` does, to show progress in maps).

    Returns a dict with per-episode `returns`, their summary (`summarize`), `entropy_curve`
    (mean belief entropy after each step, nats, with H(b_0) first), mean `coverage` (fraction
    of cells read at least once) and mean `map_accuracy` (cells whose most likely state is the
    true one) at the end, and `seconds`.
    """
    from rl_mapping.env.maps import check_maps
    from rl_mapping.hardware import check_memory

    check_maps(env_cfg)

    T = env_cfg.episode_length
    B = min(batch_size, episodes)
    working = getattr(policy, "working_bytes", None)  # a planner's own buffers
    planner = working(env_cfg, B) if working is not None else 0
    what = f"{B} envs at once (observations and noise" + (
        ", the planner's search)" if planner else ")"
    )
    check_memory(evaluation_bytes(env_cfg, B) + planner, "eval.batch_size", what)
    if not (1 <= episodes and 0 <= start and start + episodes <= len(EVAL_EPISODES)):
        raise ValueError(
            f"maps {start}..{start + episodes - 1}: the held-out range has {len(EVAL_EPISODES)}"
        )
    returns, coverage, accuracy = [], [], []
    curve = torch.zeros(T + 1, dtype=torch.float64, device=device)
    began = time.perf_counter()
    bar = tqdm(total=episodes * T, unit="step", unit_scale=True, desc=desc, disable=not progress)
    for first in range(0, episodes, batch_size):
        n = min(batch_size, episodes - first)
        env = MappingEnv(env_cfg, n, device)
        maps = range(start + first, start + first + n)
        env.reset(seed=seed, episodes=[eval_episode(i) for i in maps])
        reset = getattr(policy, "reset", None)
        if reset is not None:  # a policy with memory starts afresh with the episodes
            reset(env)
        initial = env.total_entropy().double()
        total = torch.zeros(n, dtype=torch.float64, device=device)
        curve[0] += initial.sum()
        for t in range(T):
            reward, _ = env.step(policy(env))
            total += env.episode_of_row(reward)[:, 0]  # the team's reward, on each drone's row
            curve[t + 1] += (initial - total).sum()
            bar.update(n)
        returns.append(total.cpu())
        coverage.append(env.coverage().cpu())
        accuracy.append(env.map_accuracy().cpu())
    bar.close()
    all_returns = torch.cat(returns).numpy()
    return {
        "episodes": episodes,
        "seed": seed,
        **summarize(all_returns),
        "returns": all_returns.tolist(),
        "entropy_curve": (curve / episodes).cpu().tolist(),
        "coverage": float(torch.cat(coverage).mean()),
        "map_accuracy": float(torch.cat(accuracy).mean()),
        "seconds": time.perf_counter() - began,
    }


def format_summary(name: str, result: dict[str, Any]) -> str:
    lo, hi = result["ci95"]
    return (
        f"{name}: {result['mean']:.2f} ± {result['std']:.2f} over {result['episodes']} maps "
        f"(95% CI {lo:.2f}–{hi:.2f}; coverage {result['coverage']:.3f}, "
        f"map accuracy {result['map_accuracy']:.3f}, {result['seconds']:.1f} s)"
    )
