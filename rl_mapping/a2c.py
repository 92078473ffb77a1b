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
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch.distributions import Categorical
from tqdm import tqdm

from rl_mapping import checkpoint
from rl_mapping.acting import act, agent_policy
from rl_mapping.config import TrainApp, check_memory, resolve_device
from rl_mapping.env import MappingEnv, observation_channels
from rl_mapping.nets import ActorCritic, Ensemble, build
from rl_mapping.runinfo import git_revision, say, write_json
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
    dist = Categorical(logits=logits, validate_args=False)  # NaN logits: a NaN loss, caught
    advantage = returns - values.detach()
    policy = -(dist.log_prob(actions) * advantage).mean()
    value = (returns - values).pow(2).mean()
    entropy = dist.entropy().mean()
    total = policy + value_coef * value - entropy_coef * entropy
    stats = {"policy": policy, "value": value, "entropy": entropy, "total": total}
    return total, {key: value.detach() for key, value in stats.items()}


def learning_rate(cfg, episodes_done: int) -> float:
    """lr · decay^⌊episodes / every⌋ (paper: 1e-4, halved every 5k episodes). A pure function of
    the episode count, so the schedule needs no state of its own in a checkpoint."""
    return cfg.lr * cfg.lr_decay ** (episodes_done // cfg.lr_decay_every)


def adam(parameters, lr: float) -> torch.optim.Adam:
    """Adam as one fused kernel per step: the same update up to float rounding, and ~10× faster
    on CPU than the default for-loop implementation for the MLP's 1.2M weights (1.7 against
    17.8 ms a step). A resumed checkpoint keeps the implementation it was trained with
    (`load_state_dict` restores the group's `fused` flag)."""
    return torch.optim.Adam(parameters, lr=lr, fused=True)


def make_net(app: TrainApp, device: str | torch.device) -> ActorCritic:
    """The actor-critic, initialised from `app.seed` without touching the global RNG."""
    with torch.random.fork_rng(devices=[]):
        torch.manual_seed(app.seed)
        net = build(app.arch, app.env.window, app.env.num_actions, observation_channels(app.env))
    return net.to(device)


class Stopped(KeyboardInterrupt):
    """Training stopped by a signal after saving; `signum` gives the exit status 128 + signum
    (130 for SIGINT, 143 for SIGTERM)."""

    def __init__(self, message: str, signum: int):
        super().__init__(message)
        self.signum = signum


class StopRequested:
    """SIGINT/SIGTERM set a flag; the loop saves a checkpoint after the current update (the
    env state included, so it resumes exactly even mid-episode) and stops: within one update,
    well inside a cluster's grace period."""

    def __init__(self):
        self.requested = False
        self.signum = signal.SIGINT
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
        self.requested, self.signum = True, signum
        say(f"\n{signal.Signals(signum).name}: saving a checkpoint after this update ...")

    def __exit__(self, *exc):
        for sig, handler in self._previous.items():
            signal.signal(sig, handler)


@dataclass
class Learner:
    """One learner of a batch: its run, net and optimizer, its rows of the shared env, and
    the record of what it did (training returns, held-out evaluations)."""

    app: TrainApp
    run_dir: Path
    net: ActorCritic
    optimizer: torch.optim.Optimizer
    forward: Callable[[torch.Tensor], tuple[torch.Tensor, torch.Tensor]]
    rows: slice
    logger: Any = None
    history: list[float] = field(default_factory=list)
    evals: list[dict[str, float]] = field(default_factory=list)
    mid_episode: dict | None = None  # env rows and returns of a checkpoint taken mid-episode


@dataclass
class Progress:
    """Counters shared by the learners of a batch (they run in lock-step)."""

    episodes: int = 0  # per learner
    updates: int = 0
    samples: int = 0  # per learner
    eval_seconds: float = 0.0
    start: float = 0.0  # perf_counter when this process began training
    earlier_seconds: float = 0.0  # training seconds of the processes this run resumed from

    def process_seconds(self) -> float:
        """Training wall-clock of this process so far, held-out evaluations excluded."""
        return time.perf_counter() - self.start - self.eval_seconds

    def train_seconds(self) -> float:
        """Training wall-clock of the run so far, over every process that trained it."""
        return self.earlier_seconds + self.process_seconds()


@dataclass
class Rollout:
    """Preallocated storage of one rollout of every row: obs `[n+1, R, C, W, W]`, actions,
    rewards, dones `[n, R]`."""

    obs: torch.Tensor
    actions: torch.Tensor
    rewards: torch.Tensor
    dones: torch.Tensor

    @classmethod
    def empty(cls, n: int, env: MappingEnv, rows: int | None = None) -> Rollout:
        """Storage for `rows` rows like `env`'s (default: all of its rows)."""
        W, R, device = env.cfg.window, rows or env.rows, env.device
        return cls(
            torch.empty(n + 1, R, env.channels, W, W, device=device),
            torch.empty(n, R, dtype=torch.long, device=device),
            torch.empty(n, R, device=device),
            torch.empty(n, R, dtype=torch.bool, device=device),
        )


def make_learner(app: TrainApp, run_dir: Path, rows: slice, device, logger=None) -> Learner:
    net = make_net(app, device)
    model = torch.compile(net) if app.train.compile else net  # shares net's parameters
    bf16 = app.train.autocast == "bf16"

    def forward(obs: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """The net under the chosen precision; logits and values back in float32."""
        with torch.autocast(device.type, torch.bfloat16, enabled=bf16):
            logits, values = model(obs)
        return logits.float(), values.float()

    optimizer = adam(net.parameters(), app.train.lr)
    return Learner(app, run_dir, net, optimizer, forward, rows, logger)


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
    check_same_config(state["config"], asdict(app), path)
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


def start_batch(env: MappingEnv, learners: list[Learner], progress: Progress, out) -> None:
    """Reset every learner's envs to its next training episodes; write the first observation."""
    envs = env.num_envs // len(learners)
    seeds = [learner.app.seed for learner in learners for _ in range(envs)]
    episodes = [train_episode(progress.episodes + i) for _ in learners for i in range(envs)]
    env.reset(seeds, episodes)
    env.observe(out=out)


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


def collect_rollout(
    env: MappingEnv,
    learners: list[Learner],
    rollout: Rollout,
    episode_return: torch.Tensor,
    progress: Progress,
    images: Every | None = None,
) -> None:
    """n_steps of every env, each learner acting on its rows by sampling from π. At the
    end of an episode (every env ends together: lock-step) the returns are recorded and the
    next batch starts."""
    cfg = learners[0].app.train
    obs = rollout.obs
    with torch.no_grad():
        for t in range(cfg.n_steps):
            noise = env.action_noise()
            for learner in learners:
                rows = learner.rows
                rollout.actions[t, rows] = act(learner.forward, obs[t, rows], noise[rows])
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
            start_batch(env, learners, progress, obs[t + 1])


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


def clipped_step(
    learner: Learner, loss: torch.Tensor, run_dir, progress: Progress, only=None
) -> torch.Tensor:
    """Backward, clip the gradient norm to `train.max_grad_norm`, one Adam step; a non-finite
    loss or gradient raises NonFiniteError before any weight moves. `only`: the parameters
    allowed to move (the others' gradients are dropped). → the gradient norm."""
    learner.optimizer.zero_grad(set_to_none=True)
    loss.backward()
    if only is not None:
        keep = {id(p) for p in only}
        for p in learner.net.parameters():
            if id(p) not in keep:
                p.grad = None
    parameters = [p for p in learner.net.parameters() if p.grad is not None]
    try:
        grad_norm = torch.nn.utils.clip_grad_norm_(
            parameters, learner.app.train.max_grad_norm, error_if_nonfinite=True
        )
    except RuntimeError:
        grad_norm = torch.tensor(math.nan)
    if not (torch.isfinite(loss) and torch.isfinite(grad_norm)):
        raise NonFiniteError(
            f"non-finite loss ({float(loss.detach()):.4g}) or gradient norm "
            f"({float(grad_norm):.4g}) at update {progress.updates}, episode "
            f"{progress.episodes}: the update was skipped and the last good checkpoint in "
            f"{Path(run_dir) / checkpoint.CHECKPOINT_DIR} is kept"
        )
    learner.optimizer.step()
    return grad_norm


def held_out(learner: Learner, progress: Progress, seconds: float) -> None:
    """`train.eval_maps` held-out maps, sampling from π, for the eval/return curve; recorded
    with the episode count and `seconds` of training so far (for time-to-score)."""
    from rl_mapping.evaluation import evaluate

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
    bit for bit S lone runs, in one env step per step instead of S. Returns each learner's
    (net, summary).
    `update_fn`: the learner's update (default `update`, A2C's; `rl_mapping.ppo.update`).
    """
    update_fn = update_fn or update
    env, learners, progress = make_batch(apps, run_dirs, loggers)
    cfg = apps[0].train
    rollout = Rollout.empty(cfg.n_steps, env)
    start_batch(env, learners, progress, rollout.obs[0])
    episode_return = continue_mid_episode(env, learners, rollout)
    checkpoints = Every(cfg.checkpoint_every, progress.episodes)
    images = Every(cfg.image_every, progress.episodes)
    evaluations = Every(cfg.eval_every, progress.episodes) if cfg.eval_every else None
    bar = tqdm(
        total=cfg.episodes,
        initial=progress.episodes,
        unit="ep",
        desc=f"{apps[0].arch.name} ×{len(apps)}",  # two batches side by side tell apart
        disable=not cfg.progress,
    )
    progress.start = clock = time.perf_counter()
    first_update = progress.updates

    with StopRequested() as stop:
        while progress.episodes < cfg.episodes and progress.updates != max_updates:
            lr = learning_rate(cfg, progress.episodes)
            for learner in learners:
                for group in learner.optimizer.param_groups:
                    group["lr"] = lr
            before = progress.episodes
            collect_rollout(env, learners, rollout, episode_return, progress, images)
            bar.update(progress.episodes - before)
            stats = [update_fn(learner, rollout, learner.run_dir, progress) for learner in learners]
            progress.updates += 1
            progress.samples += cfg.n_steps * (env.rows // len(learners))
            rollout.obs[0].copy_(rollout.obs[cfg.n_steps])
            log_update(learners, stats, progress, lr, clock, bar)
            if progress.updates == first_update + ETA_UPDATES:
                say_estimate(cfg, env.episode_length, progress, time.perf_counter() - clock)
            if env.t == 0:  # an episode boundary
                at_boundary(learners, progress, evaluations, checkpoints)
            if stop.requested:
                bar.close()
                stop_after_update(env, learners, progress, episode_return, stop.signum)
    bar.close()
    return finish(learners, progress)


ETA_UPDATES = 20  # updates timed for the one-line estimate of the whole run


def say_estimate(cfg, episode_length: int, progress: Progress, seconds: float) -> None:
    """One line, early in a run: how long the rest of `train.episodes` will take at the pace
    of the last ETA_UPDATES updates (the progress bar's ETA needs whole episodes)."""
    per_update = seconds / ETA_UPDATES
    left = (cfg.episodes - progress.episodes) / cfg.num_envs * episode_length / cfg.n_steps
    hours = left * per_update / 3600
    say(
        f"estimate: {hours:.1f} h for the remaining {cfg.episodes - progress.episodes:,} "
        f"episodes ({left:,.0f} updates at {per_update * 1000:.0f} ms, timed on the first "
        f"{ETA_UPDATES}); train.episodes sets the budget"
    )


def make_batch(apps: list[TrainApp], run_dirs: Sequence[str | Path], loggers: list | None):
    """The shared env and one Learner per app (resumed if asked), after checking that they
    may be batched and that their buffers fit in memory. → (env, learners, progress)."""
    check_batchable(apps)
    cfg, S, first = apps[0].train, len(apps), apps[0]
    W, rows = first.env.window, S * cfg.num_envs * first.env.num_agents
    inputs = observation_channels(first.env) * W * W
    check_memory(
        4.0 * (cfg.n_steps + 1) * rows * inputs,
        "train.num_envs / train.n_steps / env.size",
        f"the rollout storage ({cfg.n_steps + 1} × {rows} observations of {W}×{W})",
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


def init_weights(app: TrainApp, device) -> tuple[dict, Path]:
    """The weights of `algo.init` and their file; the arch and env must be the ones they
    were trained on (checked by `runs.preflight` before a run writes anything)."""
    from rl_mapping.evaluation import load_agent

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
                    "samples_per_second": progress.samples / own if own > 0 else math.nan,
                    "last100_mean": float(np.mean(history[-100:])) if history else math.nan,
                    "last100_std": float(np.std(history[-100:])) if history else math.nan,
                    "notebook_window_mean": notebook_window_mean(history),
                    "evals": learner.evals,
                },
            )
        )
    return summaries


