"""Map priors p(m): each draws one N×N occupancy map from a generator.

A prior is a function `(cfg, generator) -> [N, N]` bool tensor (True = occupied) on the CPU,
registered by name in `PRIORS`; `env.map=<name>` selects it. The env calls it once per episode
with that episode's own generator, so episode k's map depends only on (seed, k).
"""

from __future__ import annotations

from collections.abc import Callable

import torch

from rl_mapping.config import PRIOR_NAMES, EnvConfig, check_registry

Prior = Callable[["EnvConfig", torch.Generator], torch.Tensor]


def bernoulli(cfg: EnvConfig, generator: torch.Generator) -> torch.Tensor:
    """Each cell occupied independently with probability `cfg.prior` (paper: 0.1). `[N, N]`."""
    return torch.rand(cfg.size, cfg.size, generator=generator) < cfg.prior


def prims(cfg: EnvConfig, generator: torch.Generator) -> torch.Tensor:
    """A randomized Prim's maze. `[N, N]`.

    Rooms sit at even (row, col); every other cell starts as wall. From a random room, a
    random wall of the frontier is taken each time: if the room behind it is still closed,
    the wall and that room are carved open. The rooms then form one spanning tree, so every
    free cell is reachable from every other. For even N the last row and column stay wall.
    """
    n = cfg.size
    wall = torch.ones(n, n, dtype=torch.bool)
    rooms = (n + 1) // 2

    def draw(k: int) -> int:
        return int(torch.randint(k, (), generator=generator))

    start = (2 * draw(rooms), 2 * draw(rooms))
    wall[start] = False
    frontier: list[tuple[int, int, int, int]] = []  # (wall row, col, room row, col)

    def open_neighbours(r: int, c: int) -> None:
        for dr, dc in ((1, 0), (-1, 0), (0, 1), (0, -1)):
            rr, cc = r + 2 * dr, c + 2 * dc
            if 0 <= rr < n and 0 <= cc < n and wall[rr, cc]:
                frontier.append((r + dr, c + dc, rr, cc))

    open_neighbours(*start)
    while frontier:  # once per reset: ~N²/4 rooms, a few ms at N = 25
        wr, wc, rr, cc = frontier.pop(draw(len(frontier)))
        if wall[rr, cc]:
            wall[wr, wc] = wall[rr, cc] = False
            open_neighbours(rr, cc)
    return wall


PRIORS: dict[str, Prior] = {"bernoulli": bernoulli, "prims": prims}
check_registry("maps.PRIORS", PRIORS, PRIOR_NAMES)


def occupancy_prior(cfg: EnvConfig) -> float:
    """Mean fraction of occupied cells under the prior `cfg.map` (planners judge passability
    with it). Prim's maze: ⌈N/2⌉² rooms joined by ⌈N/2⌉² − 1 open walls are free."""
    if cfg.map == "prims":
        rooms = ((cfg.size + 1) // 2) ** 2
        return 1.0 - (2 * rooms - 1) / cfg.size**2
    return cfg.prior


def cell_prior(cfg: EnvConfig) -> torch.Tensor | None:
    """Each cell's marginal occupancy probability under a prior with structure, `[N, N]`
    float64; None for a prior that gives every cell the same `occupancy_prior` (bernoulli).

    Prim's maze (what the agent learns from its training mazes, and a planner may read): a
    room (even row, even column) is always free; a wall between two rooms (one coordinate
    odd) is open with probability (rooms − 1) / (walls between rooms), since the rooms form
    a spanning tree; every other cell (odd, odd, or past the last room) is always a wall.
    """
    if cfg.map != "prims":
        return None
    n = cfg.size
    idx = torch.arange(n)
    even_r, even_c = (idx[:, None] % 2 == 0), (idx[None, :] % 2 == 0)
    room = even_r & even_c
    last = 2 * ((n - 1) // 2)  # the last room's row (and column)
    inside_r, inside_c = (idx[:, None] <= last), (idx[None, :] <= last)
    between = ((even_r & ~even_c) | (~even_r & even_c)) & inside_r & inside_c
    rooms = int(room.sum())
    p_open = (rooms - 1) / int(between.sum())
    prob = torch.ones(n, n, dtype=torch.float64)
    prob[between] = 1.0 - p_open
    prob[room] = 0.0
    return prob


# Priors whose start pose is drawn among the free cells; for the others the start is drawn
# over all cells and then forced free (released code), which would open a hole in a maze.
START_ON_FREE = {"prims"}
