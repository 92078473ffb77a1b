"""Checkpoints of on-policy learners: saving one, resuming from the newest (checked against
the run's config first: `resume_state` writes nothing, so `runs.preflight` can refuse a bad
resume before anything is locked or logged), stopping mid-episode and continuing exactly, and
starting from another run's weights (`algo.init`)."""

from __future__ import annotations

from dataclasses import asdict
from pathlib import Path

import torch

from rl_mapping import checkpoint
from rl_mapping.config import TrainApp
from rl_mapping.env.mapping_env import MappingEnv
from rl_mapping.learners.learner import (
    Learner,
    NonFiniteError,
    Progress,
    Rollout,
    Stopped,
    learning_rate,
)
from rl_mapping.learners.nets import Ensemble
from rl_mapping.runinfo import git_revision, say


def resume_state(app: TrainApp, run_dir: Path, device) -> tuple[Path | None, dict | None]:
    """The checkpoint a run resumes from, checked (a run dir that is there, a full checkpoint,
    the same config), or (None, None) with `train.resume=true` and nothing to resume. Writes
    nothing: `runs.train_runs` calls it before it locks or logs into a run dir, so a refused
    resume leaves no file behind."""
    cfg = app.train
    source = run_dir if cfg.resume is True else Path(cfg.resume)
    if cfg.resume is not True and not source.is_dir():
        raise checkpoint.CheckpointError(
            f"train.resume={cfg.resume!r}: no such run directory (or not a directory)"
        )
    path, state = checkpoint.load_latest(source, device)
    if state is None:
        if cfg.resume is not True:
            raise checkpoint.CheckpointError(
                f"train.resume={cfg.resume!r}: {source} has no checkpoint to resume"
            )
        return None, None
    if "optimizer" not in state:
        raise checkpoint.CheckpointError(
            f"checkpoint {path} holds weights only (a shipped model?): it can be "
            "evaluated (policy=checkpoint) but not resumed; train a new run"
        )
    checkpoint.check_same_config(state["config"], asdict(app), path)
    return path, state


def resume(learners: list[Learner], device) -> Progress:
    """Continue every learner at its last good checkpoint (an episode boundary); they must all
    stand at the same episode. A learner without one starts afresh (all must agree)."""
    found: list[tuple[int, int, Path, float] | None] = []
    for learner in learners:
        path, state = resume_state(learner.app, learner.run_dir, device)
        if state is None or path is None:
            say(f"train.resume: no checkpoint in {learner.run_dir}; starting afresh")
            found.append(None)
            continue
        learner.net.load_state_dict(state["model"])
        learner.optimizer.load_state_dict(state["optimizer"])
        learner.history = list(state["history"])
        learner.evals = list(state.get("evals", []))
        found.append((state["episode"], state["update"], path, state.get("train_seconds", 0.0)))
        learner.mid_episode = state.get("mid_episode")
        say(
            f"resumed from {path} at episode {state['episode']}; training to "
            f"train.episodes={learner.app.train.episodes}"
        )
    points = {f[:2] if f else None for f in found}
    if len(points) > 1:
        raise checkpoint.CheckpointError(
            "the learners of this batch stand at different points (episode, update): "
            + ", ".join(f"{f[2]}: {f[:2]}" if f else "none" for f in found)
        )
    start = found[0]
    if start is None:
        return Progress()
    return Progress(episodes=start[0], updates=start[1], earlier_seconds=start[3])


def save(learner: Learner, progress: Progress, path: Path, mid_episode: dict | None = None) -> None:
    """Write the learner's checkpoint; weights that are not finite are never saved.
    `mid_episode`: the learner's env rows and episode returns, for a stop between episode
    boundaries."""
    cfg = learner.app.train
    for name, value in learner.net.state_dict().items():
        if value.is_floating_point() and not bool(value.isfinite().all()):
            raise NonFiniteError(
                f"non-finite weights in {name} at update {progress.updates}, episode "
                f"{progress.episodes}: not saved; the last good checkpoint in "
                f"{learner.run_dir / checkpoint.CHECKPOINT_DIR} is kept"
            )
    checkpoint.save(
        path,
        {
            "config": asdict(learner.app),
            "git": git_revision(),
            "model": learner.net.state_dict(),
            "optimizer": learner.optimizer.state_dict(),
            "scheduler": {"lr": learning_rate(cfg, progress.episodes)},  # derived, for reading
            "rng": {"torch": torch.get_rng_state()},
            "episode": progress.episodes,
            "update": progress.updates,
            "train_seconds": progress.train_seconds(),  # so far, every process of the run
            "history": learner.history,
            "evals": learner.evals,
            **({"mid_episode": mid_episode} if mid_episode else {}),
        },
    )


def init_weights(app: TrainApp, device) -> tuple[dict, Path]:
    """The weights of `algo.init` and their file; the arch and env must be the ones they
    were trained on (checked by `runs.preflight` before a run writes anything)."""
    from rl_mapping.learners.loading import load_agent

    assert app.algo.init is not None
    path = app.algo.init
    net, trained, file = load_agent(path, app.env, str(device), key="algo.init")
    if isinstance(net, Ensemble):
        raise checkpoint.CheckpointError(
            f"algo.init={path!r} is an ensemble: start from one of its members"
        )
    if trained.arch != app.arch:
        raise checkpoint.CheckpointError(
            f"algo.init={path!r}: {file} holds arch {trained.arch} but this run has {app.arch}"
        )
    return net.state_dict(), file


def start_from(learner: Learner, device) -> None:
    """Load the weights of `algo.init` into the learner's net."""
    weights, file = init_weights(learner.app, device)
    learner.net.load_state_dict(weights)
    say(f"algo.init: starting from {file}")


def continue_mid_episode(env: MappingEnv, learners: list[Learner], rollout: Rollout):
    """Each row's return so far `[R]`: zeros, or, resumed from a stop between episode
    boundaries, the saved env rows and returns (the first observation rewritten)."""
    parts = [learner.mid_episode for learner in learners]
    if not any(parts):
        return torch.zeros(env.rows, device=env.device)
    if not all(parts):
        raise checkpoint.CheckpointError("the learners' checkpoints stop at different steps")
    env.load_state_dicts([part["env"] for part in parts if part])
    env.observe(out=rollout.obs[0])
    return torch.cat([part["episode_return"] for part in parts if part]).to(env.device)


def stop_after_update(env, learners, progress, episode_return, signum) -> None:
    """Save every learner (mid-episode: with its env rows and returns) and raise Stopped."""
    envs = env.num_envs // len(learners)
    for s, learner in enumerate(learners):
        mid = None
        if env.t != 0:
            mid = {
                "env": env.state_dict(slice(s * envs, (s + 1) * envs)),
                "episode_return": episode_return[learner.rows].cpu(),
            }
        path = checkpoint.update_path(learner.run_dir, progress.episodes, progress.updates)
        save(learner, progress, path, mid)
    size = path.stat().st_size
    kept = f"; kept {path.name} ({size / 2**20:,.0f} MB)" if size > 100 * 2**20 else ""
    raise Stopped(
        f"stopped at episode {progress.episodes}, update {progress.updates}{kept}; resume with "
        f"python train.py <the same overrides> train.resume={learners[0].run_dir}",
        signum,
    )
