"""Strong hand-made planners: the policies a learned agent has to beat.

What drives the score (worked out on this env): flying onto a cell makes it known free (its
entropy, up to ln 2, drops to 0), while one reading of a cell is worth only ~0.19 nats, then
~0.13, 0.09, ... So a good policy lands on a new cell almost every step and spaces its passes
so that the cells in between are read about three times: lanes 2r + 1 = 3 cells apart.

Two facts the paper's baselines ignore:
- **Passability from the posterior with the prior.** The env's belief starts at p = 0.5
  (log-odds 0) although the prior is 0.1, so one "occupied" reading (log-odds +1.39) leaves a
  cell believed occupied although the chance of a building is still ~31%. A cell is passable
  when its posterior with the prior says free: log-odds + logit(prior) < 0 (`passable`).
- **A failed move is information.** A move that leaves the drone where it was hit a building
  (or the edge) for certain. `Bumps` remembers those cells for the rest of the episode.

Policies with memory are objects with `reset(env)` (called by the harness after every
`env.reset`) and `__call__(env) -> actions [B·D]`; their state is `[B, ...]` tensors tied to
the episodes of the batch, so returns do not depend on the batch size. Every search is a
batched breadth-first search (`bfs`): repeated min-plus relaxation of the whole grid, no Python
loop over envs or cells. The sweeps are in rl_mapping.policies.sweeps, the horizon planner
in rl_mapping.policies.horizon; frontier works with several drones.
"""

from __future__ import annotations

import math

import torch

from rl_mapping.config import EnvConfig
from rl_mapping.env import belief
from rl_mapping.env.mapping_env import MappingEnv
from rl_mapping.env.maps import cell_prior, occupancy_prior
from rl_mapping.env.sensors import LocalSensor
from rl_mapping.policies.baselines import (
    UNCERTAIN_LOGODDS,
    at_targets,
    bfs,
    box_sum,
    first_best,
    look_around,
)

# A distance standing for "unreachable" where inf would tie or poison arithmetic.
FAR = 1e6
# The logit of a cell the prior settles (a maze's room or lattice wall): finite, so that a
# belief of ±inf (the own cell, the outside) adds to it without NaN; σ(±30) is 1e-13 from 0/1.
SETTLED_LOGIT = 30.0


# ---------------------------------------------------------------------- pure maths
def prior_logit(cfg: EnvConfig, device: torch.device | str = "cpu") -> float | torch.Tensor:
    """logit of the map prior's occupancy: one number where every cell has the same prior
    (paper: log(0.1 / 0.9) = −2.197, clamped so that a prior of 0 or 1 stays finite), else
    each cell's `[N, N]` float64 on `device` (a maze's lattice: rooms −30, walls +30).

    A planner may read the map family's prior (the config names it), never the true map."""
    cells = cell_prior(cfg)
    if cells is None:
        p = min(max(occupancy_prior(cfg), 1e-6), 1.0 - 1e-6)
        return math.log(p / (1.0 - p))
    logit = torch.log(cells / (1.0 - cells)).clamp(-SETTLED_LOGIT, SETTLED_LOGIT)  # ±inf: ±30
    return logit.to(device)


def passable(
    logodds: torch.Tensor, logit: float | torch.Tensor, blocked: torch.Tensor
) -> torch.Tensor:
    """Cells believed free on the most likely map, judged from the posterior with the prior:
    `logodds + logit < 0` and no failed move into them. `[..., N, N]`, a float or `[N, N]`,
    `[..., N, N]` bool → `[..., N, N]` bool.
    (+inf, the outside or a certain building, is never passable.)"""
    return (logodds + logit < 0) & ~blocked


def towards(env: MappingEnv, dist: torch.Tensor, per_row: bool = False) -> torch.Tensor:
    """The move to the neighbour with the smallest `dist` `[B, N, N]` (each drone's own
    `[B·D, N, N]` with `per_row`); ties to the lowest action, action 0 when no neighbour is
    reachable. → `[B·D]` long."""
    return first_best(-at_targets(env, dist, torch.inf, 4, per_row).clamp(max=FAR))


def unless_trapped(
    env: MappingEnv, actions: torch.Tensor, ok: torch.Tensor, blocked: torch.Tensor
) -> torch.Tensor:
    """`actions` `[R]`, except for a drone whose 4 neighbours all look impassable (`ok`
    `[B, N, N]`): it tries the neighbour most likely free that no failed move ruled out (a
    belief can wall a drone in where the map does not; each failed try is remembered)."""
    walled = ~(at_targets(env, ok.float(), 0.0, 4) > 0).any(1)
    logodds = torch.where(blocked, torch.inf, env.belief_logodds)
    escape = first_best(-at_targets(env, logodds, torch.inf, 4).clamp(max=FAR))
    return torch.where(walled, escape, actions)


