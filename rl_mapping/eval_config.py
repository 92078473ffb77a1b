"""Typed configs of evaluate.py: the policy evaluated, the held-out maps, the GIF.

Validated like config.py's (each `__post_init__` names the key, the value and what is allowed);
the env is config.py's EnvConfig, the same as training's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields

from rl_mapping.config import EnvConfig, check, check_choice, check_device
from rl_mapping.names import POLICY_NAMES, policy_env_problem

# The horizon planner's terminal pulls (policy.pull; rl_mapping.policies.horizon): towards the
# nearest cell still worth a visit, or the richest window of entropy still worth reading.
PULLS = ("nearest", "richest")
# The options of the `policy` group each policy reads (rl_mapping.policies.registry builds it
# from them); one set away from its default on a policy that does not read it is refused.
SEARCH_OPTIONS = ("horizon", "distance_cost", "pull", "truncate")
SWEEP_OPTIONS = ("carry_on", "lane_spacing", "skip_nats")
HANDOVER_OPTIONS = (*SWEEP_OPTIONS, *SEARCH_OPTIONS)  # the sweep's, then the search's
LANE_POINTERS = ("sweep", "oracle_sweep", "handover")  # the sweeps that keep a lane pointer
POLICY_OPTIONS: dict[str, tuple[str, ...]] = {
    "frontier": ("utility", "distance_cost", "claim_radius"),
    "sweep": SWEEP_OPTIONS,
    "oracle_sweep": SWEEP_OPTIONS,
    "horizon": SEARCH_OPTIONS,
    "handover": HANDOVER_OPTIONS,
    "checkpoint": ("path", "greedy", "temperature", "search_weight", "search_weight_final"),
    "python": ("target",),
}
# Policies that are not in the registry: a trained net, and your own (policies.custom).
OUTSIDE_REGISTRY = ("checkpoint", "python")
# Options of every hand-made policy (registry.make_policy) and of every agent.
HAND_MADE_OPTIONS = ("mistakes",)
AGENT_OPTIONS = ("transfer",)
# The largest search weight β whose planner scores stay finite in float32: β × SCORE_FLOOR
# (−50 nats, rl_mapping.policies.horizon) ≥ −float32 max / 2, leaving room for the logits.
FLOAT32_MAX = 3.4028234663852886e38
MAX_SEARCH_WEIGHT = FLOAT32_MAX / 2 / 50.0


def options_read(cfg: PolicyConfig) -> tuple[str, ...]:
    """The options `cfg`'s policy reads: its own, the search's when an agent searches."""
    own = POLICY_OPTIONS.get(cfg.name, ())
    if cfg.name == "checkpoint":
        return (*own, *AGENT_OPTIONS, *(SEARCH_OPTIONS if cfg.search_weight > 0 else ()))
    if cfg.name == "python":  # your own: built from its target alone
        return own
    return (*own, *HAND_MADE_OPTIONS)


@dataclass
class PolicyConfig:
    name: str = "myopic"  # a policy of rl_mapping.policies.registry.POLICIES, or "checkpoint"
    path: str | None = None  # checkpoint file or run dir, for name=checkpoint
    target: str | None = None  # name=python: your policy, "file.py:Name" or "module:Name"
    greedy: bool = False  # agents: argmax instead of sampling from π (the paper samples)
    # agents: sample from softmax(logits / temperature); 1 is π itself, greedy its limit at 0
    temperature: float = 1.0
    # agents: plan ahead, acting on logits / temperature + search_weight × the horizon
    # planner's score of each move (policy.horizon, policy.distance_cost); 0: the net alone
    search_weight: float = 0.0
    # agents' search: β at the episode's last step, linear in t from search_weight at the first
    # (None: search_weight throughout)
    search_weight_final: float | None = None
    transfer: bool = False  # agents: allow an env other than the training one (same shapes)
    utility: str = "gain"  # frontier: best expected "gain" − distance, or the "nearest" new cell
    horizon: int = 3  # horizon: length of the move sequences scored
    distance_cost: float = 0.1  # frontier (gain), horizon: nats per step to reach new ground
    # horizon, agents' search: the terminal pull, towards the "nearest" cell still worth a visit
    # or the "richest" window of entropy still worth reading (less distance_cost a step to it)
    pull: str = "nearest"
    truncate: bool = False  # horizon, agents' search: the last H − 1 steps plan the moves left
    # frontier, several drones: cells within this of a target taken are worth 0 to the others
    claim_radius: int = 2
    carry_on: bool = False  # sweeps: past lane cells a detour skipped (planners.Sweep)
    # sweeps: lanes this many cells apart (null: the sensor's, 2r + 1 local, reach + 1 range)
    lane_spacing: int | None = None
    # sweeps: a lane cell whose view (what the sensor covers from it, blind to buildings)
    # holds fewer nats than this is skipped (0: none; ours)
    skip_nats: float = 0.0
    mistakes: float = 0.0  # hand-made policies: this share of moves made at random (policies)

    def __post_init__(self) -> None:
        check_choice("policy.name", self.name, [*POLICY_NAMES, *OUTSIDE_REGISTRY])
        if self.name == "python":
            check(bool(self.target), "policy.target", self.target, "file.py:Name or module:Name")
        check_choice("policy.utility", self.utility, ["nearest", "gain"])
        check(1 <= self.horizon <= 5, "policy.horizon", self.horizon, "an integer in [1, 5]")
        check_choice("policy.pull", self.pull, list(PULLS))
        check(
            self.pull == "nearest" or self.distance_cost > 0,
            "policy.distance_cost",
            self.distance_cost,
            "a number > 0 with policy.pull=richest (its cost a step to the target)",
        )
        check(
            0 <= self.distance_cost < math.inf,
            "policy.distance_cost",
            self.distance_cost,
            "a finite number >= 0",
        )
        claim = self.claim_radius
        check(0 <= claim <= 64, "policy.claim_radius", claim, "an integer in [0, 64]")
        spacing = self.lane_spacing
        check(
            spacing is None or (1 <= spacing <= 64 and self.name in LANE_POINTERS),
            "policy.lane_spacing",
            spacing,
            f"null, or an integer in [1, 64] with policy={' or '.join(LANE_POINTERS)}",
        )
        skip, why = self.skip_nats, "a finite number >= 0"
        check(0 <= skip < math.inf, "policy.skip_nats", skip, why)
        check(0 <= self.mistakes <= 1, "policy.mistakes", self.mistakes, "a number in [0, 1]")
        check(
            not self.carry_on or self.name in LANE_POINTERS,
            "policy.carry_on",
            self.carry_on,
            f"false except with policy={' or '.join(LANE_POINTERS)} (a lane pointer's option)",
        )
        check(
            self.mistakes == 0 or self.name != "checkpoint",
            "policy.mistakes",
            self.mistakes,
            "0 with policy=checkpoint (a hand-made policy's option)",
        )
        check(
            0 < self.temperature < math.inf,
            "policy.temperature",
            self.temperature,
            "a finite number > 0 (policy.greedy=true is its limit at 0)",
        )
        check(
            self.temperature == 1 or (self.name == "checkpoint" and not self.greedy),
            "policy.temperature",
            self.temperature,
            "1 unless policy=checkpoint samples (not with policy.greedy=true)",
        )
        check(
            0 <= self.search_weight <= MAX_SEARCH_WEIGHT,
            "policy.search_weight",
            self.search_weight,
            f"a number in [0, {MAX_SEARCH_WEIGHT:.3g}] (0: no search; the bound keeps β × the "
            "planner's scores finite in float32, and any β far above the logits acts as the "
            "planner)",
        )
        check(
            self.search_weight == 0 or self.name == "checkpoint",
            "policy.search_weight",
            self.search_weight,
            "0 unless policy=checkpoint (a trained net's search; policy=horizon is the planner)",
        )
        final = self.search_weight_final
        check(
            final is None or (self.search_weight > 0 and 0 <= final <= MAX_SEARCH_WEIGHT),
            "policy.search_weight_final",
            final,
            f"null, or a number in [0, {MAX_SEARCH_WEIGHT:.3g}] with policy.search_weight > 0 "
            "(the search's β at t = T)",
        )
        if self.name == "checkpoint":
            check(bool(self.path), "policy.path", self.path, "a checkpoint file or run dir")
        self.check_read()

    def check_read(self) -> None:
        """Refuse an option set away from its default that this policy never reads (it would
        be recorded in eval.json as if it applied)."""
        read = options_read(self)
        for f in fields(PolicyConfig):
            if f.name == "name" or f.name in read:
                continue
            value, base = getattr(self, f.name), f.default
            if value != base:
                reads = ", ".join(f"policy.{k}" for k in read) or "none of the options"
                search = (
                    "; an agent reads the search options only with policy.search_weight > 0"
                    if self.name == "checkpoint" and f.name in SEARCH_OPTIONS
                    else ""
                )
                check(
                    False,
                    f"policy.{f.name}",
                    value,
                    f"{base!r} with policy={self.name}, which reads {reads}{search}",
                )


# An agent's search settings in evaluate.py's order; the timing options (after the first)
# name a search only where it sets them, so records named by the first three keep their name.
SEARCH_KEYS = (
    "search_weight",
    "search_weight_final",
    "horizon",
    "distance_cost",
    "pull",
    "truncate",
)


def search_settings(cfg: PolicyConfig) -> dict[str, object]:
    """The settings that name an agent's search in its records: the weight, the horizon and
    the distance cost, and any timing option `cfg` sets away from its default."""
    default = PolicyConfig()
    always = ("search_weight", "horizon", "distance_cost")
    return {
        k: getattr(cfg, k)
        for k in SEARCH_KEYS
        if k in always or getattr(cfg, k) != getattr(default, k)
    }


def search_overrides(cfg: PolicyConfig) -> str:
    """evaluate.py's overrides of `cfg`'s search, e.g. policy.search_weight=2 policy.horizon=4 …"""

    def text(value: object) -> str:
        if isinstance(value, bool):
            return str(value).lower()
        return f"{value:g}" if isinstance(value, float) else str(value)

    return " ".join(f"policy.{k}={text(v)}" for k, v in search_settings(cfg).items())


@dataclass
class EvalConfig:
    episodes: int = 1_000  # held-out maps
    seed: int = 0
    batch_size: int = 1_000  # envs stepped together; results do not depend on it
    device: str = "auto"  # auto: CUDA when present
    progress: bool = True

    def __post_init__(self) -> None:
        check_device(self.device, "eval.device")
        check(
            1 <= self.episodes <= 2**31, "eval.episodes", self.episodes, "an integer in [1, 2**31]"
        )
        check(self.batch_size >= 1, "eval.batch_size", self.batch_size, "an integer >= 1")
        check(0 <= self.seed < 2**30, "eval.seed", self.seed, "an integer in [0, 2**30)")


@dataclass
class RenderConfig:
    """evaluate.py render.gif=<path>: an annotated GIF of held-out map `render.episode`."""

    gif: str | None = None
    episode: int = 0  # index of the held-out map (as in eval.json's returns)

    def __post_init__(self) -> None:
        check(0 <= self.episode < 2**31, "render.episode", self.episode, "an integer in [0, 2**31)")
        if self.gif is not None:
            check(self.gif.endswith(".gif"), "render.gif", self.gif, "a path ending in .gif")


@dataclass
class EvalApp:
    env: EnvConfig = field(default_factory=EnvConfig)
    policy: PolicyConfig = field(default_factory=PolicyConfig)
    eval: EvalConfig = field(default_factory=EvalConfig)
    render: RenderConfig = field(default_factory=RenderConfig)
    threads: int = 0  # torch CPU threads (0: torch's default, one per core)

    def __post_init__(self) -> None:
        check(self.threads >= 0, "threads", self.threads, "an integer >= 0 (0: torch's default)")
        if self.policy.name not in OUTSIDE_REGISTRY:
            problem = policy_env_problem(self.policy.name, self.env.num_agents, self.env.sensor)
            check(problem is None, "policy", self.policy.name, f"{problem}")
