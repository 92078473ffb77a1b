"""The results layer's statistics: one evaluation summarised, seeds pooled into a row."""

import numpy as np
import pytest

from rl_mapping.config import EnvConfig
from rl_mapping.env.mapping_env import MappingEnv
from rl_mapping.policies.evaluation import evaluation_bytes, pooled, summarize

ALL_CHANNELS = dict(time_channel=True, bump_channel=True, visited_channel=True, coord_channels=True)


def test_summarize_by_hand():
    out = summarize(np.array([1.0, 2.0, 3.0, 4.0]))
    assert out["mean"] == 2.5 and out["std"] == pytest.approx(np.sqrt(1.25))
    sem = np.std([1, 2, 3, 4], ddof=1) / 2
    assert out["sem"] == pytest.approx(sem)
    assert out["ci95"] == pytest.approx([2.5 - 1.96 * sem, 2.5 + 1.96 * sem])


def test_seeds_pool_map_by_map_beside_the_spread_of_their_means_by_hand():
    seeds = [
        {"returns": [1.0, 3.0], "mean": 2.0, "coverage": 0.5, "seconds": 1.0},
        {"returns": [5.0, 7.0], "mean": 6.0, "coverage": 0.7, "seconds": 2.0},
    ]
    row = pooled(seeds)
    assert row["mean"] == 4.0 and row["maps"] == 2 and row["seeds"] == 2
    assert row["seed_means"] == [2.0, 6.0] and row["seed_range"] == [2.0, 6.0]
    assert row["seed_mean"] == 4.0 and row["seed_std"] == 2.0
    assert row["p10"] == pytest.approx(np.percentile([1, 3, 5, 7], 10))  # 1.6
    assert row["coverage"] == pytest.approx(0.6) and row["seconds"] == 3.0
    assert "map_accuracy" not in row  # only what every seed recorded


@pytest.mark.parametrize(
    "env",
    [
        EnvConfig(size=7, num_agents=2, **ALL_CHANNELS),
        EnvConfig(size=7, sensor="range", num_actions=6, sensor_range=3),
    ],
)
def test_the_evaluation_estimate_is_the_envs_buffers(env):
    built = MappingEnv(env, 3, "cpu")
    built.reset(seed=0)
    allocated = built.observe().nbytes + built.sensor_noise.nbytes + built.policy_noise.nbytes
    assert evaluation_bytes(env, 3) == allocated
