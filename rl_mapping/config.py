"""Typed configs: one dataclass per yaml group, validated at start-up.

Hydra composes `conf/*.yaml`; `compose.validate(cfg, Schema)` merges the result into the schema,
so an unknown key or a wrong type fails with the key's full name, and each dataclass's
`__post_init__` checks ranges, naming the key, the value and what is allowed. It imports only
names.py (the registries' names), and every module may import it.
"""

from __future__ import annotations

import math
import re
from dataclasses import asdict, dataclass, field, fields
from typing import Any

from rl_mapping.names import (
    ARCH_NAMES,
    OBSERVATIONS,
    POLICY_NAMES,
    PRIOR_HELD_ON,
    PRIOR_NAMES,
    SENSOR_NAMES,
    TURNING_SENSORS,
    parse_levels,
    policy_env_problem,
)


class ConfigError(ValueError):
    """A config value that is not allowed; the message names the key."""


MAX_SIZE = 512  # env.size: the observation alone is (2N − 1)² cells per drone
MAX_SENSOR_RANGE = 32  # env.sensor_range of the range sensor


def check(ok: bool, key: str, value: Any, allowed: str) -> None:
    if not ok:
        raise ConfigError(f"{key}={value!r} is not allowed: {allowed}")


def check_choice(key: str, value: str, choices: dict | list | tuple) -> None:
    check(value in choices, key, value, f"choose one of {sorted(choices)}")


def check_levels(levels: str, window: int) -> None:
    """env.levels: comma-separated "<side>x<scale>" squares, each centred in the window
    (side·scale odd) and inside it (side·scale <= 2N − 1)."""
    allowed = f'"<side>x<scale>,..." (e.g. "15x1,7x7"), each side·scale odd and <= {window}'
    try:
        spans = [side * scale for side, scale in parse_levels(levels)]
    except ValueError:
        spans = [0]
    check(all(s % 2 == 1 and s <= window for s in spans), "env.levels", levels, allowed)