# The authors' analysis notebook reports the training episodes 12,400–12,500 (docs/SPEC.md):
# with the released runs' 20k episodes (train=released), that window, not the last 100.
NOTEBOOK_WINDOW = (12_400, 12_500)


def notebook_window_mean(history: list[float]) -> float | None:
    """Mean training return over NOTEBOOK_WINDOW (episodes 12,400 … 12,499), or None when
    the run is shorter."""
    start, stop = NOTEBOOK_WINDOW
    return float(np.mean(history[start:stop])) if len(history) >= stop else None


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
    raise Stopped(
        f"stopped at episode {progress.episodes}, update {progress.updates}; resume with "
        f"train.resume={learners[0].run_dir} (or train.resume=true with the same hydra.run.dir)",
        signum,
    )


def train(
    app: TrainApp, run_dir: str | Path, logger=None, max_updates: int | None = None
) -> tuple[ActorCritic, dict[str, Any]]:
    """Train one actor-critic with A2C; checkpoints in `run_dir/checkpoints`. Returns the net
    and a summary (counts, timings, training returns, held-out evaluations). `logger`
    (rl_mapping.tb.Logger or None) receives scalars, text and images; `max_updates` stops
    early (benchmarks). A batch of one (`train_many`)."""
    return train_many([app], [run_dir], [logger], max_updates)[0]


