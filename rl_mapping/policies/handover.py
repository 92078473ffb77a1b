"""The sweep's first pass of lanes, then the receding-horizon search (`policy=handover`; ours).

Why the two: a lane sweep reads new ground almost every step while its first pass lasts, but
what comes after is a poor use of the steps left (the range sensor's sweep gains 1.7 nats a
step over its first 150 steps and 0.5 over its last 100, on the lanes between, where most of
the ground is read: results/settings/README.md, round seven), while the horizon search is the
other way round: it goes where the most is left to read near it, which early on wanders. So
the sweep flies until its first pass is over (for the local sensor: all its lanes), and the
search takes over from then on, for good.

Both planners keep one failed-move memory (the sweep's, updated every step); the search is run
only once some drone of the batch has handed over, so a batch still on its lanes costs a sweep.
"""

from __future__ import annotations

import torch

from rl_mapping.env.mapping_env import MappingEnv
from rl_mapping.policies.horizon import Horizon
from rl_mapping.policies.planners import require_env
from rl_mapping.policies.sweeps import Sweep


class Handover:
    """`Sweep(carry_on, lane_spacing, skip_nats)` while each episode is on its first pass of
    lanes (`Sweep.in_first_pass`), then `Horizon(horizon, distance_cost, pull, truncate)`.
    `in_first_pass` `[B]` bool (the phase a planner prior can hold, algo.prior_held_on) is
    True until the episode hands over."""

    phase = "in_first_pass"  # the sweep's phase `[B]` bool that the sweep flies

    def __init__(
        self,
        carry_on: bool = True,
        lane_spacing: int | None = None,
        skip_nats: float = 0.0,
        horizon: int = 3,
        distance_cost: float = 0.1,
        pull: str = "richest",
        truncate: bool = False,
    ):
        self.sweep = Sweep(carry_on=carry_on, lane_spacing=lane_spacing, skip_nats=skip_nats)
        self.search = Horizon(horizon, distance_cost, pull, truncate)
        self.bumps = self.sweep.bumps  # the one memory (a DAgger teacher notes moves in it)

    def working_bytes(self, cfg, batch: int) -> int:
        """The search's buffers (the sweep's are small beside them)."""
        return self.search.working_bytes(cfg, batch)

    def reset(self, env: MappingEnv) -> None:
        require_env(env, "handover")
        self.sweep.reset(env)
        self.search.reset(env)
        self.search.use_memory(self.bumps)
        self.searching = torch.zeros(env.num_envs, dtype=torch.bool, device=env.device)

    def __call__(self, env: MappingEnv) -> torch.Tensor:
        actions = self.sweep(env)  # updates the memory, and notes its own move
        self.searching = self.searching | self.hands_over(env)
        # a host sync, in a planner (the env's step has none): skips the search while no
        # episode of the batch needs it
        if bool(self.searching.any()):
            actions = torch.where(self.searching, self.search.plan(env), actions)
            self.bumps.record(env, actions)
        return actions

    def hands_over(self, env: MappingEnv) -> torch.Tensor:
        """`[B]` bool: the episodes whose sweep has left its phase this step (a trial may hand
        over at other times: research/handover_switch.py)."""
        return ~getattr(self.sweep, self.phase)

    @property
    def in_first_pass(self) -> torch.Tensor:
        """`[B]` bool: the episodes the sweep still flies (a planner prior's phase)."""
        return ~self.searching

    in_lanes = in_first_pass  # algo.prior_held_on=lanes reads the same phase
