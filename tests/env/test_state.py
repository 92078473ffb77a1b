"""EnvState: the env's state as one record, saved in parts and joined back exactly."""

import pytest
import torch

from rl_mapping.config import EnvConfig
from rl_mapping.env.mapping_env import MappingEnv
from rl_mapping.env.state import EnvState, Grid, StateField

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


def test_window_tables_by_hand():
    # N = 2, pad 1: P = 4, windows 3×3. A drone at map (0, 0) (padded cell 5) sees map cells
    # (0, 0), (0, 1), (1, 0), (1, 1) (padded 5, 6, 9, 10) in its window's lower-right 2×2;
    # one at map (1, 1) (padded 10) sees them in the upper-left 2×2; the rest is border cell 0.
    env = MappingEnv(EnvConfig(size=2, sensor_radius=1), 1)
    window = env.observer.window(torch.tensor([5, 10]))
    assert window.tolist() == [[0, 0, 0, 0, 5, 6, 0, 9, 10], [5, 6, 0, 9, 10, 0, 0, 0, 0]]


@pytest.mark.parametrize("options", [{}, {"sensor": "range", "num_actions": 6}, {"num_agents": 3}])
def test_the_border_corner_reads_as_the_outside_after_a_run(options):
    # The observation gathers every off-map window cell from padded cell 0, a corner of the
    # border: readings (inf ± L = inf) and failed moves (which only reach the border's sides)
    # must leave it showing the outside (probability 1, entropy 0, not bumped, not visited).
    env = MappingEnv(EnvConfig(bump_channel=True, visited_channel=True, **options), 4)
    # start every drone in the map's corner (0, 0), next to border cell 0
    maps = torch.zeros(4, env.size, env.size, dtype=torch.bool)
    env.reset(seed=0, maps=maps, poses=torch.zeros(env.rows, 2, dtype=torch.long))
    gen = torch.Generator().manual_seed(0)
    for _ in range(60):
        env.step(torch.randint(env.num_actions, (env.rows,), generator=gen))
    if not options:
        assert env.was_read[:, 0].any()  # read, and still the outside
    assert (env.features[:, :, 0] == torch.tensor([1.0, -1.0])).all()
    assert not env.bumped[:, 0].any() and (env.logodds[:, 0] == torch.inf).all()
