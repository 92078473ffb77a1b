"""rl_mapping/env/maps.py: the priors' per-cell marginals, checked against sampled maps."""

import torch

from rl_mapping.config import EnvConfig
from rl_mapping.env.maps import cell_prior, occupancy_prior, prims


def test_the_bernoulli_prior_has_no_structure():
    assert cell_prior(EnvConfig()) is None


def test_a_5x5_maze_lattice_worked_by_hand():
    # rooms at (even, even): 9; walls between rooms: 3 rows × 2 + 2 rows × 3 = 12, of which a
    # spanning tree of 9 rooms opens 8: each wall is shut with probability 1 − 8/12 = 1/3
    prob = cell_prior(EnvConfig(size=5, map="prims"))
    third = 1 / 3
    expected = torch.tensor(
        [
            [0, third, 0, third, 0],
            [third, 1, third, 1, third],
            [0, third, 0, third, 0],
            [third, 1, third, 1, third],
            [0, third, 0, third, 0],
        ],
        dtype=torch.float64,
    )
    assert torch.allclose(prob, expected)


def test_the_maze_marginals_match_sampled_mazes_and_the_mean():
    for size in (6, 9):  # an even size leaves its last row and column wall
        cfg = EnvConfig(size=size, map="prims")
        prob = cell_prior(cfg)
        assert abs(prob.mean().item() - occupancy_prior(cfg)) < 1e-12
        walls = torch.stack([prims(cfg, torch.Generator().manual_seed(k)) for k in range(400)])
        freq = walls.double().mean(0)
        settled = (prob == 0) | (prob == 1)
        assert torch.equal(freq[settled], prob[settled])  # rooms and lattice walls: always
        assert (freq[~settled] - prob[~settled]).abs().max() < 0.12  # the rest: on average