@dataclass
class EnvConfig:
    """The Disaster Mapping environment (paper defaults, SPEC.md)."""

    size: int = 25  # N: the map is N×N
    map: str = "bernoulli"  # map prior, from rl_mapping.env.maps.PRIORS
    prior: float = 0.1  # occupancy probability of each cell (bernoulli prior)
    sensor: str = "local"  # from rl_mapping.env.sensors.SENSORS
    sensor_radius: int = 1  # local sensor: reads the (2r+1)² window around the pose
    sensor_accuracy: float = 0.8  # probability that a reading is right
    sensor_range: int = 5  # range sensor: rays reach this many cells ...
    sensor_fov: float = 90.0  # ... over this field of view, in degrees, about the heading
    episode_length: int = 300  # T: every episode is exactly T steps
    num_actions: int = 4  # 4 moves (paper) or 6: + turn left/right by 30° and read again
    num_agents: int = 1  # drones sharing the map and the belief (1: the paper)
    # An observation channel of the time left, 1 − 2t/T everywhere (ours; the paper's V cannot
    # tell step 10 from step 290 although the return left differs by ~100×).
    time_channel: bool = False
    # An observation channel of the failed-move memory (ours): +1 on every cell a move of this
    # episode failed to enter (a building, for certain: the belief does not hold it), else −1.
    bump_channel: bool = False
    # An observation channel of the cells a drone has stood on after a step this episode (ours):
    # +1, else −1. They are the belief's known-free cells (log-odds −inf), which the scaled
    # probability cannot tell from cells read free many times (both show −1 in float32).
    visited_channel: bool = False
    # Two observation channels of each window cell's absolute map coordinates, row and column,
    # 2i/(N−1) − 1 (−1 .. 1; outside the map the nearest edge's; ours, after CoordConv,
    # Liu et al. 2018): the centred window shows the map's edge only when the drone is near it,
    # so without them a policy cannot tell which row it is on (a sweep's lanes depend on it).
    coord_channels: bool = False
    # What `observe` writes (ours): "window", the centred (2N−1)² window (the paper's); or
    # "multiscale", what the egocentric net reads of it: `levels`, each "<side>x<scale>" the
    # centred side·scale cells mean-pooled in scale×scale blocks (observation.multiscale).
    observation: str = "window"
    levels: str = "15x1,7x7"

    def __post_init__(self) -> None:
        check(2 <= self.size <= MAX_SIZE, "env.size", self.size, f"an integer in [2, {MAX_SIZE}]")
        check(0.0 <= self.prior <= 1.0, "env.prior", self.prior, "a probability in [0, 1]")
        check(
            0.5 < self.sensor_accuracy <= 1.0,
            "env.sensor_accuracy",
            self.sensor_accuracy,
            "a probability in (0.5, 1] (1 is a perfect sensor)",
        )
        check(
            0 <= self.sensor_radius < self.size,
            "env.sensor_radius",
            self.sensor_radius,
            f"an integer in [0, env.size - 1 = {self.size - 1}] (a wider window reads no more)",
        )
        check(self.episode_length >= 1, "env.episode_length", self.episode_length, ">= 1")
        check(self.num_actions in (4, 6), "env.num_actions", self.num_actions, "4 or 6")
        check(self.sensor_range >= 1, "env.sensor_range", self.sensor_range, "an integer >= 1")
        reach = min(2 * self.size, MAX_SENSOR_RANGE)
        check(
            self.sensor != "range" or self.sensor_range <= reach,
            "env.sensor_range",
            self.sensor_range,
            f"an integer in [1, {reach}] (a ray leaves the map past 2 * env.size, and the ray "
            f"table, built at start-up, takes ~15 s at {MAX_SENSOR_RANGE})",
        )
        check(
            0.0 < self.sensor_fov <= 360.0, "env.sensor_fov", self.sensor_fov, "degrees in (0, 360]"
        )
        check(
            1 <= self.num_agents <= self.size**2,
            "env.num_agents",
            self.num_agents,
            f"an integer in [1, env.size² = {self.size**2}]",
        )
        yours = self.map.startswith("file:") and len(self.map) > 5  # read before the run
        maps = f"choose one of {[*PRIOR_NAMES, 'file:<a .npy or .png, or a folder of them>']}"
        check(self.map in PRIOR_NAMES or yours, "env.map", self.map, maps)
        check_choice("env.sensor", self.sensor, SENSOR_NAMES)
        check_choice("env.observation", self.observation, OBSERVATIONS)
        if self.observation == "multiscale":
            check_levels(self.levels, self.window)
        check(
            self.sensor not in TURNING_SENSORS or self.num_actions == 6,
            "env.num_actions",
            self.num_actions,
            f"6 with env.sensor={self.sensor} (a sensor with a heading needs the turn actions)",
        )

    @property
    def window(self) -> int:
        """Side of the centred observation, 2N − 1."""
        return 2 * self.size - 1


@dataclass
class ArchConfig:
    name: str = "mlp"  # from rl_mapping.learners.nets.ARCHS
    hidden: int = 256  # width of the shared feature vector (paper: 256)
    init: str = "default"  # torch's layers' own, or "orthogonal" (CleanRL's: nets.orthogonal_init)

    def __post_init__(self) -> None:
        check_choice("arch.name", self.name, ARCH_NAMES)
        check(self.hidden >= 1, "arch.hidden", self.hidden, "an integer >= 1")
        check_choice("arch.init", self.init, ("default", "orthogonal"))


