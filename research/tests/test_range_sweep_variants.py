"""research/range_sweep_variants.py: the way a sweep runs and its tilted cone worked by hand,
and the untilted two-pass point is the table's sweep, map for map."""

import pytest
import torch

from research.range_sweep_variants import running_headings, sweep_return, tilted
from rl_mapping.config import EnvConfig
from rl_mapping.policies.evaluation import evaluate
from rl_mapping.policies.sweeps import Sweep


def test_the_way_a_sweep_runs_carries_over_a_change_of_lanes():
    # 3×3: row 0 east (cells 0, 1, 2), then row 2 west (8, 7, 6); 2 → 8 is a change of lanes
    cells = torch.tensor([[0, 1, 2, 8, 7, 6]])
    assert running_headings(cells, 3).tolist() == [[0, 0, 0, 6, 6, 6]]


def test_a_tilt_turns_the_cone_towards_the_way_the_sweep_runs():
    facing_south = torch.tensor([[9, 9]])
    east_then_west = torch.tensor([[0, 6]])
    assert tilted(facing_south, east_then_west, 1).tolist() == [[10, 8]]  # 300°, 240°
    assert tilted(facing_south, east_then_west, 3).tolist() == [[0, 6]]  # along the lane


def test_the_untilted_two_pass_point_is_the_tables_sweep():
    cfg = EnvConfig(sensor="range", num_actions=6)
    table = evaluate(Sweep(carry_on=True, lane_spacing=5), cfg, 3, seed=1, progress=False)
    assert sweep_return(3, 5, 0, 2) == pytest.approx(table["mean"], abs=1e-3)  # float32 sums
