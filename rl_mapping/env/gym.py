"""Gymnasium interfaces (optional extra: `pip install -e .[gym]`).

    import gymnasium as gym
    import rl_mapping.env.gym  # registers rl_mapping/DisasterMapping-v0

    env = gym.make("rl_mapping/DisasterMapping-v0")              # one map, numpy in and out
    venv = rl_mapping.env.gym.DisasterMappingVectorEnv(num_envs=256)  # the batched torch env

Episodes end by the time limit only: `terminated` is always False and `truncated` is True at
step T. (The paper's A2C treats that limit as terminal; that choice belongs to the learner.)
Seeding follows rl_mapping.env.seeding: `reset(seed=s)` starts training episode 0 of seed s, and
each later reset the next episode, so a seeded run replays exactly.
"""

from __future__ import annotations

from typing import Any

import gymnasium
import numpy as np
import torch
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from rl_mapping.config import EnvConfig
from rl_mapping.env.mapping_env import MappingEnv
from rl_mapping.env.observation import observation_shape
from rl_mapping.env.seeding import SEED_RANGE, train_episode

ENV_ID = "rl_mapping/DisasterMapping-v0"


def _spaces(cfg: EnvConfig) -> tuple[spaces.Box, spaces.Discrete]:
    shape = observation_shape(cfg)
    return spaces.Box(-1.0, 1.0, shape, dtype=np.float32), spaces.Discrete(cfg.num_actions)


def _config(cfg: EnvConfig | None, overrides: dict[str, Any]) -> EnvConfig:
    if cfg is not None and overrides:
        raise ValueError("pass either cfg or keyword overrides, not both")
    if cfg is None:  # typed and range-checked as a Hydra override is: size="5" is refused
        from rl_mapping.compose import validate

        cfg = validate(overrides, EnvConfig)
    if cfg.num_agents != 1:  # Gymnasium's single-agent API: one action per env
        raise ValueError(
            f"num_agents={cfg.num_agents} is not allowed here: the Gymnasium wrappers take 1 "
            "(use rl_mapping.env.mapping_env.MappingEnv for several drones)"
        )
    return cfg


def integer_actions(actions, num_actions: int, shape: tuple[int, ...]) -> np.ndarray:
    """Actions as int64 `shape`, refusing what is not an integer in [0, num_actions): floats
    that are not whole, strings, bools, NaN (instead of truncating them silently)."""
    array = np.asarray(actions)
    if array.dtype == bool or array.dtype.kind not in "iuf":
        raise ValueError(f"action {actions!r} is not allowed: an integer in [0, {num_actions})")
    if array.dtype.kind == "f" and not (
        np.isfinite(array).all() and (array == np.round(array)).all()
    ):
        raise ValueError(f"action {actions!r} is not allowed: an integer in [0, {num_actions})")
    if array.shape != shape:
        raise ValueError(f"actions have shape {array.shape}: expected {shape}")
    if ((array < 0) | (array >= num_actions)).any():
        raise ValueError(f"action {actions!r} is not allowed: an integer in [0, {num_actions})")
    return array.astype(np.int64)


def check_seed(seed) -> int:
    """A Gymnasium seed as the env's: an integer in [0, 2**30) (no silent wrap-around)."""
    if (
        isinstance(seed, bool)
        or not isinstance(seed, int | np.integer)
        or not (0 <= int(seed) < SEED_RANGE.stop)
    ):
        raise ValueError(f"seed={seed!r} is not allowed: an integer in [0, 2**30)")
    return int(seed)


class _Episodes:
    """Seed and next episode index of a (vector) env, advanced at each reset."""

    def __init__(self) -> None:
        self.seed: int | None = None
        self.next = 0

    def take(self, seed: int | None, count: int, rng: np.random.Generator) -> list[int]:
        if seed is not None:
            self.seed, self.next = check_seed(seed), 0
        elif self.seed is None:
            self.seed = int(rng.integers(SEED_RANGE.stop))
        episodes = [train_episode(self.next + i) for i in range(count)]
        self.next += count
        return episodes


