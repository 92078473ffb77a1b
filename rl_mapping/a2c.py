"""A2C (paper Section 3.3 and Training Details), on lock-step batched envs.

Reads top to bottom: `nstep_returns` → `a2c_loss` → `train`, whose loop is
rollout (n_steps of num_envs envs) → returns → loss → clipped Adam step → learning-rate
schedule → logging and checkpoints at episode boundaries.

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

import math
import signal
import time
from collections import deque
from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch.distributions import Categorical
from tqdm import tqdm

from rl_mapping import checkpoint
from rl_mapping.baselines import sample
from rl_mapping.config import TrainApp, resolve_device
from rl_mapping.env import MappingEnv, observation_channels
from rl_mapping.nets import ActorCritic, build
from rl_mapping.runinfo import git_revision, write_json
from rl_mapping.seeding import train_episode


class NonFiniteError(RuntimeError):
    """A loss or gradient that is NaN or inf: training stops rather than go on silently."""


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
    dist = Categorical(logits=logits)
    advantage = returns - values.detach()
    policy = -(dist.log_prob(actions) * advantage).mean()
    value = (returns - values).pow(2).mean()
    entropy = dist.entropy().mean()
    total = policy + value_coef * value - entropy_coef * entropy
    stats = {"policy": policy, "value": value, "entropy": entropy, "total": total}
    return total, {key: value.detach() for key, value in stats.items()}


def act(net, obs: torch.Tensor, uniform: torch.Tensor, greedy: bool = False):
    """Actions `[B]` from π(·|obs): argmax, or a draw by inverse CDF at `uniform` `[B]`.
    `net`: the ActorCritic, or any callable obs → (logits, value)."""
    logits, _ = net(obs)
    if greedy:
        return logits.argmax(1)
    return sample(torch.softmax(logits, dim=1), uniform)


def agent_policy(net: ActorCritic, greedy: bool = False):
    """A trained net as a policy for the evaluation harness: `(env) -> actions [B]`."""

    def policy(env: MappingEnv) -> torch.Tensor:
        return act(net, env.observe(), env.action_noise(), greedy)

    return policy


def learning_rate(cfg, episodes_done: int) -> float:
    """lr · decay^⌊episodes / every⌋ (paper: 1e-4, halved every 5k episodes). A pure function of
    the episode count, so the schedule needs no state of its own in a checkpoint."""
    return cfg.lr * cfg.lr_decay ** (episodes_done // cfg.lr_decay_every)


def make_net(app: TrainApp, device: str | torch.device) -> ActorCritic:
    """The actor-critic, initialised from `app.seed` without touching the global RNG."""
    with torch.random.fork_rng(devices=[]):
        torch.manual_seed(app.seed)
        net = build(app.arch, app.env.window, app.env.num_actions, observation_channels(app.env))
    return net.to(device)


class StopRequested:
    """SIGINT/SIGTERM set a flag; the loop saves a checkpoint at the next episode boundary."""

    def __init__(self):
        self.requested = False
        self._previous = {}

    def __enter__(self):
        for sig in (signal.SIGINT, signal.SIGTERM):
            try:
                self._previous[sig] = signal.signal(sig, self._handle)
            except ValueError:  # not the main thread: leave signals alone
                pass
        return self

    def _handle(self, signum, frame):
        if self.requested:  # a second signal: stop now
            raise KeyboardInterrupt
        self.requested = True
        print(f"\n{signal.Signals(signum).name}: saving a checkpoint at the episode's end ...")

    def __exit__(self, *exc):
        for sig, handler in self._previous.items():
            signal.signal(sig, handler)


def train(
    app: TrainApp, run_dir: str | Path, logger=None, max_updates: int | None = None
) -> dict[str, Any]:
    """Train an actor-critic with A2C; checkpoints in `run_dir/checkpoints`. Returns a summary.

    `logger` (rl_mapping.tb.Logger or None) receives scalars, text and images;
    `max_updates` stops early (benchmarks).
    """
    cfg, run_dir = app.train, Path(run_dir)
    device = torch.device(resolve_device(app.device))
    env = MappingEnv(app.env, cfg.num_envs, device)
    net = make_net(app, device)
    optimizer = torch.optim.Adam(net.parameters(), lr=cfg.lr)
    model = torch.compile(net) if cfg.compile else net  # shares net's parameters

    def forward(obs: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """The net under the chosen precision; logits and values back in float32."""
        with torch.autocast(device.type, torch.bfloat16, enabled=cfg.autocast == "bf16"):
            logits, values = model(obs)
        return logits.float(), values.float()

    config = asdict(app)

    # -- resume: continue at the last good checkpoint (an episode boundary)
    episodes_done, updates, history = 0, 0, []
    if cfg.resume:
        source = run_dir if cfg.resume is True else Path(cfg.resume)
        path, state = checkpoint.load_latest(source, device)
        if state is not None:
            check_same_config(state["config"], config, path)
            net.load_state_dict(state["model"])
            optimizer.load_state_dict(state["optimizer"])
            torch.set_rng_state(state["rng"]["torch"])
            episodes_done, updates = state["episode"], state["update"]
            history = list(state["history"])
            print(f"resumed from {path} at episode {episodes_done}")
        else:
            print(f"train.resume: no checkpoint in {source}; starting afresh")

    def save(path: Path) -> None:
        checkpoint.save(
            path,
            {
                "config": config,
                "git": git_revision(),
                "model": net.state_dict(),
                "optimizer": optimizer.state_dict(),
                "scheduler": {"lr": learning_rate(cfg, episodes_done)},  # derived, for reading
                "rng": {"torch": torch.get_rng_state()},
                "episode": episodes_done,
                "update": updates,
                "history": history,
            },
        )

    B, n, W = cfg.num_envs, cfg.n_steps, app.env.window
    rows = env.rows  # one per drone: B·D
    obs = torch.empty(n + 1, rows, env.channels, W, W, device=device)
    actions = torch.empty(n, rows, dtype=torch.long, device=device)
    rewards = torch.empty(n, rows, device=device)
    dones = torch.empty(n, rows, dtype=torch.bool, device=device)

    def start_batch(out: torch.Tensor) -> None:
        """Reset every env to the next training episodes; write the first observation."""
        env.reset(app.seed, [train_episode(episodes_done + i) for i in range(B)])
        env.observe(out=out)

    start_batch(obs[0])
    episode_return = torch.zeros(rows, device=device)
    recent = deque(history[-100:], maxlen=100)
    next_checkpoint = (episodes_done // cfg.checkpoint_every + 1) * cfg.checkpoint_every
    next_image = (episodes_done // cfg.image_every + 1) * cfg.image_every
    bar = tqdm(total=cfg.episodes, initial=episodes_done, unit="ep", disable=not cfg.progress)
    samples, clock = 0, time.perf_counter()

    with StopRequested() as stop:
        while episodes_done < cfg.episodes and updates != max_updates:
            # -- rollout: n_steps of every env, acting by sampling from π
            lr = learning_rate(cfg, episodes_done)
            for group in optimizer.param_groups:
                group["lr"] = lr
            with torch.no_grad():
                for t in range(n):
                    actions[t] = act(forward, obs[t], env.action_noise())
                    rewards[t], dones[t] = env.step(actions[t])
                    episode_return += rewards[t]
                    if env.t < env.episode_length:
                        env.observe(out=obs[t + 1])
                        continue
                    # every env ends together (lock-step): log, then start the next batch
                    if cfg.bootstrap_at_time_limit:  # treat the limit as a truncation
                        rewards[t] += cfg.gamma * forward(env.observe())[1]
                    finished = env.episode_of_row(episode_return)[:, 0].tolist()
                    history.extend(finished)
                    recent.extend(finished)
                    episodes_done += B
                    bar.update(B)
                    if logger:
                        logger.scalar(
                            "charts/episode_return", float(np.mean(finished)), episodes_done
                        )
                        if episodes_done >= next_image:
                            logger.map_image(env, episodes_done)
                            next_image += cfg.image_every
                    episode_return.zero_()
                    start_batch(obs[t + 1])
                bootstrap = forward(obs[n])[1]

            # -- returns, loss, clipped step
            returns = nstep_returns(rewards, dones, bootstrap, cfg.gamma)
            logits, values = forward(obs[:n].flatten(0, 1))
            loss, stats = a2c_loss(
                logits,
                values,
                actions.flatten(),
                returns.flatten(),
                cfg.value_coef,
                cfg.entropy_coef,
            )
            optimizer.zero_grad(set_to_none=True)
            loss.backward()
            try:
                grad_norm = torch.nn.utils.clip_grad_norm_(
                    net.parameters(), cfg.max_grad_norm, error_if_nonfinite=True
                )
            except RuntimeError:
                grad_norm = torch.tensor(math.nan)
            if not (torch.isfinite(loss) and torch.isfinite(grad_norm)):
                raise NonFiniteError(
                    f"non-finite loss ({float(loss.detach()):.4g}) or gradient norm "
                    f"({float(grad_norm):.4g}) at update {updates}, episode {episodes_done}: "
                    f"the update was skipped and the last good checkpoint in "
                    f"{run_dir / checkpoint.CHECKPOINT_DIR} is kept"
                )
            optimizer.step()
            updates += 1
            samples += n * rows
            obs[0].copy_(obs[n])

            if logger and updates % 10 == 0:
                elapsed = time.perf_counter() - clock
                logger.scalar("charts/sps", samples / elapsed, episodes_done)
                logger.scalar("charts/lr", lr, episodes_done)
                logger.scalar("charts/grad_norm", float(grad_norm), episodes_done)
                for key, value in stats.items():
                    logger.scalar(f"losses/{key}", float(value), episodes_done)
            if recent and updates % 10 == 0:
                elapsed = time.perf_counter() - clock
                bar.set_postfix(ret=f"{np.mean(recent):.1f}", sps=f"{samples / elapsed:.0f}")

            # -- checkpoints, only at episode boundaries (the env state is then a function of
            #    the episode count, so resuming there is exact)
            if env.t == 0:
                if episodes_done >= next_checkpoint and episodes_done < cfg.episodes:
                    save(checkpoint.episode_path(run_dir, episodes_done))
                    write_json(run_dir / "train_returns.json", {"returns": history})
                    next_checkpoint += cfg.checkpoint_every
                if stop.requested:
                    save(checkpoint.episode_path(run_dir, episodes_done))
                    bar.close()
                    raise KeyboardInterrupt(
                        f"stopped at episode {episodes_done}; resume with train.resume=true"
                    )
    bar.close()
    seconds = time.perf_counter() - clock
    save(run_dir / checkpoint.CHECKPOINT_DIR / checkpoint.FINAL)
    write_json(run_dir / "train_returns.json", {"returns": history})
    return {
        "episodes_trained": episodes_done,
        "updates": updates,
        "train_seconds": seconds,
        "samples_per_second": samples / seconds if seconds > 0 else float("nan"),
        "last100_mean": float(np.mean(history[-100:])) if history else float("nan"),
        "last100_std": float(np.std(history[-100:])) if history else float("nan"),
        "net": net,
    }


def check_same_config(saved: dict, current: dict, path) -> None:
    """Refuse to resume a run whose env, arch or seed differ (train lengths may change).
    The saved config is completed with today's defaults (keys added since it was written)."""
    from rl_mapping.config import validate

    saved = asdict(validate(saved, TrainApp))
    for group in ("env", "arch"):
        for key, value in current[group].items():
            old = saved.get(group, {}).get(key)
            if old != value:
                raise checkpoint.CheckpointError(
                    f"checkpoint {path} has {group}.{key}={old!r} but this run has {value!r}"
                )
    if saved.get("seed") != current["seed"]:
        raise checkpoint.CheckpointError(
            f"checkpoint {path} has seed={saved.get('seed')!r} but this run has {current['seed']!r}"
        )