class Every:
    """Due once each time a counter passes a multiple of `every` (drqv2's `Every`)."""

    def __init__(self, every: int, start: int = 0):
        self.every, self.next = every, (start // every + 1) * every

    def due(self, count: int) -> bool:
        if count < self.next:
            return False
        self.next = (count // self.every + 1) * self.every
        return True


def log_update(learners, stats, progress: Progress, lr: float, clock: float, bar) -> None:
    """TensorBoard scalars and the progress bar, every 10 updates."""
    if progress.updates % 10:
        return
    elapsed = time.perf_counter() - clock - progress.eval_seconds
    sps = progress.samples / elapsed if elapsed > 0 else 0.0
    step = progress.samples  # env steps of each learner (samples, one per drone row)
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


# Train keys a resumed run may change: how long it runs and what it records, never what
# an update computes (a resumed run with another lr or γ would misreport its own history).
RESUMABLE_CHANGES = {
    "episodes",
    "resume",
    "progress",
    "checkpoint_every",
    "keep_checkpoints",
    "image_every",
    "eval_episodes",
    "eval_every",
    "eval_maps",
    "eval_seed",
}


def check_same_config(saved: dict, current: dict, path) -> None:
    """Refuse to resume a run whose env, arch, learner, seed or update settings differ (only
    RESUMABLE_CHANGES may). The saved config is completed with today's defaults (keys added
    since it was written)."""
    from rl_mapping.config import ConfigError, validate

    try:
        saved = asdict(validate(saved, TrainApp))
    except ConfigError as err:
        raise checkpoint.CheckpointError(f"checkpoint {path} holds a bad config: {err}") from None
    for group in ("env", "arch", "algo", "train"):
        for key, value in current[group].items():
            if group == "train" and key in RESUMABLE_CHANGES:
                continue
            old = saved.get(group, {}).get(key)
            if old != value:
                raise checkpoint.CheckpointError(
                    f"checkpoint {path} has {group}.{key}={old!r} but this run has {value!r}: "
                    "a resumed run must compute its updates as before (start a new run)"
                )
    if saved.get("seed") != current["seed"]:
        raise checkpoint.CheckpointError(
            f"checkpoint {path} has seed={saved.get('seed')!r} but this run has {current['seed']!r}"
        )
