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
loop over envs or cells. The sweep and the horizon planner are for one drone
(env.num_agents = 1) and the local sensor; frontier works with several drones.
"""

from __future__ import annotations

import itertools
import math

import torch

from rl_mapping.config import EnvConfig
from rl_mapping.env import belief
from rl_mapping.env.mapping_env import MappingEnv
from rl_mapping.env.maps import occupancy_prior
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


# ---------------------------------------------------------------------- pure maths
def prior_logit(cfg: EnvConfig) -> float:
    """logit of the map prior's mean occupancy (paper: log(0.1 / 0.9) = −2.197), clamped so
    that a prior of 0 or 1 stays finite."""
    p = min(max(occupancy_prior(cfg), 1e-6), 1.0 - 1e-6)
    return math.log(p / (1.0 - p))


def passable(logodds: torch.Tensor, logit: float, blocked: torch.Tensor) -> torch.Tensor:
    """Cells believed free on the most likely map, judged from the posterior with the prior:
    `logodds + logit < 0` and no failed move into them. `[...]`, `[...]` bool → `[...]` bool.
    (+inf, the outside or a certain building, is never passable.)"""
    return (logodds + logit < 0) & ~blocked


def towards(env: MappingEnv, dist: torch.Tensor) -> torch.Tensor:
    """The move to the neighbour with the smallest `dist` `[B, N, N]`; ties to the lowest
    action, action 0 when no neighbour is reachable. → `[B·D]` long."""
    return first_best(-at_targets(env, dist, torch.inf, 4).clamp(max=FAR))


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


def require_single_local(env: MappingEnv, name: str) -> None:
    from rl_mapping.config import ConfigError

    if env.num_agents != 1 or not isinstance(env.sensor, LocalSensor):
        raise ConfigError(
            f"policy {name} plans for one drone with the local sensor: got "
            f"env.num_agents={env.num_agents}, env.sensor={env.cfg.sensor!r}"
        )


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


def pose_value(env: MappingEnv, logit: float) -> torch.Tensor:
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
    has settled yet. A sensor that turns first looks around (`baselines.look_around`). The
    old rule (passable: log-odds ≤ 0, no memory) is `baselines.frontier`
    (policy=frontier_classic).
    """

    def __init__(self, utility: str = "gain", distance_cost: float = 0.1):
        self.utility = utility
        self.distance_cost = distance_cost
        self.bumps = Bumps()

    def reset(self, env: MappingEnv) -> None:
        self.bumps.reset(env)
        self.logit = prior_logit(env.cfg)

    def __call__(self, env: MappingEnv) -> torch.Tensor:
        self.bumps.update(env)
        blocked = self.bumps.blocked
        ok = passable(env.belief_logodds, self.logit, blocked)
        if self.utility == "gain" and env.num_agents == 1 and not env.turning:
            move = best_target_move(env, ok, pose_value(env, self.logit), self.distance_cost)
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


# ---------------------------------------------------------------------- sweep
def lanes(size: int, radius: int) -> list[int]:
    """Lane rows of a sweep: 2r + 1 apart from row r, so that each row is within r of one
    lane, and the last row if the spacing leaves it out (N = 25, r = 1: 1, 4, ..., 22, 24)."""
    rows = list(range(radius, size, 2 * radius + 1))
    if rows[-1] + radius < size - 1:
        rows.append(size - 1)
    return rows


def sweep_patterns(size: int, radius: int) -> torch.Tensor:
    """The eight boustrophedon orders of the lane cells, `[8, M]` flat cell indices.

    Pattern 4·transpose + 2·mirror + flip: lanes along rows (transpose 0) or columns, taken
    from the top (mirror 0) or the bottom, the first lane run left to right (flip 0) or right
    to left, each next lane in the other direction.
    """
    base = lanes(size, radius)
    patterns = []
    for transpose, mirror, flip in itertools.product((0, 1), repeat=3):
        cells = []
        for i, lane in enumerate(base):
            row = size - 1 - lane if mirror else lane
            cols = list(range(size))
            if (i + flip) % 2:
                cols.reverse()
            cells += [(c, row) if transpose else (row, c) for c in cols]
        patterns.append([r * size + c for r, c in cells])
    return torch.tensor(patterns)


def first_pattern(patterns: torch.Tensor, pose: torch.Tensor, size: int) -> torch.Tensor:
    """For each start pose `[B, 2]`, the pattern whose first lane cell is nearest (Manhattan),
    ties to the lowest pattern. → `[B]` long."""
    first = patterns[:, 0].to(pose.device)
    rows, cols = first // size, first % size
    dist = (pose[:, :1] - rows).abs() + (pose[:, 1:] - cols).abs()  # [B, 8]
    return first_best(-dist.double())


