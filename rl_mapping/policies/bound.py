"""An analytic upper bound on the expected return: the ceiling above every policy.

In T steps a drone lands on at most T cells, each of which then drops all its entropy, at
most ln 2 (the start cell counts only if it is landed on again). Each step also reads at most
|W| − 1 other cells (the 3×3 window less the own cell: 8T readings in all). A cell read k
times and never landed on drops `planners.expected_drop(k)` in expectation, from log-odds 0
with the prior's chance of a building. Those drops have diminishing returns (concave in k), so
the best use of R readings over M cells spreads them evenly. The bound is the best split:
    max over v ≤ min(T, N²) of  v·ln 2 + (best spread of (|W| − 1)·T readings over N² − v cells).
It ignores geometry (readings need the drone nearby, buildings cannot be landed on), so it
is loose, but no policy, however it plans, can expect more.
"""

from __future__ import annotations

import math

import torch

from rl_mapping.config import EnvConfig
from rl_mapping.env.maps import occupancy_prior
from rl_mapping.env.sensors import inverse_sensor_logodds
from rl_mapping.policies.planners import expected_drop

MAX_READS = 60  # drops are tabulated up to here (binomial weights stay finite)


def read_drops(cfg: EnvConfig, max_reads: int) -> list[float]:
    """Expected entropy drop (nats) of a cell of the initial belief read k = 0..max_reads
    times, the readings drawn under the prior's occupancy."""
    step = inverse_sensor_logodds(cfg.sensor_accuracy)
    zero = torch.zeros(1, dtype=torch.float64)
    p = torch.tensor([occupancy_prior(cfg)], dtype=torch.float64)
    return [
        float(expected_drop(zero, k, step, cfg.sensor_accuracy, p)[0]) for k in range(max_reads + 1)
    ]


def spread(drops: list[float], reads: int, cells: int) -> float:
    """Best total drop of `reads` readings over `cells` cells with per-cell drops `drops[k]`
    (concave): each cell gets ⌊reads/cells⌋ or one more."""
    if cells <= 0:
        return 0.0
    each, extra = divmod(reads, cells)

    def drop(k: int) -> float:  # past the table a cell can still drop at most ln 2
        return drops[k] if k < len(drops) else math.log(2)

    return (cells - extra) * drop(each) + extra * drop(each + 1)


def upper_bound(cfg: EnvConfig | None = None) -> float:
    """Upper bound on E[return] (nats) for one drone with the local sensor (module doc)."""
    cfg = cfg or EnvConfig()
    if cfg.sensor != "local" or cfg.num_agents != 1:
        raise ValueError("the bound is worked out for one drone with env.sensor=local")
    T, cells = cfg.episode_length, cfg.size**2
    others = (2 * cfg.sensor_radius + 1) ** 2 - 1
    reads = others * T
    drops = read_drops(cfg, min(reads, MAX_READS))
    marginal = [b - a for a, b in zip(drops, drops[1:], strict=False)]
    if any(m2 > m1 + 1e-12 for m1, m2 in zip(marginal, marginal[1:], strict=False)):
        raise ValueError("read drops are not concave for this sensor: an even spread is no bound")
    best = 0.0
    for visits in range(min(T, cells) + 1):
        best = max(best, visits * math.log(2) + spread(drops, reads, cells - visits))
    return best


if __name__ == "__main__":
    print(f"upper bound on the expected return (paper env): {upper_bound():.2f} nats")