def one_hot(cells: torch.Tensor, size: int) -> torch.Tensor:
    """Flat cell indices `[R]` → `[R, N, N]` bool with one True each."""
    grid = torch.zeros(len(cells), size * size, dtype=torch.bool, device=cells.device)
    return grid.scatter_(1, cells[:, None], True).view(-1, size, size)


def expected_drop(
    logodds: torch.Tensor, reads: int, step: float, accuracy: float, p_true: torch.Tensor
) -> torch.Tensor:
    """Exact expected entropy drop (nats) of cells read `reads` more times. `[...]` → `[...]`.

    The cell is occupied with probability `p_true`; given its state the readings are
    independent, each right with probability `accuracy`. With j "occupied" readings of k the
    log-odds becomes l + (2j − k)·step, so
        E[H after] = Σ_j [p C(k,j) a^j (1−a)^(k−j) + (1−p) C(k,j) (1−a)^j a^(k−j)]
                     · H(l + (2j − k)·step).
    Certain cells (l = ±inf) drop 0. With k = 1 and p_true = σ(l) this is
    `baselines.expected_cell_gain`.
    """
    before = belief.entropy_from_logodds(logodds)
    if reads == 0:
        return torch.zeros_like(logodds)
    certain = torch.isinf(logodds)
    after = torch.zeros_like(logodds)
    a = accuracy
    for j in range(reads + 1):
        ways = math.comb(reads, j)
        if_occupied = ways * a**j * (1 - a) ** (reads - j)
        if_free = ways * (1 - a) ** j * a ** (reads - j)
        weight = p_true * if_occupied + (1.0 - p_true) * if_free
        moved = torch.where(certain, logodds, logodds + (2 * j - reads) * step)
        after = after + weight * belief.entropy_from_logodds(moved)
    return torch.where(certain, 0.0, before - after)


# ---------------------------------------------------------------------- collision memory
class Bumps:
    """Cells a move of this episode failed to enter: buildings for certain. `blocked`
    `[B, N, N]` bool, reset with the episode.

    `record(env, actions)` notes each drone's pose and intended target before the step;
    `update(env)` after it marks the target of every move that left its drone in place.
    """

    def reset(self, env: MappingEnv) -> None:
        N = env.size
        self.blocked = torch.zeros(env.num_envs, N, N, dtype=torch.bool, device=env.device)
        self._pose: torch.Tensor | None = None
        self._target: torch.Tensor | None = None

    def record(self, env: MappingEnv, actions: torch.Tensor) -> None:
        self._pose = env.pose.clone()
        self._target = self._pose + env.moves[actions]

    def update(self, env: MappingEnv) -> None:
        if self._pose is None or self._target is None:
            return
        N, D = env.size, env.num_agents
        moved_to = self._target
        stayed = (env.pose == self._pose).all(1) & (moved_to != self._pose).any(1)
        inside = ((moved_to >= 0) & (moved_to < N)).all(1)  # the edge needs no memory
        failed = stayed & inside
        spare = N * N  # rows without a failed move write to a spare cell, dropped
        flat = torch.where(failed, moved_to[:, 0] * N + moved_to[:, 1], spare)
        hits = torch.zeros(env.num_envs, spare + 1, dtype=torch.bool, device=env.device)
        hits.scatter_(1, flat.view(env.num_envs, D), True)
        self.blocked |= hits[:, :spare].view(-1, N, N)
        self._pose = None


def require_env(env: MappingEnv, name: str) -> None:
    """Refuse (ConfigError, one line) an env that policy `name` cannot plan for
    (names.policy_env_problem: one drone, the local sensor)."""
    from rl_mapping.config import ConfigError
    from rl_mapping.names import policy_env_problem

    problem = policy_env_problem(name, env.num_agents, env.cfg.sensor)
    if problem is not None:
        raise ConfigError(problem)


# ---------------------------------------------------------------------- frontier
def nearest_uncertain(env: MappingEnv, ok: torch.Tensor, blocked: torch.Tensor) -> torch.Tensor:
    """Move towards the nearest cell never settled by a reading (|log-odds| < 1) and not
    remembered as a building, through passable cells (`ok` `[B, N, N]`). → `[B·D]`."""
    uncertain = (env.belief_logodds.abs() < UNCERTAIN_LOGODDS) & ~blocked
    if env.num_agents == 1:  # stop the search once it reaches the drone
        dist = bfs(uncertain, ok, until=one_hot(env.cell_index(), env.size))
    else:
        dist = bfs(uncertain, ok)
    return towards(env, dist)


