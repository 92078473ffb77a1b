"""EnvState: the env's state as one record, saved in parts and joined back exactly."""

import pytest
import torch

from rl_mapping.config import EnvConfig
from rl_mapping.env import MappingEnv
from rl_mapping.state import EnvState, Grid, StateField

CFG = EnvConfig(size=8, episode_length=12, bump_channel=True, visited_channel=True)


def actions(step: int, rows: int) -> torch.Tensor:
    return torch.arange(rows).add(step).remainder(4)


def test_the_state_fields_read_and_write_as_the_env_s_own():
    env = MappingEnv(CFG, 2)
    assert env.state is None and env.logodds is None
    env.reset(seed=3)
    assert env.logodds is env.state.logodds and env.t == 0
    env.step(actions(0, 2))
    assert env.state.t == 1
    env.cell = env.cell.clone()
    assert env.state.cell is env.cell


def test_an_owner_missing_a_state_field_is_refused_by_name():
    class Partial:
        occupied = StateField()
        logodds = StateField()

    with pytest.raises(TypeError, match="Partial's state fields"):
        EnvState.check_fields(Partial)
    EnvState.check_fields(MappingEnv)  # the env declares every field, in order


def test_a_batch_saved_in_two_parts_continues_bit_for_bit():
    env = MappingEnv(CFG, 4)
    env.reset(seed=5)
    for step in range(4):
        env.step(actions(step, 4))
    parts = [env.state_dict(slice(0, 2)), env.state_dict(slice(2, 4))]
    resumed = MappingEnv(CFG, 4)
    resumed.load_state_dicts(parts)
    for step in range(4, 12):
        expected, got = env.step(actions(step, 4)), resumed.step(actions(step, 4))
        assert torch.equal(expected[0], got[0]) and torch.equal(env.observe(), resumed.observe())


def test_joining_refuses_parts_saved_at_different_steps_and_fills_a_missing_bump_memory():
    env = MappingEnv(CFG, 2)
    env.reset(seed=1)
    first = env.state_dict(slice(0, 1))
    env.step(actions(0, 2))
    with pytest.raises(ValueError, match="different steps"):
        EnvState.joined([first, env.state_dict(slice(1, 2))], torch.device("cpu"))
    old = {key: value for key, value in env.state_dict().items() if key != "bumped"}
    joined = EnvState.joined([old], torch.device("cpu"))
    assert joined.bumped.shape == joined.was_read.shape and not joined.bumped.any()


def test_grid_interior_and_pose_by_hand():
    grid = Grid(size=2, pad=1)  # side 4: cells 5, 6, 9, 10 are the map
    flat = torch.arange(16)[None]
    assert grid.interior(flat).tolist() == [[[5, 6], [9, 10]]]
    assert grid.pose(torch.tensor([5, 10])).tolist() == [[0, 0], [1, 1]]
