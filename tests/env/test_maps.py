"""rl_mapping/env/maps.py: the priors' per-cell marginals, checked against sampled maps."""

from collections import deque

import numpy as np
import pytest
import torch

from rl_mapping.config import ConfigError, EnvConfig
from rl_mapping.env.mapping_env import MappingEnv
from rl_mapping.env.maps import cell_prior, file_maps, occupancy_prior, prims


def reachable(free: list[list[bool]], start: tuple[int, int]) -> int:
    n, seen, todo = len(free), {start}, deque([start])
    while todo:
        r, c = todo.popleft()
        for rr, cc in ((r + 1, c), (r - 1, c), (r, c + 1), (r, c - 1)):
            if 0 <= rr < n and 0 <= cc < n and free[rr][cc] and (rr, cc) not in seen:
                seen.add((rr, cc))
                todo.append((rr, cc))
    return len(seen)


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


def test_your_maps_from_npy_and_png_are_the_episodes_maps(tmp_path):
    import matplotlib.image

    two = np.zeros((2, 6, 6), dtype=np.uint8)
    two[0, 1:3, 1:3] = 1
    two[1, 4, :] = 1
    np.save(tmp_path / "a.npy", two)
    matplotlib.image.imsave(tmp_path / "b.png", 1 - two[0], cmap="gray")  # dark = occupied
    maps = file_maps(f"file:{tmp_path}", 6)
    assert maps.shape == (3, 6, 6) and torch.equal(maps[2], maps[0])  # a.npy's two, then b.png
    cfg = EnvConfig(size=6, map=f"file:{tmp_path}", episode_length=5)
    env = MappingEnv(cfg, 8)
    env.reset(seed=3)
    for b in range(8):  # each episode's map is one of the files', its start on a free cell
        assert any(torch.equal(env.maps[b], m) for m in maps)
        assert not env.maps[b][tuple(env.pose[b].tolist())]
    again = MappingEnv(cfg, 8)
    again.reset(seed=3)
    assert torch.equal(again.maps, env.maps)  # a pure function of (seed, episode)


@pytest.mark.parametrize(
    "array, message",
    [
        (np.zeros((5, 5)), "not env.size=6"),
        (np.full((6, 6), 2), "values other than 0"),
        (np.ones((6, 6)), "no free cell"),
    ],
)
def test_a_bad_map_file_is_one_line_naming_it(tmp_path, array, message):
    np.save(tmp_path / "m.npy", array)
    with pytest.raises(ConfigError, match=f"env.map=file:.*m.npy.*{message}|{message}"):
        file_maps(f"file:{tmp_path / 'm.npy'}", 6)
    with pytest.raises(ConfigError, match="no such file"):
        file_maps(f"file:{tmp_path / 'absent'}", 6)
    with pytest.raises(ConfigError, match="env.map='file:'"):
        EnvConfig(map="file:")


def test_prims_maze_is_connected_and_a_tree():
    for size in (25, 10, 7):
        for seed in range(5):
            wall = prims(EnvConfig(size=size, map="prims"), torch.Generator().manual_seed(seed))
            free = (~wall).tolist()
            cells = [(r, c) for r in range(size) for c in range(size) if free[r][c]]
            assert reachable(free, cells[0]) == len(cells)
            rooms = ((size + 1) // 2) ** 2
            assert len(cells) == 2 * rooms - 1  # a spanning tree: rooms + (rooms − 1) doors
            assert all(free[r][c] for r in range(0, size, 2) for c in range(0, size, 2))


def test_maze_env_starts_on_a_free_cell_without_opening_walls():
    env = MappingEnv(EnvConfig(map="prims"), 64)
    env.reset(seed=0)
    pose = env.pose
    assert not env.maps[torch.arange(64), pose[:, 0], pose[:, 1]].any()
    for b in range(3):
        assert env.maps[b].sum() == 625 - (2 * 169 - 1)
