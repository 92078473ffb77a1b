"""bound.py: the analytic ceiling spreads readings evenly and lies above every planner."""

import itertools
import math

import pytest

from rl_mapping.config import EnvConfig
from rl_mapping.policies.bound import read_drops, spread, upper_bound
from rl_mapping.policies.evaluation import evaluate
from rl_mapping.policies.registry import make_policy


def test_the_bound_spreads_readings_evenly_and_is_above_every_planner():
    drops = read_drops(EnvConfig(), 10)
    # brute force: 5 readings over 3 cells
    best = max(
        sum(drops[k] for k in split)
        for split in itertools.product(range(6), repeat=3)
        if sum(split) == 5
    )
    assert spread(drops, 5, 3) == pytest.approx(best)
    cfg = EnvConfig(size=2, episode_length=1)
    # one step: land on 1 cell (ln 2) + 8 readings over the other 3 (3, 3, 2), or none landed
    d = read_drops(cfg, 8)
    assert upper_bound(cfg) == pytest.approx(max(math.log(2) + 2 * d[3] + d[2], 4 * d[2]))
    small = EnvConfig(size=8, episode_length=30)
    oracle = evaluate(make_policy("oracle_sweep"), small, episodes=20, batch_size=20)
    assert oracle["mean"] < upper_bound(small)
    with pytest.raises(ValueError, match="local"):
        upper_bound(EnvConfig(sensor="range", num_actions=6))