@dataclass
class TrainConfig:
    """A2C hyper-parameters; defaults are the paper's Training Details."""

    episodes: int = 10_000  # counted across all envs
    num_envs: int = 1  # lock-step envs per rollout (paper: one; conf/train/lockstep.yaml: 16)
    n_steps: int = 20  # rollout length between updates
    gamma: float = 0.99
    lr: float = 1e-4
    lr_decay: float = 0.5  # the learning rate is multiplied by this ...
    lr_decay_every: int = 5_000  # ... every this many episodes
    lr_schedule: str = "step"  # the halvings above, or "linear": to 0 at train.episodes
    adam_eps: float = 1e-8  # Adam's ε (torch's default; CleanRL's PPO: 1e-5)
    max_grad_norm: float = 50.0
    entropy_coef: float = 0.001
    value_coef: float = 1.0
    reward_scale: float = 1.0  # the learner sees rewards × this (V learns the scaled return)
    # The paper treats the 300-step limit as terminal (return 0 past it); true bootstraps
    # from V at the limit instead, treating it as a truncation.
    bootstrap_at_time_limit: bool = False
    # Ours (an ablation): env i of the batch runs i·T/num_envs steps ahead of env 0, so that a
    # rollout mixes every part of an episode (rl_mapping/learners/staggered.py; not resumable).
    stagger: bool = False
    checkpoint_every: int = 1_000  # episodes between checkpoints (a final one is always kept)
    keep_checkpoints: int = 3  # newest episode_*.pt kept beside final.pt (0: keep all)
    # Ours: the run's agent is the weight mean of its last `average_last` saves (final.pt and
    # the newest episode checkpoints; checkpoints/averaged.pt), what the final evaluation and
    # every later load of the run use; 0: its final weights.
    average_last: int = 0
    image_every: int = 1_000  # episodes between map/belief images in TensorBoard
    eval_episodes: int = 1_000  # held-out maps evaluated at the end (0: skip)
    eval_every: int = 0  # episodes between held-out evaluations during training (0: none)
    eval_maps: int = 200  # held-out maps of each of those (eval/return in TensorBoard)
    # The held-out map set of both (eval.seed of evaluate.py): 0 is Table 1's test maps; a
    # recipe chosen by these curves names its own validation seed (conf/experiment/*.yaml).
    eval_seed: int = 0
    resume: Any = False  # true: continue the run in this run dir; or a path to a run dir
    progress: bool = True
    # Speed options, off by default: `make bench` measures them (results/bench.md) and they
    # become defaults only where they win. compile: torch.compile the net; autocast: bf16
    # mixed precision for the net's forward and backward ("none" or "bf16").
    compile: bool = False
    autocast: str = "none"

    def __post_init__(self) -> None:
        counts = ("episodes", "num_envs", "n_steps", "lr_decay_every", "checkpoint_every")
        for key in (*counts, "image_every"):
            value = getattr(self, key)
            check(value >= 1, f"train.{key}", value, "an integer >= 1")
        check(self.eval_episodes >= 0, "train.eval_episodes", self.eval_episodes, ">= 0")
        check_choice("train.lr_schedule", self.lr_schedule, ("step", "linear"))
        check(self.adam_eps > 0, "train.adam_eps", self.adam_eps, "a number > 0")
        check(self.keep_checkpoints >= 0, "train.keep_checkpoints", self.keep_checkpoints, ">= 0")
        last, kept = self.average_last, self.keep_checkpoints + 1
        why = "0 (the final weights) or an integer >= 2 (saves averaged)"
        check(last == 0 or last >= 2, "train.average_last", last, why)
        why = f"at most train.keep_checkpoints + 1 = {kept} (the saves kept)"
        check(self.keep_checkpoints == 0 or last <= kept, "train.average_last", last, why)
        check(self.eval_every >= 0, "train.eval_every", self.eval_every, "an integer >= 0")
        maps = self.eval_maps
        check(1 <= maps <= 2**31, "train.eval_maps", maps, "an integer in [1, 2**31]")
        n, why = self.eval_episodes, "an integer in [0, 2**31] (the held-out range)"
        check(n <= 2**31, "train.eval_episodes", n, why)
        seed = self.eval_seed
        check(0 <= seed < 2**30, "train.eval_seed", seed, "an integer in [0, 2**30)")
        check(0.0 <= self.gamma <= 1.0, "train.gamma", self.gamma, "a number in [0, 1]")
        check(0 < self.lr < math.inf, "train.lr", self.lr, "a finite number > 0")
        for key in ("gamma", "lr_decay", "max_grad_norm", "entropy_coef", "value_coef"):
            value = getattr(self, key)
            check(math.isfinite(value), f"train.{key}", value, "a finite number")
        check(0.0 < self.lr_decay <= 1.0, "train.lr_decay", self.lr_decay, "a number in (0, 1]")
        check(self.max_grad_norm > 0, "train.max_grad_norm", self.max_grad_norm, "> 0")
        check(self.entropy_coef >= 0, "train.entropy_coef", self.entropy_coef, ">= 0")
        check(self.value_coef >= 0, "train.value_coef", self.value_coef, ">= 0")
        scale = self.reward_scale
        check(0 < scale < math.inf, "train.reward_scale", scale, "a finite number > 0")
        check_choice("train.autocast", self.autocast, ["none", "bf16"])
        check(
            isinstance(self.resume, bool)
            or (isinstance(self.resume, str) and bool(self.resume.strip())),
            "train.resume",
            self.resume,
            "true, false, latest or the path of a run directory",
        )


