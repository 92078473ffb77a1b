"""DAgger (Ross et al. 2011): learn to act like a planner, then act alone. Ours, beyond the
paper: how a learned agent gets past the hand-made policies on this CPU.

Reads top to bottom: `imitation_loss` → `beta` → `train`, on the loop every learner runs
(`onpolicy.loop`: the held-out evaluations, the progress, the signal stop, the final
checkpoint and summary with every learner's eval.json keys), whose collection is
act (the teacher with probability β, else the learner's own draw from π) → label every
visited state with the teacher's action → store it in a replay buffer → `replay` gradient
steps of cross-entropy on samples of the buffer → held-out evaluations every
`train.eval_every` episodes. β falls linearly from 1 to 0 over `algo.beta_episodes`, so the
learner soon visits the states its own mistakes lead to, and the teacher says what to do
there (plain behaviour cloning only ever sees the teacher's states).

The teacher keeps its memory (collision memory, a sweep's progress) across the steps of an
episode and is told the action actually taken, so its labels stay those of the planner
driving from wherever the learner went. The checkpoint is an ordinary actor-critic one
(`evaluate.py policy=checkpoint policy.path=<run dir>`); its value head is not trained.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import torch
import torch.nn.functional as F
from tqdm import tqdm

from rl_mapping import checkpoint
from rl_mapping.config import DaggerConfig, TrainApp
from rl_mapping.env.mapping_env import MappingEnv
from rl_mapping.env.seeding import train_episode
from rl_mapping.eval_config import PolicyConfig
from rl_mapping.hardware import check_memory, resolve_device
from rl_mapping.learners.acting import Searched, act, agent_policy
from rl_mapping.learners.learner import (
    Every,
    Learner,
    NonFiniteError,
    Progress,
    Stopped,
    adam,
    make_net,
)
from rl_mapping.learners.loading import load_agent
from rl_mapping.learners.nets import ActorCritic
from rl_mapping.learners.onpolicy import loop
from rl_mapping.learners.resuming import init_weights
from rl_mapping.policies.registry import make_policy


def imitation_loss(logits: torch.Tensor, teacher: torch.Tensor) -> torch.Tensor:
    """Cross-entropy of the teacher's actions under π: −mean log π(a_teacher | s).
    logits `[S, A]`, teacher `[S]` long → scalar."""
    return F.cross_entropy(logits, teacher)


def beta(episodes_done: int, beta_episodes: int) -> float:
    """P(the teacher acts): 1 at the start, falling linearly to 0 at `beta_episodes`."""
    if beta_episodes == 0:
        return 0.0
    return max(0.0, 1.0 - episodes_done / beta_episodes)


def replay_bytes(app: TrainApp) -> int:
    """The replay buffer's bytes: `algo.buffer` observations `[C, W, W]` in bfloat16 (every
    channel the env gives: extra channels, drones) and their int64 actions."""
    from rl_mapping.env.observation import observation_channels

    W = app.env.window
    return app.algo.buffer * (observation_channels(app.env) * W * W * 2 + 8)


def batch_bytes(app: TrainApp) -> int:
    """A replayed batch's bytes: its bfloat16 gather, the float32 copy the net reads and
    its gradient (3 × 4 bytes a value), a lower bound of one gradient step's memory."""
    from rl_mapping.env.observation import observation_channels

    W = app.env.window
    return app.algo.batch_size * observation_channels(app.env) * W * W * (2 + 12)


def check_buffers(app: TrainApp) -> None:
    """Refuse, before anything is allocated or written, a replay or batch that cannot fit."""
    algo = app.algo
    check_memory(replay_bytes(app), "algo.buffer", f"the replay of {algo.buffer:,} samples")
    check_memory(batch_bytes(app), "algo.batch_size", f"a batch of {algo.batch_size:,} samples")


