"""The registries' names and the small facts about them every layer checks against: the
very bottom of the package (it imports nothing, config.py imports it). Each registry checks at
import that its keys are exactly these (`check_registry`): a new map prior, sensor, net or
policy is added there and named here.
"""

from __future__ import annotations

PRIOR_NAMES = ("bernoulli", "prims")  # maps.PRIORS
SENSOR_NAMES = ("local", "range")  # sensors.SENSORS
TURNING_SENSORS = ("range",)  # sensors with a heading (they need the turn actions)
ARCH_NAMES = ("egocentric", "cnn_released", "mlp", "cnn", "resnet", "resnet32")  # nets.ARCHS
POLICY_NAMES = (  # policies.POLICIES
    "myopic",
    "infogain",
    "random",
    "frontier_classic",
    "frontier",
    "sweep",
    "horizon",
    "handover",
    "oracle_sweep",
    "sweep_replan",
    "oracle_sweep_replan",
)


# What hand-made policies need of the env (the others run with any sensor and drones); a
# sweep splits its lanes between drones for the local sensor only (sweeps.team_lanes).
ONE_DRONE = ("horizon", "handover", "sweep_replan", "oracle_sweep_replan")
LOCAL_SENSOR = ("infogain", "sweep_replan", "oracle_sweep_replan")


def policy_env_problem(name: str, num_agents: int, sensor: str) -> str | None:
    """Why policy `name` cannot run with `num_agents` drones and `sensor` (None: it can)."""
    if name in ONE_DRONE and num_agents != 1:
        return f"policy {name} plans for one drone: got env.num_agents={num_agents}"
    local_only = LOCAL_SENSOR + (("sweep", "oracle_sweep") if num_agents > 1 else ())
    if name in local_only and sensor != "local":
        return f"policy {name} needs env.sensor=local here, not {sensor!r}"
    return None


def check_registry(registry: str, keys, names: tuple[str, ...]) -> None:
    """Refuse, at import, a registry whose keys are not the names config.py checks against."""
    if tuple(keys) != names:
        raise RuntimeError(
            f"{registry} has {sorted(keys)} but rl_mapping/names.py names {sorted(names)}: "
            "add the new entry's name there too"
        )


OBSERVATIONS = ("window", "multiscale")  # env.observation
# algo.prior_held_on: the phases of a sweep prior where κ is algo.prior_weight_lanes
# (Sweep.in_lanes, Sweep.in_first_pass)
PRIOR_HELD_ON = ("lanes", "first_pass")


def parse_levels(levels: str) -> tuple[tuple[int, int], ...]:
    """`env.levels` "15x1,7x7" → ((15, 1), (7, 7)): each level a side × scale, i.e. the centred
    side·scale cells averaged in scale×scale blocks to side×side. Malformed: ValueError."""
    parsed = []
    for level in levels.replace(" ", "").split(","):
        side, _, scale = level.partition("x")
        if not (side.isdigit() and scale.isdigit() and int(side) >= 1 and int(scale) >= 1):
            raise ValueError(f"{level!r} is not <side>x<scale> with integers >= 1")
        parsed.append((int(side), int(scale)))
    return tuple(parsed)