def check_init(init: str | None) -> None:
    """`algo.init`: null, or the path of the weights to start from."""
    wanted = "null or the path of a checkpoint file or run dir (an empty path names nothing)"
    check(init is None or bool(str(init).strip()), "algo.init", init, wanted)


@dataclass
class A2CConfig:
    """The paper's learner (rl_mapping.learners.a2c). Its hyper-parameters are the train group's
    (`train.lr`, `train.n_steps`, ...): the paper's Training Details."""

    name: str = "a2c"
    init: str | None = None  # start from these weights (a checkpoint or run dir)

    def __post_init__(self) -> None:
        own = type(self).name  # the class's default: algo=<name> picks the class
        check(self.name == own, "algo.name", self.name, f"{own} in {type(self).__name__}")
        check_init(self.init)


@dataclass
class PPOConfig(A2CConfig):
    """Clipped multi-epoch updates with GAE(λ) on A2C's rollouts (rl_mapping.learners.ppo;
    ours); the rest (rollout length, envs, γ, lr and its schedule, clipping, loss weights) is
    `train.*`."""

    name: str = "ppo"
    clip: float = 0.2  # ε of the clipped ratio
    epochs: int = 4  # passes over each rollout
    minibatches: int = 4  # per pass
    gae_lambda: float = 0.95
    warmup_updates: int = 0  # first updates that train the value head only
    # V and log π kept from the acting forwards (CleanRL's storage), not a second pass over the
    # rollout: a pass fewer a sample, the same numbers to float rounding (other bits)
    rollout_values: bool = False
    # A planner prior (residual policy learning; ours): π ∝ exp(logits + prior_weight · onehot(
    # the move of planner `prior`, null: none)); `prior_options`: its `policy` options
    prior: str | None = None
    prior_weight: float = 5.0
    prior_options: dict[str, Any] = field(default_factory=dict)
    # κ while the sweep prior's drone is still on its lanes (acting.prior_weights): a large one
    # holds the agent to them, so that it learns the end game alone; null: prior_weight always
    prior_weight_lanes: float | None = None
    # where it holds: "lanes" (every lane cell), or "first_pass" (a fan sweep's first pass of
    # lanes, facing the unswept side: the range sensor's; its way back is learned)
    prior_held_on: str = "lanes"

    def __post_init__(self) -> None:
        super().__post_init__()
        planners = [p for p in POLICY_NAMES if not p.startswith("oracle")]
        why = f"null or a planner that does not read the true map: one of {planners}"
        check(self.prior in (None, *planners), "algo.prior", self.prior, why)
        weight, options = self.prior_weight, dict(self.prior_options)
        check(0 <= weight < math.inf, "algo.prior_weight", weight, "a finite number >= 0")
        why = "{} unless algo.prior names a planner"
        check(self.prior is not None or not options, "algo.prior_options", options, why)
        lanes, why = self.prior_weight_lanes, "null, or with algo.prior=sweep a number >= 0"
        ok = lanes is None or (self.prior == "sweep" and 0 <= lanes < math.inf)
        check(ok, "algo.prior_weight_lanes", lanes, why)
        held = self.prior_held_on
        check(held in PRIOR_HELD_ON, "algo.prior_held_on", held, f"one of {PRIOR_HELD_ON}")
        for key in ("epochs", "minibatches"):
            value = getattr(self, key)
            check(value >= 1, f"algo.{key}", value, "an integer >= 1")
        check(0 < self.clip < 1, "algo.clip", self.clip, "a number in (0, 1)")
        check(0 <= self.gae_lambda <= 1, "algo.gae_lambda", self.gae_lambda, "a number in [0, 1]")
        check(self.warmup_updates >= 0, "algo.warmup_updates", self.warmup_updates, ">= 0")