class Replay:
    """The most recent `capacity` (observation, teacher action) pairs; observations kept in
    bfloat16 (their values are in [−1, 1]) to halve the memory. Sampled uniformly."""

    def __init__(self, capacity: int, obs_shape: tuple[int, ...], device: torch.device):
        self.obs = torch.empty(capacity, *obs_shape, dtype=torch.bfloat16, device=device)
        self.actions = torch.empty(capacity, dtype=torch.long, device=device)
        self.size, self.next, self.capacity = 0, 0, capacity

    def add(self, obs: torch.Tensor, actions: torch.Tensor) -> None:
        index = (self.next + torch.arange(len(obs), device=obs.device)) % self.capacity
        self.obs[index] = obs.to(torch.bfloat16)
        self.actions[index] = actions
        self.next = (self.next + len(obs)) % self.capacity
        self.size = min(self.size + len(obs), self.capacity)

    def sample(self, n: int, gen: torch.Generator) -> tuple[torch.Tensor, torch.Tensor]:
        index = torch.randint(self.size, (n,), generator=gen).to(self.obs.device)
        return self.obs[index].float(), self.actions[index]


def imitation_step(net, optimizer, replay: Replay, app: TrainApp, gen) -> float:
    """One clipped Adam step of `imitation_loss` on `algo.batch_size` replayed samples."""
    obs, labels = replay.sample(app.algo.batch_size, gen)
    loss = imitation_loss(net(obs)[0], labels)
    optimizer.zero_grad(set_to_none=True)
    loss.backward()
    grad_norm = torch.nn.utils.clip_grad_norm_(net.parameters(), app.train.max_grad_norm)
    if not (torch.isfinite(loss) and torch.isfinite(grad_norm)):
        raise NonFiniteError(
            f"non-finite imitation loss ({float(loss.detach()):.4g}) or gradient: stopping; "
            "nothing of this update was saved"
        )
    optimizer.step()
    return float(loss.detach())


def dagger_episodes(env, teacher, net, optimizer, replay, app: TrainApp, gen, p_teacher: float):
    """One lock-step batch of episodes: act (the teacher w.p. `p_teacher`, else the learner's
    draw from π), store the teacher's label of every state, `algo.replay` steps per env step.
    → (returns `[B]` list, agreement of the learner's draws with the labels, last loss)."""
    B, D = env.num_envs, env.num_agents
    episode_return = torch.zeros(B, device=env.device)
    agree, loss = 0.0, math.nan
    memory = getattr(teacher, "bumps", None)
    for _ in range(env.episode_length):
        obs = env.observe()
        label = teacher(env)
        with torch.no_grad():
            own = act(net, obs, env.action_noise())
        # who acts is drawn per episode, for all its drones (D = 1: the draws of before)
        teacher_acts = (torch.rand(B, generator=gen) < p_teacher).repeat_interleave(D)
        teacher_acts = teacher_acts.to(env.device)
        actions = torch.where(teacher_acts, label, own)
        if app.algo.teacher_noise > 0:  # DART: some of the teacher's moves made at random
            noisy = (torch.rand(B, generator=gen) < app.algo.teacher_noise).repeat_interleave(D)
            noisy = noisy.to(env.device)
            wrong = torch.randint(env.cfg.num_actions, (B * D,), generator=gen).to(env.device)
            actions = torch.where(teacher_acts & noisy, wrong, actions)
        if memory is not None:  # the teacher remembers the move actually made
            memory.record(env, actions)
        replay.add(obs, label)
        agree += float((own == label).float().mean())
        reward, _ = env.step(actions)
        episode_return += env.episode_of_row(reward)[:, 0]
        for _ in range(app.algo.replay):
            loss = imitation_step(net, optimizer, replay, app, gen)
    return episode_return.tolist(), agree / env.episode_length, loss


def make_teacher(app: TrainApp, device: str):
    """The policy `algo.teacher` names: a planner, or (checkpoint) the trained agent or
    ensemble at `algo.teacher_path`, searching as `algo.teacher_search_weight` says, frozen."""
    algo = app.algo
    assert isinstance(algo, DaggerConfig)
    if algo.teacher != "checkpoint":  # the PolicyConfig refuses an option it does not read
        options = {"carry_on": algo.teacher_carry_on, **dict(algo.teacher_options)}
        try:
            cfg = PolicyConfig(algo.teacher, **options)
        except TypeError as err:  # an unknown option
            raise ValueError(f"algo.teacher_options: {err}") from None
        return make_policy(algo.teacher, cfg)
    assert algo.teacher_path is not None  # DaggerConfig's check
    net, _, _ = load_agent(algo.teacher_path, app.env, device, key="algo.teacher_path")
    net.eval().requires_grad_(False)
    if algo.teacher_search_weight == 0:
        return agent_policy(net)
    return Searched(
        net, algo.teacher_search_weight, algo.teacher_horizon, algo.teacher_distance_cost
    )