def pose_value(env: MappingEnv, logit: float | torch.Tensor) -> torch.Tensor:
    """Expected entropy drop of standing on each cell once: its own entropy (it becomes known
    free) plus one reading of each other cell of the window, read under the posterior with
    the prior. `[B, N, N]`."""
    sensor = env.sensor
    assert isinstance(sensor, LocalSensor)
    logodds = env.belief_logodds.double()
    p_true = belief.logodds_to_prob(logodds + logit)
    gain = expected_drop(logodds, 1, sensor.logodds_step, sensor.accuracy, p_true)
    return (box_sum(gain, sensor.radius) - gain + belief.entropy_from_logodds(logodds)).float()


class Frontier:
    """Frontier exploration (Yamauchi 1997) done right: passability from the posterior with
    the prior, failed moves remembered, replanned every step.

    utility "gain" (the default): go to the cell with the best expected drop of standing
    there (`pose_value`) minus `distance_cost` nats per step of the shortest path to it (one
    drone, local sensor; otherwise "nearest"). "nearest": go to the nearest cell no reading
    has settled yet. Several drones (gain) take their targets in index order, each cell
    within `claim_radius` of a target already taken worth nothing to the later ones
    (`assigned_moves`), so that they spread out. A sensor that turns first looks around
    (`baselines.look_around`) and goes to the nearest new cell. The
    old rule (passable: log-odds ≤ 0, no memory) is `baselines.frontier`
    (policy=frontier_classic).
    """

    def __init__(self, utility: str = "gain", distance_cost: float = 0.1, claim_radius: int = 2):
        self.utility = utility
        self.distance_cost = distance_cost
        self.claim_radius = claim_radius
        self.bumps = Bumps()

    def reset(self, env: MappingEnv) -> None:
        self.bumps.reset(env)
        self.logit = prior_logit(env.cfg, env.device)

    def __call__(self, env: MappingEnv) -> torch.Tensor:
        self.bumps.update(env)
        blocked = self.bumps.blocked
        ok = passable(env.belief_logodds, self.logit, blocked)
        if self.utility == "gain" and not env.turning:
            value = pose_value(env, self.logit)
            if env.num_agents == 1:
                move = best_target_move(env, ok, value, self.distance_cost)
            else:
                move = assigned_moves(env, ok, value, self.distance_cost, self.claim_radius)
        else:
            move = nearest_uncertain(env, ok, blocked)
        move = unless_trapped(env, move, ok, blocked)
        actions = look_around(env, move) if env.turning else move
        self.bumps.record(env, actions)
        return actions


def best_target_move(
    env: MappingEnv, ok: torch.Tensor, value: torch.Tensor, distance_cost: float
) -> torch.Tensor:
    """Move towards the cell maximising value − distance_cost·steps (value `[B, N, N]`,
    reachable cells through passable `ok`; the drone's own cell excluded). → `[B]`."""
    N = env.size
    steps = bfs(one_hot(env.cell_index(), N), ok)
    score = torch.where(torch.isfinite(steps) & (steps > 0), value - distance_cost * steps, -FAR)
    target = score.flatten(1).argmax(1)
    return towards(env, bfs(one_hot(target, N), ok, until=one_hot(env.cell_index(), N)))


def assigned_moves(
    env: MappingEnv, ok: torch.Tensor, value: torch.Tensor, distance_cost: float, claim: int
) -> torch.Tensor:
    """Several drones' moves towards targets assigned one drone at a time: drone d takes the
    cell maximising value − distance_cost·steps from it, then every cell within `claim`
    (Chebyshev) of that target is worth 0 to the drones after it, so that two drones do not
    chase the same ground. value, ok `[B, N, N]` → `[B·D]`. A loop over the D drones."""
    N, D = env.size, env.num_agents
    cells = env.episode_of_row(env.cell_index())  # [B, D]
    dists = []
    for d in range(D):
        here = one_hot(cells[:, d], N)
        steps = bfs(here, ok)
        reach = torch.isfinite(steps) & (steps > 0)
        target = torch.where(reach, value - distance_cost * steps, -FAR).flatten(1).argmax(1)
        goal = one_hot(target, N)
        dists.append(bfs(goal, ok, until=here))
        claimed = box_sum(goal.to(value.dtype), claim) > 0
        value = torch.where(claimed, 0.0, value)
    return towards(env, torch.stack(dists, 1).flatten(0, 1), per_row=True)