@dataclass
class DaggerConfig:
    """Imitate a planner, then act alone (rl_mapping.learners.imitation; ours). Episodes, envs and
    evaluations are `train.*`; the learning rate is this group's (Adam, constant)."""

    name: str = "dagger"
    teacher: str = "sweep"  # the planner imitated (a policy name of rl_mapping.policies.registry)
    lr: float = 1e-3
    batch_size: int = 256  # samples per gradient step, drawn from the replay buffer
    buffer: int = 200_000  # most recent (observation, teacher action) pairs kept
    replay: int = 1  # gradient steps per lock-step env step
    beta_episodes: int = 1_000  # P(the teacher acts) falls linearly from 1 to 0 over these
    # DART (Laskey et al. 2017): this share of the teacher's moves made at random instead,
    # its labels kept, so that it shows how to recover from mistakes it still plans for
    teacher_noise: float = 0.0
    teacher_carry_on: bool = False  # a sweep teacher with policy.carry_on (planners.Sweep)
    teacher_options: dict[str, Any] = field(default_factory=dict)  # a planner's other options
    # teacher=checkpoint (expert iteration): a trained agent or ensemble as the teacher, acting
    # as `evaluate.py policy=checkpoint` would with these search settings (weight 0: alone)
    teacher_path: str | None = None
    teacher_search_weight: float = 0.0
    teacher_horizon: int = 4
    teacher_distance_cost: float = 0.3
    init: str | None = None  # start from these weights (a checkpoint or run dir)

    def __post_init__(self) -> None:
        check(self.name == "dagger", "algo.name", self.name, "dagger in DaggerConfig")
        check_choice("algo.teacher", self.teacher, (*POLICY_NAMES, "checkpoint"))
        learned, path = self.teacher == "checkpoint", self.teacher_path
        weight = self.teacher_search_weight
        with_path = "a run dir or checkpoint with algo.teacher=checkpoint, else null"
        check(learned == bool(path and str(path).strip()), "algo.teacher_path", path, with_path)
        check(0 <= weight < math.inf, "algo.teacher_search_weight", weight, "a finite number >= 0")
        unless = "0 unless algo.teacher=checkpoint (a planner teacher plans already)"
        check(weight == 0 or learned, "algo.teacher_search_weight", weight, unless)
        horizon = self.teacher_horizon  # the horizon planner's (policy.horizon): 4·3^(H−1) rows
        check(1 <= horizon <= 5, "algo.teacher_horizon", horizon, "an integer in [1, 5]")
        cost = self.teacher_distance_cost
        check(0 <= cost < math.inf, "algo.teacher_distance_cost", cost, "a finite number >= 0")
        check_init(self.init)
        check(self.lr > 0 and self.lr < float("inf"), "algo.lr", self.lr, "a finite number > 0")
        for key in ("batch_size", "buffer", "replay"):
            value = getattr(self, key)
            check(value >= 1, f"algo.{key}", value, "an integer >= 1")
        check(self.beta_episodes >= 0, "algo.beta_episodes", self.beta_episodes, ">= 0")
        noise = self.teacher_noise
        check(0 <= noise < 1, "algo.teacher_noise", noise, "a number in [0, 1)")
        carry, sweeps = self.teacher_carry_on, ("sweep", "oracle_sweep")
        unless = "false unless algo.teacher is sweep or oracle_sweep"
        check(not carry or self.teacher in sweeps, "algo.teacher_carry_on", carry, unless)
        options = dict(self.teacher_options)
        why = "{} with algo.teacher=checkpoint (a planner's `policy` options)"
        check(not (learned and options), "algo.teacher_options", options, why)


# algo.name → its config class (conf/algo/<name>.yaml names its schema, <name>_schema)
ALGOS = {"a2c": A2CConfig, "ppo": PPOConfig, "dagger": DaggerConfig}
ALGO_NAMES = tuple(ALGOS)
AlgoConfig = A2CConfig | PPOConfig | DaggerConfig
# Every algorithm's defaults in one dict (what the single AlgoConfig of earlier runs held):
# configs saved then carry them all, and cache keys compare against them.
ALL_ALGO_DEFAULTS = {**asdict(DaggerConfig()), **asdict(PPOConfig()), **asdict(A2CConfig())}