class Sweep:
    """Boustrophedon sweep over lanes 2r + 1 apart, then frontier.

    At reset each episode takes the sweep pattern whose first lane cell is nearest its start.
    Each step the next lane cell still worth visiting (not known free, passable, reachable)
    becomes the target, and the drone takes a shortest path to it around believed buildings;
    a lane cell passed over as impassable or unreachable is skipped for good. When the lanes
    are done, `Frontier` takes over. With `carry_on` (ours; off by default, the tables'
    sweep), standing on a lane cell less than one lane spacing (2r + 1) past the next one (a
    detour around a building came out there) moves the sweep on past it, instead of back to
    the cells the detour skipped. With `replan`, nothing of its progress is kept: each step
    takes the pattern whose remaining lane cells make the shortest tour from the drone (a
    teacher whose every decision a student can see the grounds of). `oracle=True` judges
    passability from the true map (the sensing stays noisy): the reference for what perfect
    knowledge of the map is worth.
    """

    def __init__(self, oracle: bool = False, carry_on: bool = False, replan: bool = False):
        self.oracle = oracle
        self.carry_on = carry_on
        self.replan = replan
        self.frontier = Frontier()
        self.bumps = self.frontier.bumps  # one memory, shared with the fallback

    def reset(self, env: MappingEnv) -> None:
        require_single_local(env, "oracle_sweep" if self.oracle else "sweep")
        self.frontier.reset(env)
        radius = env.sensor.radius  # type: ignore[attr-defined]
        self.spacing = 2 * radius + 1
        self.patterns = sweep_patterns(env.size, radius).to(env.device)
        self.pattern = first_pattern(self.patterns, env.pose, env.size)
        self.next = torch.zeros(env.num_envs, dtype=torch.long, device=env.device)
        self.unreachable = torch.zeros(
            env.num_envs, env.size**2, dtype=torch.bool, device=env.device
        )

    def replanned(self, env: MappingEnv, ok: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """The pattern whose remaining lane cells (not known free, passable, not found
        unreachable) make the shortest tour from the drone (Manhattan steps, in the pattern's
        order), and its first remaining cell: → target cells `[B]`, whether any is left `[B]`."""
        N, B = env.size, env.num_envs
        cells = self.patterns  # [8, M]
        P, M = cells.shape
        flat_lo = env.belief_logodds.flatten(1)
        remaining = (
            (flat_lo[:, cells] > -torch.inf) & ok.flatten(1)[:, cells] & ~self.unreachable[:, cells]
        )  # [B, 8, M]
        order = torch.arange(M, device=env.device)
        last = torch.where(remaining, order, -1).cummax(-1).values  # last remaining index <= j
        prev = torch.cat([torch.full_like(last[..., :1], -1), last[..., :-1]], -1)
        rows, cols = (cells // N).expand(B, P, M), (cells % N).expand(B, P, M)
        prev_c = prev.clamp(min=0)
        hop = (rows - rows.gather(2, prev_c)).abs() + (cols - cols.gather(2, prev_c)).abs()
        tour = torch.where(remaining & (prev >= 0), hop, 0).sum(-1).double()  # [B, 8]
        first = remaining.to(torch.uint8).argmax(-1)  # [B, 8]
        pose = env.pose
        start = (rows.gather(2, first[..., None])[..., 0] - pose[:, :1]).abs() + (
            cols.gather(2, first[..., None])[..., 0] - pose[:, 1:]
        ).abs()
        left = remaining.any(-1)
        tour = torch.where(left, tour + start, torch.inf)
        pattern = first_best(-tour)  # [B]
        target = cells[pattern, first.gather(1, pattern[:, None])[:, 0]]
        return target, left.any(-1)

    def __call__(self, env: MappingEnv) -> torch.Tensor:
        self.bumps.update(env)
        N, logodds = env.size, env.belief_logodds
        if self.oracle:
            ok = ~env.maps
        else:
            ok = passable(logodds, self.frontier.logit, self.bumps.blocked)
        here = one_hot(env.cell_index(), N)
        if self.replan:
            target, left = self.replanned(env, ok)
            dist = bfs(one_hot(target, N), ok, until=here)
            reachable = torch.isfinite(dist[here])
            stuck = (left & ~reachable)[:, None]  # a lane cell it cannot reach: skipped for good
            at = target[:, None]
            self.unreachable.scatter_(1, at, self.unreachable.gather(1, at) | stuck)
            return self.follow(env, dist, left & reachable, ok)
        lane_cells = self.patterns[self.pattern]  # [B, M]
        order = torch.arange(lane_cells.shape[1], device=env.device)
        lane_belief = logodds.flatten(1).gather(1, lane_cells)
        if self.carry_on:  # a lane cell stood on just ahead moves the sweep on past it
            ahead = (order >= self.next[:, None]) & (order < self.next[:, None] + self.spacing)
            stood = (lane_belief == -torch.inf) & ahead
            furthest = torch.where(stood, order, -1).amax(1)
            self.next = torch.maximum(self.next, furthest + 1)
        worth = (
            (lane_belief > -torch.inf)
            & ok.flatten(1).gather(1, lane_cells)
            & (order >= self.next[:, None])
        )
        left = worth.any(1)
        self.next = torch.where(left, worth.to(torch.uint8).argmax(1), lane_cells.shape[1])
        target = lane_cells.gather(1, self.next.clamp(max=lane_cells.shape[1] - 1)[:, None])[:, 0]
        dist = bfs(one_hot(target, N), ok, until=here)
        # A lane cell the drone cannot reach is skipped for good (from the next step on).
        reachable = torch.isfinite(dist[here])
        self.next = torch.where(left & ~reachable, self.next + 1, self.next)
        left = left & reachable
        return self.follow(env, dist, left, ok)

    def follow(
        self, env: MappingEnv, dist: torch.Tensor, left: torch.Tensor, ok: torch.Tensor
    ) -> torch.Tensor:
        """Along `dist` to the target where a lane cell is `left`, else frontier's nearest
        uncertain cell; never into a trap; the move noted for the collision memory."""
        actions = towards(env, dist)
        if not bool(left.all()):
            done = nearest_uncertain(env, ok, self.bumps.blocked)
            actions = torch.where(left, actions, done)
        if not self.oracle:
            actions = unless_trapped(env, actions, ok, self.bumps.blocked)
        self.bumps.record(env, actions)
        return actions
