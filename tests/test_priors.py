"""Beyond the paper: the maze prior."""

from collections import deque

import torch

from rl_mapping.config import EnvConfig
from rl_mapping.env.mapping_env import MappingEnv
from rl_mapping.env.maps import prims


def reachable(free: list[list[bool]], start: tuple[int, int]) -> int:
    n, seen, todo = len(free), {start}, deque([start])
    while todo:
        r, c = todo.popleft()
        for rr, cc in ((r + 1, c), (r - 1, c), (r, c + 1), (r, c - 1)):
            if 0 <= rr < n and 0 <= cc < n and free[rr][cc] and (rr, cc) not in seen:
                seen.add((rr, cc))
                todo.append((rr, cc))
    return len(seen)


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
