"""Map priors p(m): each draws one N×N occupancy map from a generator.

A prior is a function `(cfg, generator) -> [N, N]` bool tensor (True = occupied) on the CPU,
registered by name in `PRIORS`; `env.map=<name>` selects it. The env calls it once per episode
with that episode's own generator, so episode k's map depends only on (seed, k).
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from pathlib import Path

import torch

from rl_mapping.config import EnvConfig
from rl_mapping.names import PRIOR_NAMES, check_registry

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

# `env.map=file:<path>`: your own occupancy grids (one file or a folder of them).
FILE_PREFIX = "file:"
MAP_SUFFIXES = (".npy", ".png")


def map_files(path: Path) -> list[Path]:
    """The map files of `path`: itself, or a folder's .npy and .png files in name order."""
    if path.is_dir():
        return sorted(p for p in path.iterdir() if p.suffix.lower() in MAP_SUFFIXES)
    return [path]


def read_map_file(path: Path, size: int) -> torch.Tensor:
    """One file's maps `[K, N, N]` bool (True = occupied). A .npy holds `[N, N]` or `[K, N, N]`
    of 0/1 (or bools); a PNG is one map, dark pixels (gray < 0.5) occupied. A file of another
    size, other values or no free cell is refused in one line naming it (ConfigError)."""
    import numpy as np

    from rl_mapping.config import ConfigError

    try:
        if path.suffix.lower() == ".png":
            import matplotlib.image

            pixels = np.asarray(matplotlib.image.imread(path), dtype=np.float64)
            gray = pixels[..., :3].mean(-1) if pixels.ndim == 3 else pixels
            array = (gray < 0.5)[None]
        else:
            array = np.load(path, allow_pickle=False)
    except (OSError, ValueError, SyntaxError) as err:
        raise ConfigError(f"env.map=file:{path}: cannot be read ({err})") from None
    if array.ndim == 2:
        array = array[None]
    if array.ndim != 3 or array.shape[1:] != (size, size):
        raise ConfigError(
            f"env.map=file:{path}: maps of shape {array.shape[-2:]}, not env.size={size} "
            f"({size}×{size}; set env.size to the maps' size)"
        )
    if not np.isin(array, (0, 1)).all():
        raise ConfigError(f"env.map=file:{path}: values other than 0 (free) and 1 (occupied)")
    maps = torch.from_numpy(array.astype(bool))
    if (maps.flatten(1).all(1)).any():
        raise ConfigError(f"env.map=file:{path}: a map with no free cell to start on")
    return maps


@functools.cache
def file_maps(spec: str, size: int) -> torch.Tensor:
    """Every map of `env.map=file:<path>` `[K, N, N]` bool, read once a process."""
    from rl_mapping.config import ConfigError

    path = Path(spec[len(FILE_PREFIX) :]).expanduser()
    files = map_files(path) if path.exists() else []
    if not files:
        raise ConfigError(f"env.map={spec}: no such file, or a folder without .npy or .png maps")
    return torch.cat([read_map_file(f, size) for f in files])


def from_file(cfg: EnvConfig, generator: torch.Generator) -> torch.Tensor:
    """One of your maps, drawn uniformly by the episode's own generator. `[N, N]`."""
    maps = file_maps(cfg.map, cfg.size)
    return maps[int(torch.randint(len(maps), (), generator=generator))].clone()


def check_maps(cfg: EnvConfig) -> None:
    """Read (and check) your maps before a run starts, so a bad file is refused at once."""
    if cfg.map.startswith(FILE_PREFIX):
        file_maps(cfg.map, cfg.size)


def prior_of(cfg: EnvConfig) -> Prior:
    """The prior `cfg.map` names: a registered one, or your maps (`file:<path>`)."""
    return from_file if cfg.map.startswith(FILE_PREFIX) else PRIORS[cfg.map]


def occupancy_prior(cfg: EnvConfig) -> float:
    """Mean fraction of occupied cells under the prior `cfg.map` (planners judge passability
    with it). Prim's maze: ⌈N/2⌉² rooms joined by ⌈N/2⌉² − 1 open walls are free."""
    if cfg.map == "prims":
        rooms = ((cfg.size + 1) // 2) ** 2
        return 1.0 - (2 * rooms - 1) / cfg.size**2
    if cfg.map.startswith(FILE_PREFIX):  # your maps' share of occupied cells
        return float(file_maps(cfg.map, cfg.size).float().mean())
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


def starts_on_free(cfg: EnvConfig) -> bool:
    """Whether the start is drawn among free cells (mazes, your maps: forcing a cell free
    would change the map)."""
    return cfg.map in START_ON_FREE or cfg.map.startswith(FILE_PREFIX)
