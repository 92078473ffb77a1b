"""Sensors and their inverse sensor models.

A sensor names the cells it reads from each heading, as offsets from the pose, and, for each
of them, the cells between that must be free for it to be seen (its line of sight). It turns
the true state of the cells seen and this step's uniform noise into the log-odds increment of
each reading (its inverse sensor model). The env applies the Bayes filter l_t = l_{t-1} + Δ
(paper eq. 1, l_0 = 0). Registered by name in `SENSORS` (`env.sensor=<name>`); a new sensor is
a new class here, not an edit of the env.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Protocol

import torch

from rl_mapping.config import EnvConfig
from rl_mapping.names import SENSOR_NAMES, TURNING_SENSORS, check_registry

# Headings are multiples of 30° (the released code's turns), counter-clockwise from east
# (+col); actions 4 and 5 turn by ±30°.
NUM_HEADINGS = 12


def inverse_sensor_logodds(accuracy: float) -> float:
    """Log-odds added by an "occupied" reading of a sensor right with probability `accuracy`.

    log(acc / (1 − acc)) = log(0.8 / 0.2) for the paper's sensor; a "free" reading adds the
    negative. A perfect sensor (acc = 1) gives +inf: a read cell becomes certain.
    """
    if accuracy >= 1.0:
        return math.inf
    return math.log(accuracy / (1.0 - accuracy))


def noisy_reading(
    occupied: torch.Tensor, noise: torch.Tensor, accuracy: float, step: float
) -> torch.Tensor:
    """Each reading right w.p. `accuracy`, else flipped: `[B, K]` bool, `[B, K]` → Δ `[B, K]`."""
    says_occupied = occupied == (noise < accuracy)
    return torch.where(says_occupied, step, -step)


class Sensor(Protocol):
    """What the env needs of a sensor. H = 1 for a sensor that ignores the heading, else
    NUM_HEADINGS; rows of `offsets` shorter than K are padded (`valid` False)."""

    offsets: torch.Tensor  # [H, K, 2] (row, col) offsets of the cells read, (0, 0) first
    valid: torch.Tensor  # [H, K] bool: False marks padding
    blockers: torch.Tensor  # [H, K, L, 2] cells that must be free to see cell k; L may be 0
    reach: int  # largest |offset|: the env pads the map by this much
    accuracy: float  # probability that one reading is right (baselines use it)
    logodds_step: float  # |Δ| of one reading

    def read(self, occupied: torch.Tensor, noise: torch.Tensor) -> torch.Tensor:
        """True state of the K cells `[B, K]` bool and noise `[B, K]` in [0, 1) → Δ `[B, K]`."""
        ...


@dataclass
class LocalSensor:
    """Reads every cell of the (2r+1)² window around the pose, each right with prob `accuracy`.

    Paper: r = 1 (the 3×3 neighbourhood, own cell included) and accuracy 0.8. Window cells off
    the map are read too, but they are known occupied (log-odds +inf), so nothing changes there.
    It sees through buildings and ignores the heading.
    """

    radius: int = 1
    accuracy: float = 0.8
    offsets: torch.Tensor = field(init=False)

    def __post_init__(self) -> None:
        span = torch.arange(-self.radius, self.radius + 1)
        # Row-major window order: reading k of a step uses noise[..., k].
        window = torch.stack(torch.meshgrid(span, span, indexing="ij"), -1).reshape(-1, 2)
        self.offsets = window[None]  # [1, K, 2]
        self.valid = torch.ones(1, len(window), dtype=torch.bool)
        self.blockers = torch.zeros(1, len(window), 0, 2, dtype=torch.long)
        self.reach = self.radius
        self.logodds_step = inverse_sensor_logodds(self.accuracy)

    def read(self, occupied: torch.Tensor, noise: torch.Tensor) -> torch.Tensor:
        return noisy_reading(occupied, noise, self.accuracy, self.logodds_step)


def heading_vector(heading: int) -> tuple[float, float]:
    """Unit (row, col) direction of a heading: 0 = east, 3 = north (rows grow southwards)."""
    angle = 2.0 * math.pi * heading / NUM_HEADINGS
    return -math.sin(angle), math.cos(angle)


def line_of_sight(row: int, col: int) -> list[tuple[int, int]]:
    """Cells strictly between (0, 0) and (row, col) that the segment joining their centres
    passes through, in order from the pose (sampled densely; a segment through a cell corner
    counts both cells beside it, so sight is never granted through a diagonal gap)."""
    return list(_line_of_sight(row, col))


@functools.cache
def _line_of_sight(row: int, col: int) -> tuple[tuple[int, int], ...]:
    steps = 64 * max(abs(row), abs(col), 1)
    cells: dict[tuple[int, int], None] = {}  # insertion-ordered, O(1) membership
    ends = ((0, 0), (row, col))
    for i in range(1, steps):
        s = i / steps
        for r in {math.floor(s * row + 0.5), math.ceil(s * row - 0.5)}:
            for c in {math.floor(s * col + 0.5), math.ceil(s * col - 0.5)}:
                if (r, c) not in ends:
                    cells.setdefault((r, c))
    return tuple(cells)


def fan(max_range: int, fov_degrees: float, heading: int) -> list[tuple[int, int]]:
    """Cells whose centre lies within `max_range` of the pose and within ±fov/2 of the
    heading, the own cell first, then by distance, row and column."""
    dr, dc = heading_vector(heading)
    half = math.radians(fov_degrees) / 2.0
    cells = []
    for r in range(-max_range, max_range + 1):
        for c in range(-max_range, max_range + 1):
            dist = math.hypot(r, c)
            if (r, c) == (0, 0) or dist > max_range + 1e-9:
                continue
            cos = (r * dr + c * dc) / dist
            if math.acos(max(-1.0, min(1.0, cos))) <= half + 1e-9:
                cells.append((r, c))
    return [(0, 0), *sorted(cells, key=lambda rc: (math.hypot(*rc), rc))]


@dataclass
class RangeSensor:
    """A range sensor with a heading: rays over a field of view up to `max_range` cells.

    From heading h it reads the cells of the fan `fan(max_range, fov, h)` that it can see:
    a ray stops at the first occupied cell, so a cell is seen when every cell between
    (`line_of_sight`) is truly free. A seen cell reads "free" before the hit and "occupied"
    at it, each reading wrong with probability 1 − `accuracy` (the per-reading error rate),
    independently, so the inverse model adds ±log(acc / (1 − acc)) as for the local sensor.
    The own cell is in every fan (the env makes it known free).
    """

    max_range: int = 5
    fov: float = 90.0
    accuracy: float = 0.8
    offsets: torch.Tensor = field(init=False)

    def __post_init__(self) -> None:
        fans = [fan(self.max_range, self.fov, h) for h in range(NUM_HEADINGS)]
        sights = [[line_of_sight(r, c) for r, c in cells] for cells in fans]
        K = max(len(cells) for cells in fans)
        L = max(len(s) for cells in sights for s in cells)
        # Padding is the own cell, which is always free: it never blocks and is never new.
        self.offsets = torch.zeros(NUM_HEADINGS, K, 2, dtype=torch.long)
        self.valid = torch.zeros(NUM_HEADINGS, K, dtype=torch.bool)
        self.blockers = torch.zeros(NUM_HEADINGS, K, L, 2, dtype=torch.long)
        for h, (cells, sight) in enumerate(zip(fans, sights, strict=True)):
            self.offsets[h, : len(cells)] = torch.tensor(cells)
            self.valid[h, : len(cells)] = True
            for k, between in enumerate(sight):
                if between:
                    self.blockers[h, k, : len(between)] = torch.tensor(between)
        self.reach = self.max_range
        self.logodds_step = inverse_sensor_logodds(self.accuracy)

    def read(self, occupied: torch.Tensor, noise: torch.Tensor) -> torch.Tensor:
        return noisy_reading(occupied, noise, self.accuracy, self.logodds_step)


def local(cfg: EnvConfig) -> LocalSensor:
    return LocalSensor(cfg.sensor_radius, cfg.sensor_accuracy)


def range_sensor(cfg: EnvConfig) -> RangeSensor:
    return RangeSensor(cfg.sensor_range, cfg.sensor_fov, cfg.sensor_accuracy)


SENSORS: dict[str, Callable[[EnvConfig], Sensor]] = {"local": local, "range": range_sensor}
check_registry("sensors.SENSORS", SENSORS, SENSOR_NAMES)

# Sensors whose reading depends on the heading: they need the turn actions (env.num_actions=6).
TURNING = set(TURNING_SENSORS)
