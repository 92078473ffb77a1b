"""env/gym.py: the Gymnasium wrapper: spaces, truncation at the limit, seeded replay, typed
keywords."""

import numpy as np
import pytest
import torch
from gymnasium.utils.env_checker import check_env  # noqa: E402

import rl_mapping.env.gym as rgym  # noqa: E402
from rl_mapping.config import (
    ConfigError,
    EnvConfig,  # noqa: E402
)
from rl_mapping.env.mapping_env import MappingEnv  # noqa: E402

gymnasium = pytest.importorskip("gymnasium")


def test_registered_env_passes_the_gymnasium_checker():
    env = gymnasium.make(rgym.ENV_ID, size=8, episode_length=30)
    check_env(env.unwrapped, skip_render_check=True)
    obs, info = env.reset(seed=3)
    assert obs.shape == (2, 15, 15) and obs.dtype == np.float32
    assert env.observation_space.contains(obs)


def test_every_extra_channel_stays_in_the_observation_space():
    cfg = dict(time_channel=True, bump_channel=True, visited_channel=True, coord_channels=True)
    env = rgym.DisasterMappingEnv(size=6, episode_length=12, **cfg)
    obs, _ = env.reset(seed=1)
    assert obs.shape == (7, 11, 11)
    for _ in range(12):
        assert env.observation_space.contains(obs)
        obs = env.step(env.action_space.sample())[0]


def test_truncated_at_the_limit_and_seeded_replay():
    env = rgym.DisasterMappingEnv(size=6, episode_length=12)
    first, _ = env.reset(seed=5)
    total, flags = 0.0, []
    for _ in range(12):
        obs, reward, terminated, truncated, _ = env.step(env.action_space.sample())
        total += reward
        flags.append((terminated, truncated))
    assert flags[-1] == (False, True) and all(f == (False, False) for f in flags[:-1])
    again, _ = env.reset(seed=5)
    assert np.array_equal(first, again)


def test_vector_env_is_the_batched_env_with_next_step_autoreset():
    venv = rgym.DisasterMappingVectorEnv(16, size=6, episode_length=10)
    obs, info = venv.reset(seed=2)
    assert obs.shape == (16, 2, 11, 11) and list(info["episode"]) == list(range(16))
    ref = MappingEnv(EnvConfig(size=6, episode_length=10), 16)
    ref.reset(seed=2, episodes=range(16))
    assert np.array_equal(obs, ref.observe().numpy())
    rng = np.random.default_rng(0)
    for t in range(10):
        actions = rng.integers(4, size=16)
        obs, reward, terminated, truncated, _ = venv.step(actions)
        ref_reward, _ = ref.step(torch.as_tensor(actions))
        assert np.allclose(reward, ref_reward.numpy())
        assert not terminated.any() and truncated.all() == (t == 9)
    obs, reward, terminated, truncated, info = venv.step(np.zeros(16, dtype=int))
    assert (reward == 0).all() and not truncated.any()
    assert list(info["episode"]) == list(range(16, 32))
    assert venv.metadata["autoreset_mode"] == gymnasium.vector.AutoresetMode.NEXT_STEP


def test_actions_and_seeds_that_are_not_integers_in_range_are_refused():
    env = gymnasium.make("rl_mapping/DisasterMapping-v0", size=6).unwrapped
    with pytest.raises(RuntimeError, match="reset"):
        env.step(0)
    env.reset(seed=0)
    for bad in (1.7, "1", True, np.array(1.5), float("nan"), 2**63, -1, 4):
        with pytest.raises(ValueError, match=r"not allowed: an integer in \[0, 4\)"):
            env.step(bad)
    env.step(np.int64(2))  # numpy integers and whole floats are fine
    env.step(3.0)
    for seed in (2**30, 2**70, -1, True):
        with pytest.raises(ValueError, match=r"seed=.* is not allowed"):
            env.reset(seed=seed)
    venv = rgym.DisasterMappingVectorEnv(num_envs=4, size=6)
    venv.reset(seed=0)
    with pytest.raises(ValueError, match="not allowed"):
        venv.step([0.5, 1.5, 2.5, 3.9])
    with pytest.raises(ValueError, match="shape"):
        venv.step([0, 1])


def test_the_gymnasium_env_types_its_keywords_and_refuses_a_missing_gpu():
    import gymnasium as gym

    import rl_mapping.env.gym

    env = gym.make(rl_mapping.env.gym.ENV_ID, size="5")  # typed as a Hydra override is
    assert env.reset(seed=0)[0].shape == (2, 9, 9)
    with pytest.raises(ConfigError, match="size"):
        gym.make(rl_mapping.env.gym.ENV_ID, size="five")
    if not torch.cuda.is_available():
        with pytest.raises(ConfigError, match="device='cuda'"):
            rl_mapping.env.gym.DisasterMappingVectorEnv(2, device="cuda")
