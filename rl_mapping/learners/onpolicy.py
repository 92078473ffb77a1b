"""The on-policy loop shared by A2C and PPO: S learners that differ in their seed only, one
lock-step env of S·num_envs rows. Reads top to bottom: `train_many` → `loop` (the one loop;
staggered.py and imitation.py run it with their own collection) → `collect_rollout` (n_steps
of every env, each learner sampling on its rows) → the learner's `update_fn` (A2C's or PPO's)
→ the learning-rate schedule → at episode boundaries held-out evaluations and checkpoints
(`at_boundary`) → `finish`. Checkpoints and resuming: `resuming.py`."""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch.distributions import Categorical
from tqdm import tqdm

from rl_mapping import checkpoint
from rl_mapping.config import TrainApp
from rl_mapping.env.mapping_env import MappingEnv
from rl_mapping.env.maps import check_maps
from rl_mapping.env.observation import observation_shape
from rl_mapping.env.seeding import train_episode
from rl_mapping.hardware import check_memory, resolve_device
from rl_mapping.learners.acting import (
    act,
    agent_policy,
    prior_planner,
    prior_weights,
    remember,
    with_prior,
)
from rl_mapping.learners.learner import (
    Every,
    Learner,
    Progress,
    Rollout,
    StopRequested,
    learning_rate,
    make_learner,
    notebook_window_mean,
    rollout_bytes,
)
from rl_mapping.learners.nets import ActorCritic
from rl_mapping.learners.resuming import (
    continue_mid_episode,
    resume,
    save,
    start_from,
    stop_after_update,
)
from rl_mapping.policies.baselines import sample
from rl_mapping.runinfo import busy_note, duration, say, write_json


def start_batch(
    env: MappingEnv, learners: list[Learner], progress: Progress, out, prior=None
) -> None:
    """Reset every learner's envs to its next training episodes (and the planner prior's
    memory); write the first observation."""
    envs = env.num_envs // len(learners)
    seeds = [learner.app.seed for learner in learners for _ in range(envs)]
    episodes = [train_episode(progress.episodes + i) for _ in learners for i in range(envs)]
    env.reset(seeds, episodes)
    if prior is not None and hasattr(prior, "reset"):
        prior.reset(env)
    env.observe(out=out)


def collect_rollout(
    env: MappingEnv,
    learners: list[Learner],
    rollout: Rollout,
    episode_return: torch.Tensor,
    progress: Progress,
    images: Every | None = None,
    prior=None,
) -> None:
    """n_steps of every env, each learner acting on its rows by sampling from π (with a
    planner prior, `prior`: π ∝ exp(logits + κ · onehot(its move)), its moves and κ kept in
    `rollout.suggestions` and `rollout.prior_weights`). At the end of an episode (every env
    ends together: lock-step) the returns are recorded and the next batch starts."""
    cfg = learners[0].app.train
    obs = rollout.obs
    algo = learners[0].app.algo
    with torch.no_grad():
        for t in range(cfg.n_steps):
            noise = env.action_noise()
            if rollout.suggestions is not None:  # the planner prior's move (algo.prior), its κ
                rollout.suggestions[t] = prior(env)
                held = algo.prior_weight_lanes, algo.prior_held_on  # κ there, and where
                kappa = prior_weights(prior, algo.prior_weight, *held)
                rollout.prior_weights[t] = kappa  # type: ignore[index]
            for learner in learners:
                rows = learner.rows
                forward = learner.forward
                if rollout.suggestions is not None and rollout.prior_weights is not None:
                    suggestion, w = rollout.suggestions[t, rows], rollout.prior_weights[t, rows]

                    def forward(o, forward=learner.forward, s=suggestion, w=w):
                        logits, value = forward(o)
                        return with_prior(logits, s, w), value

                if rollout.values is None:
                    rollout.actions[t, rows] = act(forward, obs[t, rows], noise[rows])
                    continue
                logits, value = forward(obs[t, rows])  # act's draw, its V and log π
                action = sample(torch.softmax(logits, dim=1), noise[rows])
                rollout.actions[t, rows], rollout.values[t, rows] = action, value
                dist = Categorical(logits=logits, validate_args=False)
                rollout.log_probs[t, rows] = dist.log_prob(action)  # type: ignore[index]
            if prior is not None:
                remember(prior, env, rollout.actions[t])
            rollout.rewards[t], rollout.dones[t] = env.step(rollout.actions[t])
            episode_return += rollout.rewards[t]
            if env.t < env.episode_length:
                env.observe(out=obs[t + 1])
                continue
            if cfg.bootstrap_at_time_limit:  # treat the limit as a truncation
                last = env.observe()
                for learner in learners:  # V is in the learner's units: rewards × scale
                    value = learner.forward(last[learner.rows])[1] / cfg.reward_scale
                    rollout.rewards[t, learner.rows] += cfg.gamma * value
            for learner in learners:
                per_episode = episode_return[learner.rows].view(-1, env.num_agents)[:, 0]
                finished = per_episode.tolist()
                learner.history.extend(finished)
                if learner.logger:  # TensorBoard's step: env steps of this learner (SB3's)
                    step = (progress.episodes + len(finished)) * env.episode_length
                    learner.logger.scalar("charts/episode_return", float(np.mean(finished)), step)
            progress.episodes += env.num_envs // len(learners)
            first = progress.episodes == env.num_envs // len(learners)  # a short run has one
            due = images is not None and (images.due(progress.episodes) or first)
            if due and learners[0].logger:  # before the next batch starts
                step = progress.episodes * env.episode_length
                learners[0].logger.map_image(env, step, float(episode_return[0]))
            episode_return.zero_()
            start_batch(env, learners, progress, obs[t + 1], prior)


