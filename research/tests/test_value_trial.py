"""research/value_trial.py: the learned terminal reads each sequence's own end cell."""

import torch
from torch import nn

from research import value_trial
from rl_mapping.config import EnvConfig
from rl_mapping.env.mapping_env import MappingEnv
from rl_mapping.policies.horizon import Horizon


class RowOfCell(nn.Module):
    """A stand-in V: each cell's value is its row (in units of SCALE nats)."""

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        B, _, N, _ = x.shape
        rows = torch.arange(N, dtype=x.dtype)[:, None].expand(N, N)
        return rows.expand(B, N, N) / value_trial.SCALE


def open_map_env(pose: tuple[int, int]) -> MappingEnv:
    env = MappingEnv(EnvConfig(), 1)
    env.reset(seed=0, maps=torch.zeros(1, 25, 25, dtype=torch.bool), poses=torch.tensor([pose]))
    return env


def test_value_input_marks_the_drone_and_the_clock():
    features = torch.zeros(2, 2, 5, 5)
    x = value_trial.value_input(features, torch.tensor([[1, 2], [4, 0]]), torch.tensor([0.5, -1]))
    assert x.shape == (2, 4, 5, 5)
    assert x[0, 2, 1, 2] == 1 and x[1, 2, 4, 0] == 1 and x[:, 2].sum() == 2
    assert (x[0, 3] == 0.5).all() and (x[1, 3] == -1).all()
    assert value_trial.ValueMap()(x).shape == (2, 5, 5)


def test_the_terminal_is_lambda_times_v_of_each_sequence_end_cell():
    env = open_map_env((12, 12))  # every move of 4 stays on the map
    planner = value_trial.ValueHorizon(RowOfCell(), weight=0.5, horizon=4)
    plain = Horizon(4, distance_cost=0.0)
    for p in (planner, plain):
        p.reset(env)
    terminal = planner.scores(env) - plain.scores(env)  # [1, Q]
    drow = torch.tensor([1, -1, 0, 0])[planner.sequences].sum(1)  # by hand: Σ row deltas
    torch.testing.assert_close(terminal[0], 0.5 * (12 + drow).double())


def test_a_blocked_move_leaves_the_end_cell_where_the_drone_stood():
    env = open_map_env((0, 12))  # moving up (action 1) runs into the outside
    planner = value_trial.ValueHorizon(RowOfCell(), weight=1.0, horizon=2)
    planner.reset(env)
    ends = planner.end_cells(env)[0]
    up_up = (planner.sequences == torch.tensor([1, 1])).all(1)
    assert int(ends[up_up]) == planner.centre  # both moves fail: still at the centre
