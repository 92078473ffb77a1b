"""Sensors and their inverse sensor models.

A sensor names the cells it reads, as offsets from the pose, and turns the true state of those
cells and this step's uniform noise into the log-odds increment of each reading (its inverse
sensor model). The env applies the Bayes filter l_t = l_{t-1} + Δ (paper eq. 1, l_0 = 0).
The offsets must include (0, 0), the own cell. Registered by name in `SENSORS`
(`env.sensor=<name>`); a new sensor is a new class here, not an edit of the env.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Protocol

import torch

if TYPE_CHECKING:
    from rl_mapping.config import EnvConfig


def inverse_sensor_logodds(accuracy: float) -> float:
    """Log-odds added by an "occupied" reading of a sensor right with probability `accuracy`.

    log(acc / (1 − acc)) = log(0.8 / 0.2) for the paper's sensor; a "free" reading adds the
    negative. A perfect sensor (acc = 1) gives +inf: a read cell becomes certain.
    """
    if accuracy >= 1.0:
        return math.inf
    return math.log(accuracy / (1.0 - accuracy))


class Sensor(Protocol):
    offsets: torch.Tensor  # [K, 2] (row, col) offsets of the cells read, (0, 0) among them
    reach: int  # largest |offset|: the env pads the map by this much

    def read(self, occupied: torch.Tensor, noise: torch.Tensor) -> torch.Tensor:
        """True state of the K cells `[B, K]` bool and noise `[B, K]` in [0, 1) → Δ `[B, K]`."""
        ...


@dataclass
class LocalSensor:
    """Reads every cell of the (2r+1)² window around the pose, each right with prob `accuracy`.

    Paper: r = 1 (the 3×3 neighbourhood, own cell included) and accuracy 0.8. Window cells off
    the map are read too, but they are known occupied (log-odds +inf), so nothing changes there.
    """

    radius: int = 1
    accuracy: float = 0.8
    offsets: torch.Tensor = field(init=False)

    def __post_init__(self) -> None:
        span = torch.arange(-self.radius, self.radius + 1)
        # Row-major window order: reading k of a step uses noise[:, k].
        self.offsets = torch.stack(torch.meshgrid(span, span, indexing="ij"), -1).reshape(-1, 2)
        self.reach = self.radius
        self.logodds_step = inverse_sensor_logodds(self.accuracy)

    def read(self, occupied: torch.Tensor, noise: torch.Tensor) -> torch.Tensor:
        says_occupied = occupied == (noise < self.accuracy)  # right w.p. accuracy, else flipped
        return torch.where(says_occupied, self.logodds_step, -self.logodds_step)


def local(cfg: EnvConfig) -> LocalSensor:
    return LocalSensor(cfg.sensor_radius, cfg.sensor_accuracy)


SENSORS: dict[str, Callable[[EnvConfig], Sensor]] = {"local": local}