def held_out(learner: Learner, progress: Progress, seconds: float) -> None:
    """`train.eval_maps` held-out maps, sampling from π, for the eval/return curve; recorded
    with the episode count and `seconds` of training so far (for time-to-score)."""
    from rl_mapping.policies.evaluation import evaluate

    cfg = learner.app.train
    learner.net.eval()
    device = resolve_device(learner.app.device)
    result = evaluate(
        agent_policy(learner.net), learner.app.env, cfg.eval_maps, cfg.eval_seed, device=device
    )
    learner.net.train()
    learner.evals.append(
        {
            "episode": progress.episodes,
            "train_seconds": seconds,
            "return": result["mean"],
        }
    )
    if learner.logger:
        step = progress.episodes * learner.app.env.episode_length
        learner.logger.scalar("eval/return", result["mean"], step)


def train_many(
    apps: list[TrainApp],
    run_dirs: Sequence[str | Path],
    loggers: list | None = None,
    max_updates: int | None = None,
    update_fn: Callable[[Learner, Rollout, Path, Progress], dict] | None = None,
) -> list[tuple[ActorCritic, dict[str, Any]]]:
    """Train S independent A2C learners in one batch: one MappingEnv with S·num_envs rows
    (learner s owns rows s·num_envs … (s+1)·num_envs − 1, with its own seed and episodes),
    each learner its own net, optimizer and checkpoints in its run dir. The apps must differ
    in their seed only. Each learner computes exactly what it would alone (its ops see the
    same inputs, and the env's rows do not depend on the batch), so S learners together give
    bit for bit S lone runs on one thread (tested; on several, a threaded kernel may round the
    last bits another way), in one env step per step instead of S. Returns each learner's
    (net, summary).
    `update_fn`: the learner's update (`a2c.update`, `ppo.update`; required).
    """
    if update_fn is None:
        raise TypeError("train_many needs update_fn (a2c.update, ppo.update)")
    env, learners, progress = make_batch(apps, run_dirs, loggers)
    cfg = apps[0].train
    algo = apps[0].algo
    prior = prior_planner(algo) if getattr(algo, "prior", None) is not None else None
    rollout = Rollout.empty(
        cfg.n_steps,
        env,
        values=getattr(algo, "rollout_values", False),
        suggestions=prior is not None,
    )
    start_batch(env, learners, progress, rollout.obs[0], prior)
    episode_return = continue_mid_episode(env, learners, rollout)
    if prior is not None and env.t != 0:  # resumed mid-episode: the planner starts afresh
        say("note: resumed mid-episode: the planner prior's memory restarts at this step")
        prior.reset(env)
    checkpoints = Every(cfg.checkpoint_every, progress.episodes)
    images = Every(cfg.image_every, progress.episodes)
    evaluations = Every(cfg.eval_every, progress.episodes) if cfg.eval_every else None
    left = cfg.episodes - progress.episodes  # whole lock-step batches: the last one rounds up
    bar = tqdm(
        total=progress.episodes + -(-left // cfg.num_envs) * cfg.num_envs,
        initial=progress.episodes,
        unit="ep",
        desc=f"{apps[0].arch.name} ×{len(apps)}",  # two batches side by side tell apart
        disable=not cfg.progress,
    )
    progress.samples_per_update = cfg.n_steps * (env.rows // len(learners))

    def collect() -> bool:  # n_steps of every row; an episode boundary when the clock is 0
        collect_rollout(env, learners, rollout, episode_return, progress, images, prior)
        return env.t == 0

    def on_stop(signum: int) -> None:
        stop_after_update(env, learners, progress, episode_return, signum)

    return loop(
        learners,
        rollout,
        progress,
        collect,
        update_fn,
        bar,
        evaluations=evaluations,
        checkpoints=checkpoints,
        on_stop=on_stop,
        max_updates=max_updates,
    )


def loop(
    learners: list[Learner],
    rollout: Rollout | None,
    progress: Progress,
    collect: Callable[[], bool],
    update_fn: Callable[[Learner, Any, Path, Progress], dict],
    bar,
    *,
    evaluations: Every | None,
    checkpoints: Every,
    on_stop: Callable[[int], None],
    max_updates: int | None = None,
    lr_at: Callable[[int], float] | None = None,
) -> list[tuple[ActorCritic, dict[str, Any]]]:
    """The loop every on-policy learner runs, whatever fills its rollout: set the learning
    rate, `collect()` (n_steps of every env into `rollout`; True at an episode boundary),
    each learner's `update_fn`, the progress and the one-line estimate, then at a boundary the
    held-out evaluations and checkpoints (`at_boundary`). SIGINT/SIGTERM stop it after the
    update through `on_stop(signum)` (the lock-step batch saves its env state there). Runs
    until `train.episodes` episodes have ended (or `max_updates`); → `finish`'s summaries.
    DAgger's `collect` is whole episodes with their gradient steps; no `rollout`; `lr_at` its
    constant rate (episodes → lr)."""
    cfg = learners[0].app.train
    lr_at = lr_at or (lambda episodes: learning_rate(cfg, episodes))
    progress.start = clock = time.perf_counter()
    first_update = progress.updates
    said, update_start = False, clock
    with StopRequested() as stop:
        while progress.episodes < cfg.episodes and progress.updates != max_updates:
            lr = lr_at(progress.episodes)
            for learner in learners:
                for group in learner.optimizer.param_groups:
                    group["lr"] = lr
            before = progress.episodes
            boundary = collect()
            bar.update(progress.episodes - before)
            stats = [update_fn(learner, rollout, learner.run_dir, progress) for learner in learners]
            progress.updates += 1
            progress.samples += progress.samples_per_update
            if rollout is not None:
                rollout.obs[0].copy_(rollout.obs[cfg.n_steps])
            log_update(learners, stats, progress, lr, clock, bar)
            now = time.perf_counter()
            stop.update_seconds, update_start = now - update_start, now
            done = progress.updates - first_update
            if not said and (done >= ETA_UPDATES or now - clock >= ETA_SECONDS):
                say_estimate(cfg, learners[0].app.env, progress, now - clock, done)
                said = True
            if boundary:
                at_boundary(learners, progress, evaluations, checkpoints)
            if stop.requested:
                bar.close()
                on_stop(stop.signum)
    bar.close()
    return finish(learners, progress)


# The one-line estimate comes after this many updates or seconds, whichever is sooner.
ETA_UPDATES, ETA_SECONDS = 20, 10.0


def say_estimate(cfg, env_cfg, progress: Progress, seconds: float, updates: int):
    """One line, early in a run: how long the rest of `train.episodes` will take at the pace
    of its first `updates` updates (the progress bar's ETA needs whole episodes), in the
    unit a person reads, and whether the machine is busy. An update takes
    `progress.samples_per_update` env steps of each drone row: that many / (T · D) episodes."""
    per_update = seconds / max(updates, 1)
    steps = env_cfg.episode_length * env_cfg.num_agents  # an episode's samples
    left = (cfg.episodes - progress.episodes) * steps / max(progress.samples_per_update, 1)
    say(
        f"estimate: {duration(left * per_update)} for the remaining "
        f"{cfg.episodes - progress.episodes:,} episodes ({left:,.0f} updates at "
        f"{per_update * 1000:,.0f} ms, timed on the first {updates}){busy_note()}; "
        "train.episodes sets the budget"
    )


def make_batch(apps: list[TrainApp], run_dirs: Sequence[str | Path], loggers: list | None):
    """The shared env and one Learner per app (resumed if asked), after checking that they
    may be batched and that their buffers fit in memory. → (env, learners, progress)."""
    check_batchable(apps)
    check_maps(apps[0].env)
    cfg, S, first = apps[0].train, len(apps), apps[0]
    rows = S * cfg.num_envs * first.env.num_agents
    shape = observation_shape(first.env)
    inputs = math.prod(shape)
    check_memory(
        rollout_bytes(first, S),
        "train.num_envs / train.n_steps / env.size",
        f"the rollout storage ({cfg.n_steps + 1} × {rows} observations of "
        f"{'×'.join(map(str, shape))} floats)",
    )
    check_memory(
        16.0 * S * inputs * first.arch.hidden,
        "arch.hidden",
        f"{S} net(s) with Adam state (≥ {inputs} × {first.arch.hidden} weights each)",
    )
    device = torch.device(resolve_device(first.device))
    env = MappingEnv(first.env, S * cfg.num_envs, device)
    per = cfg.num_envs * env.num_agents
    loggers = loggers or [None] * S
    learners = [
        make_learner(app, Path(d), slice(s * per, (s + 1) * per), device, log)
        for s, (app, d, log) in enumerate(zip(apps, run_dirs, loggers, strict=True))
    ]
    progress = resume(learners, device) if cfg.resume else Progress()
    if first.algo.init and progress.episodes == 0:
        for learner in learners:
            start_from(learner, device)
    left = cfg.episodes - progress.episodes
    if left % cfg.num_envs:
        say(
            f"note: train.episodes={cfg.episodes} is not a multiple of train.num_envs="
            f"{cfg.num_envs}: training {cfg.episodes - left % cfg.num_envs + cfg.num_envs} "
            "episodes"
        )
    return env, learners, progress


def at_boundary(learners: list[Learner], progress: Progress, evaluations, checkpoints) -> None:
    """Held-out evaluations and checkpoints, only at episode boundaries: the env state is
    then a function of the episode count, so resuming there is exact."""
    cfg = learners[0].app.train
    if evaluations and evaluations.due(progress.episodes):
        start, seconds = time.perf_counter(), progress.train_seconds()
        for learner in learners:
            held_out(learner, progress, seconds)
        progress.eval_seconds += time.perf_counter() - start
    if checkpoints.due(progress.episodes) and progress.episodes < cfg.episodes:
        for learner in learners:
            save(learner, progress, checkpoint.episode_path(learner.run_dir, progress.episodes))
            write_json(
                learner.run_dir / "train_returns.json",
                {"returns": learner.history, "evals": learner.evals},
            )
            checkpoint.prune(learner.run_dir, cfg.keep_checkpoints)


def finish(learners: list[Learner], progress: Progress) -> list[tuple[ActorCritic, dict[str, Any]]]:
    """Final checkpoints and training returns; each learner's (net, summary). `train_seconds`
    counts every process that trained the run (a resumed one too); `samples_per_second`
    is this process's."""
    cfg, summaries = learners[0].app.train, []
    seconds, own = progress.train_seconds(), progress.process_seconds()
    for learner in learners:
        save(learner, progress, learner.run_dir / checkpoint.CHECKPOINT_DIR / checkpoint.FINAL)
        write_json(
            learner.run_dir / "train_returns.json",
            {"returns": learner.history, "evals": learner.evals},
        )
        history = learner.history
        summaries.append(
            (
                learner.net,
                {
                    "episodes_trained": progress.episodes,
                    "updates": progress.updates,
                    "num_envs": cfg.num_envs,
                    "n_steps": cfg.n_steps,
                    "learners_in_batch": len(learners),
                    "train_seconds": seconds,  # wall time of the whole batch
                    "eval_seconds_during_training": progress.eval_seconds,
                    "samples_per_second": progress.samples / own if own > 0 else math.nan,
                    "last100_mean": float(np.mean(history[-100:])) if history else math.nan,
                    "last100_std": float(np.std(history[-100:])) if history else math.nan,
                    "notebook_window_mean": notebook_window_mean(history),
                    "evals": learner.evals,
                },
            )
        )
    return summaries


def log_update(learners, stats, progress: Progress, lr: float, clock: float, bar) -> None:
    """TensorBoard scalars and the progress bar, every 10 updates."""
    if progress.updates % 10:
        return
    elapsed = time.perf_counter() - clock - progress.eval_seconds
    sps = progress.samples / elapsed if elapsed > 0 else 0.0
    step = progress.env_steps()  # of the whole run: a resumed run's curves carry on
    for learner, stat in zip(learners, stats, strict=True):
        if learner.logger:
            log = learner.logger
            log.scalar("charts/sps", sps, step)
            log.scalar("charts/lr", lr, step)
            log.scalar("charts/episodes", progress.episodes, step)
            for key, value in stat.items():
                tag = "charts/grad_norm" if key == "grad_norm" else f"losses/{key}"
                log.scalar(tag, float(value), step)
    recent = learners[0].history[-100:]
    if recent:
        bar.set_postfix(ret=f"{np.mean(recent):.1f}", sps=f"{sps:.0f}")


def check_batchable(apps: list[TrainApp]) -> None:
    """Learners trained in one batch must differ in their seed (and the weights they start
    from, `algo.init`) only."""

    def settings(app: TrainApp) -> dict:
        out = asdict(app)
        out.pop("seed")
        out["algo"].pop("init")
        return out

    first = settings(apps[0])
    for app in apps[1:]:
        other = settings(app)
        if other != first:
            keys = [k for k in first if first[k] != other.get(k)]
            raise ValueError(f"learners of one batch must differ in their seed only: {keys}")
    seeds = [app.seed for app in apps]
    if len(set(seeds)) != len(seeds):
        raise ValueError(f"learners of one batch need distinct seeds, got {seeds}")
