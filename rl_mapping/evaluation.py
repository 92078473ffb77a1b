"""The evaluation harness: any policy, the same held-out maps, the same metrics.

Episode i of an evaluation with seed s is held-out episode `eval_episode(i)` of seed s
(rl_mapping.seeding): its map, pose and noise depend on (s, i) alone, so the returns do not
depend on `batch_size`, and no training run ever draws that map.
"""

from __future__ import annotations

import json
import math
import time
from pathlib import Path
from typing import Any

import numpy as np
import torch
from tqdm import tqdm

from rl_mapping.baselines import Policy
from rl_mapping.config import EnvConfig
from rl_mapping.env import MappingEnv
from rl_mapping.seeding import EVAL_EPISODES, eval_episode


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
    `[B·D, C, W, W]` (every channel) and the episodes' sensor and policy noise
    `[B, T, D, K + 1]` (K cells read a step)."""
    from rl_mapping.observation import observation_channels
    from rl_mapping.sensors import SENSORS

    W, D, T = env_cfg.window, env_cfg.num_agents, env_cfg.episode_length
    K = SENSORS[env_cfg.sensor](env_cfg).offsets.shape[1]
    return 4 * batch * D * (observation_channels(env_cfg) * W * W + T * (K + 1))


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
) -> dict[str, Any]:
    """Run `policy` for full episodes on held-out maps 0..episodes−1 of `seed`.

    Returns a dict with per-episode `returns`, their summary (`summarize`), `entropy_curve`
    (mean belief entropy after each step, nats, with H(b_0) first), mean `coverage` (fraction
    of cells read at least once) and mean `map_accuracy` (cells whose most likely state is the
    true one) at the end, and `seconds`.
    """
    from rl_mapping.hardware import check_memory

    T = env_cfg.episode_length
    B = min(batch_size, episodes)
    what = f"{B} envs at once (observations and noise)"
    check_memory(evaluation_bytes(env_cfg, B), "eval.batch_size", what)
    if not 1 <= episodes <= len(EVAL_EPISODES):
        raise ValueError(f"episodes={episodes}: the held-out range has {len(EVAL_EPISODES)} maps")
    returns, coverage, accuracy = [], [], []
    curve = torch.zeros(T + 1, dtype=torch.float64, device=device)
    start = time.perf_counter()
    bar = tqdm(total=episodes * T, unit="step", unit_scale=True, desc=desc, disable=not progress)
    for first in range(0, episodes, batch_size):
        n = min(batch_size, episodes - first)
        env = MappingEnv(env_cfg, n, device)
        env.reset(seed=seed, episodes=[eval_episode(i) for i in range(first, first + n)])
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
        "seconds": time.perf_counter() - start,
    }


def format_summary(name: str, result: dict[str, Any]) -> str:
    lo, hi = result["ci95"]
    return (
        f"{name}: {result['mean']:.2f} ± {result['std']:.2f} over {result['episodes']} maps "
        f"(95% CI {lo:.2f}–{hi:.2f}; coverage {result['coverage']:.3f}, "
        f"map accuracy {result['map_accuracy']:.3f}, {result['seconds']:.1f} s)"
    )


# Keys that fix the observation and action shapes: an agent only runs where they match.
SHAPE_KEYS = (
    "size",
    "num_actions",
    "time_channel",
    "bump_channel",
    "visited_channel",
    "coord_channels",
)


ENSEMBLE_FILE = "ensemble.json"  # {"members": [checkpoint files or run dirs, relative to it]}


def write_ensemble(folder: Path, members: list[Path]) -> Path:
    """An ensemble dir: `folder/ensemble.json` naming `members` relative to it (so the folder
    and its members move together), what `load_agent(folder)` reads as one agent."""
    import os

    folder.mkdir(parents=True, exist_ok=True)
    paths = [os.path.relpath(Path(m).resolve(), folder.resolve()) for m in members]
    file = folder / ENSEMBLE_FILE
    file.write_text(json.dumps({"members": paths}, indent=1) + "\n")
    return file


MAX_MEMBERS = 32  # agents in one ensemble.json


def load_ensemble(file: Path, env_cfg: EnvConfig, device: str, transfer: bool = False):
    """The members named by an ensemble.json, each checked as `load_agent` checks one, as
    one `nets.Ensemble`; they must share an arch. → (ensemble, first member's config, file)."""
    from rl_mapping.checkpoint import CheckpointError
    from rl_mapping.nets import Ensemble

    try:
        members = json.loads(file.read_text())["members"]
        assert isinstance(members, list) and members and all(isinstance(m, str) for m in members)
    except (ValueError, KeyError, TypeError, AssertionError):
        raise CheckpointError(
            f'{file} is not an ensemble file: it must hold {{"members": [paths, ...]}} '
            "(checkpoint files or run dirs, relative to it)"
        ) from None
    if len(members) > MAX_MEMBERS:
        raise CheckpointError(
            f"{file} names {len(members)} members: at most {MAX_MEMBERS} (each acts on every "
            "step: an ensemble's time and memory grow with its size)"
        )
    nested = [m for m in members if (file.parent / m / ENSEMBLE_FILE).is_file()]
    if nested:
        raise CheckpointError(
            f"{file}: member {nested[0]!r} is an ensemble itself (itself or another): members "
            "must be checkpoint files or run dirs of single agents"
        )
    nets, apps = [], []
    for member in members:
        net, app, _ = load_agent(str(file.parent / member), env_cfg, device, transfer)
        nets.append(net)
        apps.append(app)
    arches = {repr(app.arch) for app in apps}
    if len(arches) > 1:
        raise CheckpointError(f"{file}: its members differ in arch: {sorted(arches)}")
    return Ensemble(nets).eval(), apps[0], file


def load_agent(
    path: str,
    env_cfg: EnvConfig,
    device: str,
    transfer: bool = False,
    key: str = "policy.path",
):
    """A trained net from a checkpoint file or run dir, checked against the env it will face;
    a dir with an ensemble.json gives its members as one `nets.Ensemble`.

    The env config must equal the one it was trained on; with `transfer`, only the keys that
    fix the shapes (SHAPE_KEYS) must. Raises CheckpointError naming every differing key and
    the overrides that match them; `key` names the setting the path came from.
    """
    from dataclasses import asdict

    from rl_mapping import checkpoint

    if (Path(path) / ENSEMBLE_FILE).is_file():
        return load_ensemble(Path(path) / ENSEMBLE_FILE, env_cfg, device, transfer)
    from rl_mapping.compose import validate
    from rl_mapping.config import TrainApp
    from rl_mapping.nets import build
    from rl_mapping.observation import observation_channels

    file = checkpoint.resolve(path)
    state = checkpoint.load(file, device)
    from rl_mapping.config import ConfigError

    try:
        app = validate(state["config"], TrainApp)
    except ConfigError as err:
        raise checkpoint.CheckpointError(f"checkpoint {file} holds a bad config: {err}") from None
    wanted = asdict(env_cfg)
    differ = {
        name: trained
        for name, trained in asdict(app.env).items()
        if wanted[name] != trained and (name in SHAPE_KEYS or not transfer)
    }
    if differ:

        def overrides(values: dict) -> str:
            return " ".join(
                f"env.{name}={str(v).lower() if isinstance(v, bool) else v}"
                for name, v in values.items()
            )

        paste = overrides(differ)
        hint = f"add {paste}"
        if key == "policy.path" and not set(differ) & set(SHAPE_KEYS):
            hint += " (or policy.transfer=true to evaluate it in this env anyway)"
        raise checkpoint.CheckpointError(
            f"{key}: checkpoint {file} was trained with {paste}, this env has "
            f"{overrides({name: wanted[name] for name in differ})}: {hint}"
        )
    channels = observation_channels(app.env)
    if channels != observation_channels(env_cfg):
        raise checkpoint.CheckpointError(
            f"checkpoint {file} reads {channels} observation channels but env (sensor "
            f"{env_cfg.sensor!r}, num_agents={env_cfg.num_agents}) gives "
            f"{observation_channels(env_cfg)}: a sensor that turns adds one, num_agents > 1 one"
        )
    net = build(app.arch, app.env.window, app.env.num_actions, channels).to(device)
    try:
        net.load_state_dict(state["model"])
    except RuntimeError as err:
        raise checkpoint.CheckpointError(f"checkpoint {file}: weights do not fit: {err}") from None
    net.eval()
    return net, app, file
