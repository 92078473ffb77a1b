"""Staggered episode starts (`train.stagger=true`; ours, an ablation of the paper's A2C).

In the lock-step batch every env is at the same step of its episode, so one rollout holds one
20-step slice of the episode, the same slice in every env. Here env i of the E envs runs
i·T/E steps ahead of env 0 (its first episode starts early, with the untrained policy acting
and nothing learned from those steps), so each rollout mixes every part of an episode. Each
env is its own one-row `MappingEnv` with its own clock; the net acts on all E at once, and
the update is A2C's (`a2c.update`) or PPO's, in the loop every on-policy learner runs
(`onpolicy.loop`: this file brings only its own collection). Env i's k-th episode is
training episode k·E + i of the run's seed; with E = 1 a run is bit for bit the lock-step one
(tested).

Not resumable (the envs' phases are not checkpointed): a run ends with its final
checkpoint and eval.json like any other. One drone per env.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import torch
from tqdm import tqdm

from rl_mapping.config import ConfigError, TrainApp
from rl_mapping.env.mapping_env import MappingEnv
from rl_mapping.env.seeding import train_episode
from rl_mapping.hardware import resolve_device
from rl_mapping.learners.a2c import update
from rl_mapping.learners.acting import act
from rl_mapping.learners.learner import (
    Every,
    Learner,
    Progress,
    Rollout,
    Stopped,
    make_learner,
)
from rl_mapping.learners.nets import ActorCritic
from rl_mapping.learners.onpolicy import loop


def offsets(num_envs: int, episode_length: int) -> list[int]:
    """Steps env i starts ahead: i·T/E, rounded down (T = 300, E = 16: 0, 18, 37, …, 281)."""
    return [i * episode_length // num_envs for i in range(num_envs)]


def check(app: TrainApp) -> None:
    if app.train.resume:
        raise ConfigError("train.stagger=true runs are not resumable: start a new run")
    if app.env.num_agents != 1:
        raise ConfigError(f"train.stagger=true needs env.num_agents=1, got {app.env.num_agents}")
    if app.algo.name not in ("a2c", "ppo"):
        raise ConfigError(f"train.stagger=true needs algo=a2c or ppo, got {app.algo.name!r}")


def start(envs: list[MappingEnv], learner: Learner, obs: torch.Tensor) -> torch.Tensor:
    """Reset env i to its first episode and run it `offsets` steps with π; write the first
    observations `[E, C, W, W]` into `obs`. → the returns so far `[E]`."""
    app = learner.app
    returns = torch.zeros(len(envs), device=envs[0].device)
    with torch.no_grad():
        for i, (env, ahead) in enumerate(
            zip(envs, offsets(len(envs), app.env.episode_length), strict=True)
        ):
            env.reset(app.seed, [train_episode(i)])
            for _ in range(ahead):
                action = act(learner.forward, env.observe(), env.action_noise())
                returns[i] += env.step(action)[0][0]
            env.observe(out=obs[i : i + 1])
    return returns


def collect(
    envs: list[MappingEnv],
    learner: Learner,
    rollout: Rollout,
    returns: torch.Tensor,
    started: list[int],
    progress: Progress,
) -> None:
    """n_steps of every env, each ending (and restarting) its episodes on its own clock.
    `started[i]`: episodes env i has begun (its next one is training episode started·E + i)."""
    cfg, app, E = learner.app.train, learner.app, len(envs)
    obs = rollout.obs
    with torch.no_grad():
        for t in range(cfg.n_steps):
            noise = torch.cat([env.action_noise() for env in envs])
            rollout.actions[t] = act(learner.forward, obs[t], noise)
            for i, env in enumerate(envs):
                reward, done = env.step(rollout.actions[t, i : i + 1])
                rollout.rewards[t, i], rollout.dones[t, i] = reward[0], done[0]
                returns[i] += reward[0]
                if env.t == env.episode_length:
                    if cfg.bootstrap_at_time_limit:
                        value = learner.forward(env.observe())[1][0] / cfg.reward_scale
                        rollout.rewards[t, i] += cfg.gamma * value
                    learner.history.append(float(returns[i]))
                    if learner.logger:  # TensorBoard's step: env steps (as a2c's)
                        step = (progress.episodes + 1) * env.episode_length
                        learner.logger.scalar("charts/episode_return", learner.history[-1], step)
                    returns[i] = 0.0
                    progress.episodes += 1
                    env.reset(app.seed, [train_episode(started[i] * E + i)])
                    started[i] += 1
                env.observe(out=obs[t + 1, i : i + 1])


def train(
    app: TrainApp,
    run_dir: str | Path,
    logger=None,
    update_fn: Callable[..., dict] | None = None,
) -> tuple[ActorCritic, dict[str, Any]]:
    """Train one learner with staggered envs until `train.episodes` episodes have ended.
    Returns (net, summary) as `a2c.train`."""
    check(app)
    update_fn = update_fn or update
    cfg, E = app.train, app.train.num_envs
    device = torch.device(resolve_device(app.device))
    envs = [MappingEnv(app.env, 1, device) for _ in range(E)]
    learner = make_learner(app, Path(run_dir), slice(0, E), device, logger)
    progress = Progress()
    rollout = Rollout.empty(cfg.n_steps, envs[0], rows=E)
    returns = start(envs, learner, rollout.obs[0])
    started = [1] * E
    evaluations = Every(cfg.eval_every) if cfg.eval_every else None
    never = Every(10**18)  # no checkpoints before the final one: not resumable
    bar = tqdm(
        total=cfg.episodes, unit="ep", desc=f"{app.arch.name} staggered", disable=not cfg.progress
    )
    progress.samples_per_update = cfg.n_steps * E

    def collect_staggered() -> bool:  # a boundary when any env ended an episode
        before = progress.episodes
        collect(envs, learner, rollout, returns, started, progress)
        return progress.episodes > before

    def on_stop(signum: int) -> None:
        raise Stopped(
            f"stopped at episode {progress.episodes}, update {progress.updates}; a staggered "
            "run is not resumable (its envs' phases are not saved): start it anew",
            signum,
        )

    ((net, summary),) = loop(
        [learner],
        rollout,
        progress,
        collect_staggered,
        update_fn,
        bar,
        evaluations=evaluations,
        checkpoints=never,
        on_stop=on_stop,
    )
    return net, summary
