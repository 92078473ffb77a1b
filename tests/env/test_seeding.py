"""seeding.py: training and held-out episodes come from disjoint seed ranges."""

import pytest

from rl_mapping.env import seeding
from rl_mapping.env.seeding import EVAL_EPISODES, TRAIN_EPISODES, episode_seed, eval_episode


def test_train_and_eval_seeds_come_from_disjoint_ranges():
    assert TRAIN_EPISODES.stop <= EVAL_EPISODES.start
    train_seeds = {episode_seed(s, k, "map") for s in range(3) for k in range(2000)}
    eval_seeds = {episode_seed(s, eval_episode(k), "map") for s in range(3) for k in range(2000)}
    assert not train_seeds & eval_seeds
    assert all(seed < 2**31 for seed in train_seeds) and all(s >= 2**31 for s in eval_seeds)
    with pytest.raises(AssertionError):
        seeding.train_episode(2**31)
