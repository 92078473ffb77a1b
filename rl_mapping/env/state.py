"""The env's state as one record, and the padded grid it lives on.

`MappingEnv` holds an `EnvState`: every per-episode tensor of the batch, set in one place
(`reset`), saved and restored as one (`state_dict` / `load_state_dicts`, for exact resume).
Grids are padded by `pad` cells on each side (side P = N + 2·pad) and flattened to P² cells.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any, Generic, TypeVar, overload

import torch

T = TypeVar("T")


@dataclass(frozen=True)
class Grid:
    """An N×N map padded by `pad` cells on each side, stored flat: P² cells, P = N + 2·pad."""

    size: int
    pad: int

    @property
    def side(self) -> int:
        return self.size + 2 * self.pad

    def interior(self, grid: torch.Tensor) -> torch.Tensor:
        """`[B, ..., P²]` padded grid → `[B, ..., N, N]` view of the map's cells."""
        P, p, N = self.side, self.pad, self.size
        return grid.unflatten(-1, (P, P))[..., p : p + N, p : p + N]

    def pose(self, cell: torch.Tensor) -> torch.Tensor:
        """Flat padded cells `[R]` long → map (row, col) `[R, 2]` long."""
        return torch.stack([cell // self.side, cell % self.side], -1) - self.pad

    def window_tables(self) -> tuple[torch.Tensor, torch.Tensor]:
        """Tables that turn a drone's cell into the padded cells of its centred window in
        three indexing ops (`Observer`): (`start` `[P²]`, `cells` `[(3N−2)²]`) long.

        Window cell (i, j) of a drone at map cell (r, c) shows map cell (r + i − (N−1),
        c + j − (N−1)). `cells` holds, for every u, v in [0, 3N−2), the padded index of map
        cell (u − (N−1), v − (N−1)), or 0 where that lies off the map: cell 0, a corner of
        the border, shows the outside in every grid the env keeps (a reading leaves it known
        occupied, and a failed move only marks the border's sides). The window of
        the drone at (r, c) is then the (2N−1)² block of `cells` whose corner is (r, c),
        which starts at flat index `start[cell]` = r·(3N−2) + c.
        """
        N, P, p = self.size, self.side, self.pad
        span = 3 * N - 2
        row = torch.arange(span) - (N - 1)  # map row (or column) of table row u
        inside = (row >= 0) & (row < N)
        padded = row + p
        cells = torch.where(
            inside[:, None] & inside[None, :], padded[:, None] * P + padded[None, :], 0
        ).reshape(-1)
        pose = self.every_pose()
        return pose[:, 0] * span + pose[:, 1], cells

    def every_pose(self) -> torch.Tensor:
        """The map (row, col) of every padded cell `[P², 2]` long, border cells clamped onto
        the map (no drone stands there: a lookup table indexed by a drone's cell needs one)."""
        return self.pose(torch.arange(self.side**2)).clamp(0, self.size - 1)


class StateField(Generic[T]):
    """`env.<name>` reads and writes `env.state.<name>` (None before the first reset).

    Declared once per EnvState field in the env's class body, so type checkers see them."""

    def __set_name__(self, owner: type, name: str) -> None:
        self.name = name

    @overload
    def __get__(self, env: None, owner: type) -> StateField[T]: ...
    @overload
    def __get__(self, env: Any, owner: type) -> T: ...
    def __get__(self, env, owner=None):
        if env is None:
            return self
        return None if env.state is None else getattr(env.state, self.name)

    def __set__(self, env: Any, value: T) -> None:
        setattr(env.state, self.name, value)


@dataclass
class EnvState:
    """B episodes mid-way. Per episode `[B, …]`, per drone `[B·D]`; `t` is shared (lock-step)."""

    occupied: torch.Tensor  # [B, P²] bool: the true maps (the border occupied)
    logodds: torch.Tensor  # [B, P²] float32: the belief (paper eq. 1), −inf known free
    features: torch.Tensor  # [B, 2, P²]: scaled probability and entropy, kept with logodds
    was_read: torch.Tensor  # [B, P²] bool: cells read at least once (coverage)
    bumped: torch.Tensor  # [B, P²] bool: cells a move of this episode failed to enter
    sensor_noise: torch.Tensor  # [B, T, D, K]: each reading's uniform draw
    policy_noise: torch.Tensor  # [B, T, D]: each step's draw for a stochastic policy
    cell: torch.Tensor  # [B·D] long: each drone's flat padded cell
    heading: torch.Tensor  # [B·D] long: each drone's heading, a multiple of 30°
    episodes: torch.Tensor  # [B] long, on the CPU: the episode ids
    seeds: torch.Tensor  # [B] long, on the CPU: each episode's run seed
    t: int  # steps taken this episode

    PER_DRONE = ("cell", "heading")
    ON_CPU = ("episodes", "seeds")

    @classmethod
    def check_fields(cls, owner: type) -> None:
        """`owner` declares a StateField for each field, in order (a new field, or a typo)."""
        declared = [n for n, v in vars(owner).items() if isinstance(v, StateField)]
        if declared != [f.name for f in dataclasses.fields(cls)]:
            raise TypeError(f"{owner.__name__}'s state fields {declared} differ from EnvState's")

    def part(self, envs: slice, drones: int) -> dict:
        """Episodes `envs` as a dict of CPU tensors (a checkpoint's "env" entry)."""
        rows = slice(
            None if envs.start is None else envs.start * drones,
            None if envs.stop is None else envs.stop * drones,
        )
        part: dict = {"t": self.t}
        for f in dataclasses.fields(self):
            if f.name != "t":
                value = getattr(self, f.name)
                part[f.name] = value[rows if f.name in self.PER_DRONE else envs].cpu().clone()
        return part

    @classmethod
    def joined(cls, parts: list[dict], device: torch.device) -> EnvState:
        """The batch made of `part`s of consecutive env ranges, on `device`."""
        if len({part["t"] for part in parts}) != 1:
            raise ValueError("env states saved at different steps cannot be joined")
        names = [f.name for f in dataclasses.fields(cls) if f.name != "t"]
        values = {}
        for name in names:
            if name == "bumped" and "bumped" not in parts[0]:  # saved before it existed
                values[name] = torch.zeros_like(torch.cat([p["was_read"] for p in parts]))
            else:
                values[name] = torch.cat([part[name] for part in parts])
            if name not in cls.ON_CPU:
                values[name] = values[name].to(device)
        return cls(**values, t=parts[0]["t"])
