"""A2C (paper Section 3.3 and Training Details), on lock-step batched envs.

Reads top to bottom: `nstep_returns` → `a2c_loss` → `update` (returns → loss → one clipped
Adam step); `train` and `train_many` run it in the loop every on-policy learner shares
(`onpolicy.train_many`: rollouts of n_steps × num_envs, the learning-rate schedule, logging,
checkpoints and held-out evaluations at episode boundaries).

Budget: the paper counts episodes of a single env; here an episode is one env's episode, so
`train.episodes=10000` with `num_envs=16` runs 625 batches of 16 episodes, and one update
sees n_steps × num_envs = 320 samples (the paper's single env saw 20).

Several drones (env.num_agents = D > 1) share one policy and one critic (parameter sharing):
each drone is a row of the batch, acting on its own centred view, and the critic estimates
from that view the team's return, the shared entropy drop, which is every drone's reward.
A per-drone value of the team return keeps the learner unchanged (D·num_envs rows of the same
A2C); a single team value would need a joint input of all views.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import torch
from torch.distributions import Categorical

from rl_mapping.config import TrainApp
from rl_mapping.learners import onpolicy
from rl_mapping.learners.learner import Learner, Progress, Rollout, clipped_step
from rl_mapping.learners.nets import ActorCritic


def nstep_returns(
    rewards: torch.Tensor, dones: torch.Tensor, bootstrap: torch.Tensor, gamma: float
) -> torch.Tensor:
    """Bootstrapped n-step returns. rewards, dones `[n, B]`, bootstrap V(s_n) `[B]` → `[n, B]`.

    R_t = r_t + γ (1 − d_t) R_{t+1}, with R_n = V(s_n): each step's return sums the rewards
    up to the end of the rollout and then bootstraps, and a done at step t (the episode ended
    after r_t) cuts both the later rewards and the bootstrap: the return past an episode's end
    is 0.
    """
    returns = torch.empty_like(rewards)
    running = bootstrap
    for t in reversed(range(rewards.shape[0])):
        running = rewards[t] + gamma * (~dones[t]) * running
        returns[t] = running
    return returns


def a2c_loss(
    logits: torch.Tensor,
    values: torch.Tensor,
    actions: torch.Tensor,
    returns: torch.Tensor,
    value_coef: float,
    entropy_coef: float,
) -> tuple[torch.Tensor, dict[str, torch.Tensor]]:
    """Paper's A2C loss averaged over samples. logits `[S, A]`, values, actions, returns `[S]`.

    policy: −log π(a|s)·(R − V(s)) (advantage not differentiated), value: (R − V(s))²,
    total = policy + value_coef·value − entropy_coef·H(π(·|s)).
    """
    dist = Categorical(logits=logits, validate_args=False)  # NaN logits: a NaN loss, caught
    advantage = returns - values.detach()
    policy = -(dist.log_prob(actions) * advantage).mean()
    value = (returns - values).pow(2).mean()
    entropy = dist.entropy().mean()
    total = policy + value_coef * value - entropy_coef * entropy
    stats = {"policy": policy, "value": value, "entropy": entropy, "total": total}
    return total, {key: value.detach() for key, value in stats.items()}


def update(learner: Learner, rollout: Rollout, run_dir: Path, progress: Progress) -> dict:
    """Returns, loss and one clipped Adam step for one learner from its rows of the rollout."""
    cfg, rows = learner.app.train, learner.rows
    n = cfg.n_steps
    with torch.no_grad():
        bootstrap = learner.forward(rollout.obs[n, rows])[1]
    rewards = rollout.rewards[:, rows] * cfg.reward_scale
    returns = nstep_returns(rewards, rollout.dones[:, rows], bootstrap, cfg.gamma)
    logits, values = learner.forward(rollout.obs[:n, rows].flatten(0, 1))
    loss, stats = a2c_loss(
        logits,
        values,
        rollout.actions[:, rows].flatten(),
        returns.flatten(),
        cfg.value_coef,
        cfg.entropy_coef,
    )
    grad_norm = clipped_step(learner, loss, run_dir, progress)
    return {**stats, "grad_norm": grad_norm}


def train_many(
    apps: list[TrainApp],
    run_dirs: Sequence[str | Path],
    loggers: list | None = None,
    max_updates: int | None = None,
    update_fn=None,
) -> list[tuple[ActorCritic, dict[str, Any]]]:
    """S A2C learners in one batch (`onpolicy.train_many` with A2C's `update`; another
    learner's `update_fn`, e.g. `ppo.update`, runs the same loop). An app of another algorithm
    without its `update_fn` is refused: it would train A2C under its name."""
    if update_fn is None and apps and apps[0].algo.name != "a2c":
        raise ValueError(
            f"a2c.train_many trains A2C, but algo is {apps[0].algo.name!r}: pass its update_fn "
            "(e.g. ppo.update) or use rl_mapping.run.runs.train_run"
        )
    return onpolicy.train_many(apps, run_dirs, loggers, max_updates, update_fn or update)


def train(
    app: TrainApp, run_dir: str | Path, logger=None, max_updates: int | None = None
) -> tuple[ActorCritic, dict[str, Any]]:
    """Train one actor-critic with A2C; checkpoints in `run_dir/checkpoints`. Returns the net
    and a summary (counts, timings, training returns, held-out evaluations). `logger`
    (rl_mapping.learners.tb.Logger or None) receives scalars, text and images; `max_updates` stops
    early (benchmarks). A batch of one (`train_many`)."""
    return train_many([app], [run_dir], [logger], max_updates)[0]