class EveryBatches(Every):
    """Held-out evaluations every ⌊`train.eval_every` / B⌋ lock-step batches of B episodes
    (at least one): the points DAgger's records have always had (`Every` would round to
    episode multiples of eval_every instead when B does not divide it)."""

    def __init__(self, every: int, batch: int):
        self.batches, self.batch = max(1, every // batch), batch

    def due(self, episodes: int) -> bool:
        return (episodes // self.batch) % self.batches == 0


def train(app: TrainApp, run_dir: str | Path, logger=None) -> tuple[ActorCritic, dict]:
    """Imitate `app.algo.teacher` for `app.train.episodes` episodes of `num_envs` lock-step
    envs, on the loop every learner runs (`onpolicy.loop`): its collection is one batch of
    whole episodes with their gradient steps (`dagger_episodes`), its update nothing more.
    Returns the net and a summary (training returns, held-out evaluations)."""
    cfg, algo, run_dir = app.train, app.algo, Path(run_dir)
    if cfg.resume:
        raise checkpoint.CheckpointError(
            "algo=dagger runs are not resumable (the replay buffer is not saved): start a "
            "new run (they take minutes)"
        )
    device = torch.device(resolve_device(app.device))
    W = app.env.window
    check_buffers(app)
    env = MappingEnv(app.env, cfg.num_envs, device)
    teacher = make_teacher(app, str(device))
    net = make_net(app, device)
    if algo.init:
        net.load_state_dict(init_weights(app, device)[0])
    optimizer = adam(net.parameters(), algo.lr)
    gen = torch.Generator().manual_seed(app.seed)  # the mixture draws and replay samples
    replay = Replay(algo.buffer, (env.channels, W, W), device)
    learner = Learner(app, run_dir, net, optimizer, net, slice(0, env.rows), logger)
    B, T = cfg.num_envs, app.env.episode_length
    progress = Progress(samples_per_update=T * env.rows)  # a batch: T steps of every row
    bar = tqdm(total=cfg.episodes, unit="ep", disable=not cfg.progress, desc="dagger")
    last = {"loss": math.nan}

    def collect() -> bool:  # one batch of whole episodes, imitating as it goes
        env.reset(app.seed, [train_episode(progress.episodes + i) for i in range(B)])
        if hasattr(teacher, "reset"):
            teacher.reset(env)
        p_teacher = beta(progress.episodes, algo.beta_episodes)
        finished, agreement, last["loss"] = dagger_episodes(
            env, teacher, net, optimizer, replay, app, gen, p_teacher
        )
        learner.history.extend(finished)
        progress.episodes += B
        if logger:  # TensorBoard's step: env steps (SB3's convention)
            step = progress.episodes * T
            logger.scalar("charts/episode_return", float(np.mean(finished)), step)
            logger.scalar("charts/episodes", progress.episodes, step)
            logger.scalar("charts/beta", p_teacher, step)
            logger.scalar("charts/agreement", agreement, step)
            logger.scalar("losses/imitation", last["loss"], step)
        return True

    def on_stop(signum: int) -> None:
        raise Stopped(
            f"stopped at episode {progress.episodes}: a DAgger run is not resumable (its "
            "replay buffer is not saved): start it anew",
            signum,
        )

    ((net, summary),) = loop(
        [learner],
        None,
        progress,
        collect,
        lambda *_: {},  # the gradient steps were taken during the collection
        bar,
        evaluations=EveryBatches(cfg.eval_every, B) if cfg.eval_every else None,
        checkpoints=Every(10**18),  # only the final one: not resumable
        on_stop=on_stop,
        lr_at=lambda _: algo.lr,  # constant
    )
    # in DAgger's units: gradient steps, whole episodes a collection, env steps a second
    summary["updates"] = progress.episodes * T * algo.replay // B
    summary["n_steps"] = T
    seconds = summary["train_seconds"]
    summary["samples_per_second"] = progress.episodes * T / seconds if seconds else 0.0
    return net, summary
