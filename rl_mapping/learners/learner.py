"""The parts every on-policy learner shares: its record (`Learner`: run, net, optimizer, its
rows of the shared env, what it did), the batch's counters (`Progress`), the rollout storage
(`Rollout`), the learning-rate schedule, one clipped Adam step, and the stop on a signal.
`onpolicy.train_many` runs the loop; `a2c.py` and `ppo.py` supply their update."""

from __future__ import annotations

import math
import signal
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch

from rl_mapping import checkpoint
from rl_mapping.config import TrainApp
from rl_mapping.env.mapping_env import MappingEnv
from rl_mapping.env.observation import observation_channels, observation_shape
from rl_mapping.learners.nets import ActorCritic, build, with_planner_prior
from rl_mapping.runinfo import duration, say


class NonFiniteError(RuntimeError):
    """A loss or gradient that is NaN or inf: training stops rather than go on silently."""


def learning_rate(cfg, episodes_done: int) -> float:
    """The learning rate after `episodes_done` episodes. train.lr_schedule=step: lr ·
    decay^⌊episodes / every⌋ (paper: 1e-4, halved every 5k episodes); linear: lr · (1 −
    episodes / train.episodes), 0 at the end (CleanRL's anneal_lr, counted in episodes). A pure
    function of the episode count, so the schedule needs no state of its own in a checkpoint."""
    if cfg.lr_schedule == "linear":
        return cfg.lr * max(0.0, 1.0 - episodes_done / cfg.episodes)
    return cfg.lr * cfg.lr_decay ** (episodes_done // cfg.lr_decay_every)


def adam(parameters, lr: float, eps: float = 1e-8) -> torch.optim.Adam:
    """Adam as one fused kernel per step: the same update up to float rounding, and ~10× faster
    on CPU than the default for-loop implementation for the MLP's 1.2M weights (1.7 against
    17.8 ms a step). A resumed checkpoint keeps the implementation it was trained with
    (`load_state_dict` restores the group's `fused` flag)."""
    return torch.optim.Adam(parameters, lr=lr, eps=eps, fused=True)


def make_net(app: TrainApp, device: str | torch.device) -> ActorCritic:
    """The actor-critic, initialised from `app.seed` without touching the global RNG."""
    with torch.random.fork_rng(devices=[]):
        torch.manual_seed(app.seed)
        channels = observation_channels(app.env)
        net = build(app.arch, app.env.window, app.env.num_actions, channels, app.env.levels)
    return with_planner_prior(net.to(device), app)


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
        self.update_seconds: float | None = None  # the loop's last update, for the message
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
        took = "" if self.update_seconds is None else f" (~{duration(self.update_seconds)})"
        say(
            f"\n{signal.Signals(signum).name}: saving a checkpoint after this update{took}; "
            "press Ctrl-C again to stop at once, keeping the last checkpoint saved"
        )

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
    samples: int = 0  # per learner, taken by this process (its samples per second)
    samples_per_update: int = 0  # per learner: n_steps × its env rows
    eval_seconds: float = 0.0
    start: float = 0.0  # perf_counter when this process began training
    earlier_seconds: float = 0.0  # training seconds of the processes this run resumed from

    def env_steps(self) -> int:
        """Samples (env steps, one per drone row) of each learner over the whole run, a resumed
        one included: TensorBoard's step for the update curves, restored with `updates`."""
        return self.updates * self.samples_per_update

    def process_seconds(self) -> float:
        """Training wall-clock of this process so far, held-out evaluations excluded."""
        return time.perf_counter() - self.start - self.eval_seconds

    def train_seconds(self) -> float:
        """Training wall-clock of the run so far, over every process that trained it."""
        return self.earlier_seconds + self.process_seconds()


@dataclass
class Rollout:
    """Preallocated storage of one rollout of every row: obs `[n+1, R, *obs]` (`[C, W, W]`
    windows, or `[F]` with env.observation=multiscale), actions, rewards, dones `[n, R]`."""

    obs: torch.Tensor
    actions: torch.Tensor
    rewards: torch.Tensor
    dones: torch.Tensor
    values: torch.Tensor | None = None  # `[n, R]` V(s_t) and log π(a_t|s_t) of the acting
    log_probs: torch.Tensor | None = None  # forwards (algo.rollout_values), else None
    suggestions: torch.Tensor | None = None  # `[n, R]` the planner prior's moves (algo.prior)
    prior_weights: torch.Tensor | None = None  # `[n, R]` and their κ (acting.prior_weights)

    @classmethod
    def empty(
        cls,
        n: int,
        env: MappingEnv,
        rows: int | None = None,
        values: bool = False,
        suggestions: bool = False,
    ) -> Rollout:
        """Storage for `rows` rows like `env`'s (default: all of its rows); `values`: room
        for the acting forwards' V and log π too; `suggestions`: for a planner prior's moves."""
        R, device = rows or env.rows, env.device
        return cls(
            torch.empty(n + 1, R, *env.observation_shape, device=device),
            torch.empty(n, R, dtype=torch.long, device=device),
            torch.empty(n, R, device=device),
            torch.empty(n, R, dtype=torch.bool, device=device),
            torch.empty(n, R, device=device) if values else None,
            torch.empty(n, R, device=device) if values else None,
            torch.empty(n, R, dtype=torch.long, device=device) if suggestions else None,
            torch.empty(n, R, device=device) if suggestions else None,
        )


def rollout_bytes(app: TrainApp, learners: int = 1) -> int:
    """The rollout storage's bytes (`Rollout.empty`) for `learners` learners of `app`: float32
    observations `[n+1, R, *obs]` (every channel and drone) and the int64 actions, float32
    rewards, bool dones (with algo.rollout_values float32 V and log π; with a planner prior
    its int64 moves and float32 κ) `[n, R]`."""
    cfg = app.train
    rows = learners * cfg.num_envs * app.env.num_agents
    floats = math.prod(observation_shape(app.env))
    kept = 8 if getattr(app.algo, "rollout_values", False) else 0  # float32 V and log π
    kept += 12 if getattr(app.algo, "prior", None) is not None else 0  # moves and κ
    return rows * ((cfg.n_steps + 1) * floats * 4 + cfg.n_steps * (13 + kept))


def make_learner(app: TrainApp, run_dir: Path, rows: slice, device, logger=None) -> Learner:
    net = make_net(app, device)
    model = torch.compile(net) if app.train.compile else net  # shares net's parameters
    bf16 = app.train.autocast == "bf16"

    def forward(obs: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """The net under the chosen precision; logits and values back in float32."""
        with torch.autocast(device.type, torch.bfloat16, enabled=bf16):
            logits, values = model(obs)
        return logits.float(), values.float()

    optimizer = adam(net.parameters(), app.train.lr, app.train.adam_eps)
    return Learner(app, run_dir, net, optimizer, forward, rows, logger)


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


class Every:
    """Due once each time a counter passes a multiple of `every` (drqv2's `Every`)."""

    def __init__(self, every: int, start: int = 0):
        self.every, self.next = every, (start // every + 1) * every

    def due(self, count: int) -> bool:
        if count < self.next:
            return False
        self.next = (count // self.every + 1) * self.every
        return True


# The authors' analysis notebook reports the training episodes 12,400–12,500 (docs/SPEC.md):
# with the released runs' 20k episodes (train=released), that window, not the last 100.
NOTEBOOK_WINDOW = (12_400, 12_500)


def notebook_window_mean(history: list[float]) -> float | None:
    """Mean training return over NOTEBOOK_WINDOW (episodes 12,400 … 12,499), or None when
    the run is shorter."""
    start, stop = NOTEBOOK_WINDOW
    return float(np.mean(history[start:stop])) if len(history) >= stop else None
