"""Every policy by name: `evaluate.py policy=<name>`.

A policy is a callable `(env) -> actions [B·D]`; one with memory also has `reset(env)`, which
the harness calls after every `env.reset` (rl_mapping.policies.evaluation). `POLICIES` maps a
name to a factory taking the `policy` config group, so that each evaluation gets fresh state.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import torch

from rl_mapping.eval_config import HANDOVER_OPTIONS
from rl_mapping.names import POLICY_NAMES, check_registry
from rl_mapping.policies import baselines
from rl_mapping.policies.handover import Handover
from rl_mapping.policies.horizon import Horizon
from rl_mapping.policies.planners import Frontier
from rl_mapping.policies.sweeps import Sweep

POLICIES: dict[str, Callable[[Any], baselines.Policy]] = {
    "myopic": lambda cfg: baselines.myopic,  # cfg: a PolicyConfig, or None
    "infogain": lambda cfg: baselines.infogain,
    "random": lambda cfg: baselines.random,
    "frontier_classic": lambda cfg: baselines.frontier,
    "frontier": lambda cfg: Frontier(**options(cfg, "utility", "distance_cost", "claim_radius")),
    "sweep": lambda cfg: Sweep(**options(cfg, "carry_on", "lane_spacing", "skip_nats")),
    "horizon": lambda cfg: Horizon(**options(cfg, "horizon", "distance_cost", "pull", "truncate")),
    "handover": lambda cfg: Handover(**options(cfg, *HANDOVER_OPTIONS)),
    "oracle_sweep": lambda cfg: Sweep(
        oracle=True, **options(cfg, "carry_on", "lane_spacing", "skip_nats")
    ),
    "sweep_replan": lambda cfg: Sweep(replan=True),
    "oracle_sweep_replan": lambda cfg: Sweep(oracle=True, replan=True),
}
check_registry("policies.POLICIES", POLICIES, POLICY_NAMES)
# Policies that read the true map: labelled as oracles wherever they appear.
ORACLES = {"oracle_sweep", "oracle_sweep_replan"}


def options(cfg: Any, *keys: str) -> dict[str, Any]:
    """The `policy` group's values of `keys` (None: none, so the policy's own defaults)."""
    return {} if cfg is None else {key: getattr(cfg, key) for key in keys}


def make_policy(name: str, cfg: Any = None) -> baselines.Policy:
    """A fresh policy `name` configured by `cfg` (a PolicyConfig; None: the defaults)."""
    if name not in POLICIES:
        raise ValueError(f"policy {name!r} is not registered: choose one of {sorted(POLICIES)}")
    policy = POLICIES[name](cfg)
    share = getattr(cfg, "mistakes", 0.0)  # None (the defaults) has none
    return Mistaken(policy, share) if share > 0 else policy


class Mistaken:
    """`policy` with a share of its moves replaced by a uniformly random one (ours;
    `policy.mistakes`): how much a planner loses to a student's errors. One uniform u of the
    episode's own stream (env.action_noise) per drone and step: u < share makes a mistake, the
    move int(4u / share); so the draws do not depend on the batch. A policy with collision
    memory remembers the move actually made (as a DAgger teacher does)."""

    def __init__(self, policy: baselines.Policy, share: float):
        self.policy, self.share = policy, share
        self.memory = getattr(policy, "bumps", None)

    def working_bytes(self, cfg, batch: int) -> int:
        working = getattr(self.policy, "working_bytes", None)
        return working(cfg, batch) if working is not None else 0

    def reset(self, env) -> None:
        reset = getattr(self.policy, "reset", None)
        if reset is not None:
            reset(env)

    def __call__(self, env):
        actions = self.policy(env)
        u = env.action_noise()
        wrong = (u / self.share * 4).long().clamp_(max=3)
        actions = torch.where(u < self.share, wrong, actions)
        if self.memory is not None:
            self.memory.record(env, actions)
        return actions
