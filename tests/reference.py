"""A slow, obviously-correct Disaster Mapping env: one map, Python loops over cells, float64.

Written from SPEC.md alone, to check `MappingEnv` step by step on the same maps, poses,
actions and sensor draws.
"""

from __future__ import annotations

import math

MOVES = ((1, 0), (-1, 0), (0, 1), (0, -1), (0, 0), (0, 0))


def cell_entropy(logodds: float) -> float:
    if math.isinf(logodds):
        return 0.0
    # -p ln p - (1-p) ln(1-p) with p = σ(a), a = |l| (H is symmetric): ln p = -ln(1 + e^-a)
    # and ln(1-p) = -a - ln(1 + e^-a), written so that p near 1 loses nothing.
    a = abs(logodds)
    p = 1.0 / (1.0 + math.exp(-a))
    return math.log1p(math.exp(-a)) + (1.0 - p) * a


def prob(logodds: float) -> float:
    if logodds == -math.inf:
        return 0.0
    if logodds == math.inf:
        return 1.0
    return 1.0 / (1.0 + math.exp(-logodds))


class ReferenceEnv:
    def __init__(
        self,
        occupied: list[list[bool]],
        pose: tuple[int, int],
        accuracy: float = 0.8,
        radius: int = 1,
    ):
        self.n = len(occupied)
        self.occupied = occupied
        self.pose = pose
        self.accuracy = accuracy
        self.radius = radius
        self.step_size = math.inf if accuracy == 1 else math.log(accuracy / (1 - accuracy))
        self.logodds = [[0.0] * self.n for _ in range(self.n)]

    def inside(self, r: int, c: int) -> bool:
        return 0 <= r < self.n and 0 <= c < self.n

    def total_entropy(self) -> float:
        return sum(cell_entropy(v) for row in self.logodds for v in row)

    def step(self, action: int, noise: list[float]) -> float:
        before = self.total_entropy()
        dr, dc = MOVES[action]
        r, c = self.pose[0] + dr, self.pose[1] + dc
        if self.inside(r, c) and not self.occupied[r][c]:
            self.pose = (r, c)
        k = 0
        for dr in range(-self.radius, self.radius + 1):
            for dc in range(-self.radius, self.radius + 1):
                r, c = self.pose[0] + dr, self.pose[1] + dc
                u = noise[k]
                k += 1
                if not self.inside(r, c):
                    continue
                right = u < self.accuracy
                says_occupied = self.occupied[r][c] if right else not self.occupied[r][c]
                if not math.isinf(self.logodds[r][c]):
                    self.logodds[r][c] += self.step_size if says_occupied else -self.step_size
        self.logodds[self.pose[0]][self.pose[1]] = -math.inf
        return before - self.total_entropy()