def algo_config(values: dict) -> AlgoConfig:
    """`algo.*` values → the config of `values["name"]` (default a2c). Keys of another
    algorithm at their defaults (an earlier run's saved config holds them all) are dropped;
    any other key is refused, naming the keys allowed."""
    name = values.get("name", "a2c")
    check_choice("algo.name", name, ALGO_NAMES)
    kind = ALGOS[name]
    own = {f.name for f in fields(kind)}
    for key, value in values.items():
        if key not in own and not (key in ALL_ALGO_DEFAULTS and ALL_ALGO_DEFAULTS[key] == value):
            raise ConfigError(
                f"algo.{key}: not a key of algo={name} ({kind.__name__}); choose from {sorted(own)}"
            )
    return kind(**{k: v for k, v in values.items() if k in own})


def check_device(device: str, key: str = "device") -> None:
    ok = device in ("auto", "cpu", "cuda") or re.fullmatch(r"cuda:\d+", device) is not None
    check(ok, key, device, "auto, cpu, cuda or cuda:<index>")


@dataclass
class TrainApp:
    env: EnvConfig = field(default_factory=EnvConfig)
    arch: ArchConfig = field(default_factory=ArchConfig)
    train: TrainConfig = field(default_factory=TrainConfig)
    # A2CConfig, PPOConfig or DaggerConfig (conf/algo/<name>.yaml); a dict of algo.* values
    # is built into its algorithm's class; None: the paper's A2C.
    algo: Any = None
    seed: int = 0
    device: str = "auto"
    threads: int = 0  # torch CPU threads (0: torch's default, one per core)

    def __post_init__(self) -> None:
        if self.algo is None:
            self.algo = A2CConfig()
        elif isinstance(self.algo, dict):
            self.algo = algo_config(self.algo)
        elif not isinstance(self.algo, A2CConfig | DaggerConfig):
            raise ConfigError(f"algo is a {type(self.algo).__name__}: one of {ALGO_NAMES}")
        check(0 <= self.seed < 2**30, "seed", self.seed, "an integer in [0, 2**30)")
        check(self.threads >= 0, "threads", self.threads, "an integer >= 0 (0: torch's default)")
        check_device(self.device)
        train, algo, env = self.train, self.algo, self.env
        if train.stagger:
            why = "false with algo=dagger (its episodes run in lock-step, behind the teacher)"
            check(algo.name != "dagger", "train.stagger", True, why)
            why = "false with algo.init (the staggered trainer starts from scratch)"
            check(getattr(algo, "init", None) is None, "train.stagger", True, why)
        if env.observation == "multiscale":
            why = "arch=egocentric with env.observation=multiscale (the only net that reads it)"
            check(self.arch.name == "egocentric", "arch.name", self.arch.name, why)
            why = "false with env.observation=multiscale (the staggered trainer stores windows)"
            check(not train.stagger, "train.stagger", train.stagger, why)
            why = "a2c or ppo with env.observation=multiscale (DAgger's buffer stores windows)"
            check(algo.name != "dagger", "algo", algo.name, why)
        samples = train.num_envs * train.n_steps * env.num_agents
        if isinstance(algo, PPOConfig):
            why = f"at most the rollout's samples, train.num_envs × train.n_steps × env.num_agents = {samples}"  # noqa: E501
            check(algo.minibatches <= samples, "algo.minibatches", algo.minibatches, why)
        if isinstance(algo, PPOConfig) and algo.prior is not None:
            problem = policy_env_problem(algo.prior, env.num_agents, env.sensor)
            check(problem is None, "algo.prior", algo.prior, f"a planner that runs here: {problem}")
            check(not train.stagger, "train.stagger", True, "false with algo.prior (lock-step)")
        if isinstance(algo, DaggerConfig):  # a teacher's search is the horizon planner's
            teacher = "horizon" if algo.teacher_search_weight > 0 else algo.teacher
            problem = policy_env_problem(teacher, env.num_agents, env.sensor)
            anywhere = [p for p in POLICY_NAMES if policy_env_problem(p, 2, "range") is None]
            why = f"a teacher that runs with env.num_agents={env.num_agents}, env.sensor={env.sensor}: {problem} ({', '.join(anywhere)} run with any)"  # noqa: E501
            check(problem is None, "algo.teacher", algo.teacher, why)