class DisasterMappingEnv(gymnasium.Env):
    """One Disaster Mapping episode at a time (a MappingEnv of batch 1 on the CPU).

    Keyword arguments are EnvConfig fields (e.g. `size=10`, `num_actions=6`)."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}

    def __init__(self, cfg: EnvConfig | None = None, render_mode: str | None = None, **overrides):
        self.cfg = _config(cfg, overrides)
        self.env = MappingEnv(self.cfg, 1)
        self.observation_space, self.action_space = _spaces(self.cfg)
        self.render_mode = render_mode
        self._episodes = _Episodes()

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        if seed is not None:
            check_seed(seed)
        super().reset(seed=seed)
        episode = self._episodes.take(seed, 1, self.np_random)
        self.env.reset(self._episodes.seed, episode)
        return self.env.observe()[0].numpy(), {"episode": episode[0]}

    def step(self, action):
        if self.env.episodes is None:
            raise RuntimeError("call reset() before step()")
        action = integer_actions(action, self.cfg.num_actions, ())
        reward, done = self.env.step(torch.tensor([int(action)]))
        obs = self.env.observe()[0].numpy()
        return obs, float(reward[0]), False, bool(done[0]), {}

    def render(self):
        from rl_mapping.env.render import frame

        if self.env.episodes is None:
            raise RuntimeError("call reset() before render()")
        return frame(self.env, 0)


class DisasterMappingVectorEnv(VectorEnv):
    """`num_envs` maps stepped together as tensors, with Gymnasium's next-step autoreset.

    All episodes run in lock-step, so they end together; the step after that ignores its
    actions and starts the next `num_envs` episodes (reward 0, both flags False).
    `device="cuda"` keeps the env on the GPU; observations come back as numpy arrays unless
    `as_torch=True`."""

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}

    def __init__(
        self,
        num_envs: int,
        cfg: EnvConfig | None = None,
        device: str = "cpu",
        as_torch: bool = False,
        **overrides,
    ):
        from rl_mapping.config import check_device
        from rl_mapping.hardware import resolve_device

        self.cfg = _config(cfg, overrides)
        if not isinstance(num_envs, int) or num_envs < 1:
            raise ValueError(f"num_envs={num_envs!r} is not allowed: an integer >= 1")
        self.num_envs = num_envs
        check_device(device)
        self.env = MappingEnv(self.cfg, num_envs, resolve_device(device))
        self.single_observation_space, self.single_action_space = _spaces(self.cfg)
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(self.single_action_space, num_envs)
        self.as_torch = as_torch
        self._episodes = _Episodes()
        self._needs_reset = False

    def _out(self, x: torch.Tensor):
        return x if self.as_torch else x.cpu().numpy()

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        if seed is not None:
            check_seed(seed)
        super().reset(seed=seed)
        episodes = self._episodes.take(seed, self.num_envs, self.np_random)
        self.env.reset(self._episodes.seed, episodes)
        self._needs_reset = False
        return self._out(self.env.observe()), {"episode": np.asarray(episodes)}

    def step(self, actions):
        B = self.num_envs
        if self._needs_reset:  # next-step autoreset: every env ended on the previous step
            obs, info = self.reset()
            zeros = np.zeros(B, dtype=bool)
            return obs, np.zeros(B, dtype=np.float32), zeros, zeros.copy(), info
        array = integer_actions(actions, self.cfg.num_actions, (B,))
        actions = torch.as_tensor(array, device=self.env.device)
        reward, done = self.env.step(actions)
        self._needs_reset = self.env.t >= self.env.episode_length
        truncated = done.cpu().numpy()
        return (
            self._out(self.env.observe()),
            reward.cpu().numpy(),
            np.zeros(B, dtype=bool),
            truncated,
            {},
        )


if ENV_ID not in gymnasium.registry:
    gymnasium.register(id=ENV_ID, entry_point="rl_mapping.env.gym:DisasterMappingEnv")
