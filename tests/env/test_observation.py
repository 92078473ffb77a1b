"""env.observation=multiscale: the egocentric net's view written by the env (observation.py)."""

import pytest
import torch

from rl_mapping.config import ConfigError, EnvConfig
from rl_mapping.env.mapping_env import MappingEnv
from rl_mapping.env.observation import multiscale, observation_shape
from rl_mapping.names import parse_levels


def test_multiscale_by_hand_on_a_9x9_window():
    # cell (i, j) holds 9i + j: the 3×3 crop is rows/cols 3..5; the 3x3 level pools the whole
    # window in 3×3 blocks, whose means are their centre cells' values 9·(3a+1) + (3b+1)
    window = torch.arange(81.0).view(1, 1, 9, 9)
    out = multiscale(window, ((3, 1), (3, 3)))
    crop = [30, 31, 32, 39, 40, 41, 48, 49, 50]
    pooled = [9 * (3 * a + 1) + 3 * b + 1 for a in range(3) for b in range(3)]
    assert out.tolist() == [crop + pooled]


def test_levels_are_parsed_and_bad_ones_refused_naming_the_key():
    assert parse_levels("15x1, 7x7") == ((15, 1), (7, 7))
    multi = dict(observation="multiscale")
    for bad in ("15x1,8x7", "15", "x3", "51x1", "15x1,0x3"):  # even, malformed, too wide, 0
        with pytest.raises(ConfigError, match="env.levels="):
            EnvConfig(levels=bad, **multi)
    with pytest.raises(ConfigError, match="env.observation='crop'.*multiscale"):
        EnvConfig(observation="crop")
    EnvConfig(size=10, levels="51x1")  # a window observation does not read them


def test_the_env_writes_the_pooled_windows_and_the_shapes_say_so():
    cfg = dict(time_channel=True, bump_channel=True, visited_channel=True)
    window_env = MappingEnv(EnvConfig(**cfg), 3)
    multi = EnvConfig(**cfg, observation="multiscale", levels="15x1,15x3,7x7")
    multi_env = MappingEnv(multi, 3)
    assert observation_shape(multi) == (5 * (225 + 225 + 49),) == multi_env.observation_shape
    for env in (window_env, multi_env):
        env.reset(4)
    gen = torch.Generator().manual_seed(0)
    for _ in range(7):
        actions = torch.randint(4, (3,), generator=gen)
        window_env.step(actions)
        multi_env.step(actions)
    expected = multiscale(window_env.observe(), parse_levels(multi.levels))
    assert torch.equal(multi_env.observe(), expected)
    out = torch.empty(3, *multi_env.observation_shape)
    assert multi_env.observe(out) is out and torch.equal(out, expected)
    with pytest.raises(ValueError, match="expected"):
        multi_env.observe(torch.empty(3, 5, 49, 49))


def test_at_a_corner_the_coarse_levels_see_the_outside():
    # drone at (0, 0): the window's upper-left quarter is outside (probability channel +1)
    env = MappingEnv(EnvConfig(observation="multiscale", levels="15x1,15x3,7x7"), 1)
    env.reset(0, maps=torch.zeros(1, 25, 25, dtype=torch.bool), poses=torch.tensor([[0, 0]]))
    obs = env.observe()[0]
    crop, mid, far = obs[:450].view(2, 15, 15), obs[450:900].view(2, 15, 15), obs[900:]
    assert (crop[0, :7, :] == 1).all() and (crop[0, :, :7] == 1).all()
    assert (mid[0, :7, :] == 1).all() and (far.view(2, 7, 7)[0, :3, :3] == 1).all()
    assert crop[0, 7, 7] < 1  # its own cell is in the map
