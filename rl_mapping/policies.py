"""Every policy by name: `evaluate.py policy=<name>`.

A policy is a callable `(env) -> actions [B·D]`; one with memory also has `reset(env)`, which
the harness calls after every `env.reset` (rl_mapping.evaluation). `POLICIES` maps a name to
a factory taking the `policy` config group, so that each evaluation gets fresh state.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from rl_mapping import baselines
from rl_mapping.planners import Frontier, Horizon, Sweep

POLICIES: dict[str, Callable[[Any], baselines.Policy]] = {
    "myopic": lambda cfg: baselines.myopic,
    "infogain": lambda cfg: baselines.infogain,
    "random": lambda cfg: baselines.random,
    "frontier_classic": lambda cfg: baselines.frontier,
    "frontier": lambda cfg: Frontier(cfg.utility, cfg.distance_cost),
    "sweep": lambda cfg: Sweep(),
    "horizon": lambda cfg: Horizon(cfg.horizon, cfg.distance_cost),
    "oracle_sweep": lambda cfg: Sweep(oracle=True),
}
# Policies that read the true map: labelled as oracles wherever they appear.
ORACLES = {"oracle_sweep"}


def make_policy(name: str, cfg: Any = None) -> baselines.Policy:
    """A fresh policy `name` configured by `cfg` (a PolicyConfig; None: its defaults)."""
    if cfg is None:
        from rl_mapping.config import PolicyConfig

        cfg = PolicyConfig(name=name)
    return POLICIES[name](cfg)
