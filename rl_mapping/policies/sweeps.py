"""Boustrophedon sweeps: lanes spaced by what the sensor reads, then the frontier planner.

The local sensor's sweep runs lanes 2r + 1 apart (each cell between two lanes is read about
three times); the range sensor's fan sweeps lanes about its reach apart holding the heading that
faces the unswept side, then comes back on the lanes between facing the other way; several
drones split the lanes between them (`team_lanes`). Each step the next lane cell still worth a
visit is the target of a batched BFS; planners.py has the shared pieces (passability with the
prior, failed-move memory, the frontier fallback).
"""

from __future__ import annotations

import itertools

import torch

from rl_mapping.env.mapping_env import MappingEnv
from rl_mapping.env.sensors import NUM_HEADINGS, LocalSensor
from rl_mapping.policies.baselines import bfs, first_best, look_around
from rl_mapping.policies.planners import (
    Frontier,
    assigned_moves,
    nearest_uncertain,
    one_hot,
    passable,
    pose_value,
    require_env,
    towards,
    unless_trapped,
)


def lanes(size: int, radius: int, spacing: int | None = None) -> list[int]:
    """Lane rows of a sweep: 2r + 1 (or `spacing`) apart from row r, so that each row is
    within r of one lane, and the last row if the spacing leaves it out (N = 25, r = 1: 1, 4,
    ..., 22, 24)."""
    rows = list(range(radius, size, spacing or 2 * radius + 1))
    if rows[-1] + radius < size - 1:
        rows.append(size - 1)
    return rows


def sweep_lanes(size: int, radius: int, spacing: int) -> torch.Tensor:
    """`sweep_patterns`, or with lanes `spacing` apart (from row r, the last row added if the
    spacing leaves it more than r away) where that is not the default 2r + 1. `[8, M]`."""
    if spacing == 2 * radius + 1:
        return sweep_patterns(size, radius)
    return sweep_patterns(size, radius, lanes(size, radius, spacing))


def sweep_patterns(size: int, radius: int, base: list[int] | None = None) -> torch.Tensor:
    """The eight boustrophedon orders of the lane cells, `[8, M]` flat cell indices.

    Pattern 4·transpose + 2·mirror + flip: lanes along rows (transpose 0) or columns, taken
    from the top (mirror 0) or the bottom, the first lane run left to right (flip 0) or right
    to left, each next lane in the other direction.
    """
    base = lanes(size, radius) if base is None else base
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


def team_lanes(patterns: torch.Tensor, pose: torch.Tensor, size: int, drones: int) -> torch.Tensor:
    """The lane cells of each of D drones' share of a sweep: `[B·D, M']` flat cells.

    The map is cut across the lanes into D bands of ⌈N/D⌉ rows (columns when the lanes run
    along columns); band k's lane cells are taken in the order of one of the four patterns
    (`sweep_patterns`: mirror, flip) of that direction. Each episode picks the direction and
    the assignment of bands to drones (every permutation: D! ≤ 24 for D ≤ 4) that minimise
    the drones' summed Manhattan distance to their first lane cell, each drone taking the
    nearest of the four patterns on its band. A band's list is padded with its last cell (a
    cell once visited is not worth a visit again). `patterns` `[8, M]`, `pose` `[B·D, 2]`."""
    P, M = patterns.shape
    device = pose.device
    rows, cols = patterns // size, patterns % size
    width = -(-size // drones)
    bands = []  # [8, D] lists of cells
    for p in range(P):
        along = cols[p] if p >= P // 2 else rows[p]  # patterns 4–7 run along columns
        bands.append([patterns[p][along // width == k] for k in range(drones)])
        if min(len(c) for c in bands[-1]) == 0:
            raise ValueError(f"policy sweep: {drones} drones leave a band of the map without lanes")
    longest = max(len(c) for b in bands for c in b)
    table = torch.stack(
        [torch.stack([torch.cat([c, c[-1:].expand(longest - len(c))]) for c in b]) for b in bands]
    ).to(device)  # [8, D, M']
    first = table[..., 0]  # [8, D]
    B = len(pose) // drones
    at = pose.view(B, drones, 1, 1, 2)
    dist = (at[..., 0] - (first // size)).abs() + (at[..., 1] - (first % size)).abs()  # [B,D,8,K]
    dist = dist.view(B, drones, 2, P // 2, drones)  # direction, pattern of that direction, band
    best, which = dist.min(3)  # [B, D, 2, K]: each drone's nearest pattern on each band
    perms = torch.tensor(list(itertools.permutations(range(drones))), device=device)  # [Q, D]
    drone = torch.arange(drones, device=device)
    # cost[b, t, q] = Σ_d best[b, d, t, perms[q, d]]; the least, ties to the lowest (t, q)
    cost = torch.stack([best[:, :, t][:, drone[None], perms].sum(-1) for t in range(2)], 1)
    choice = first_best(-cost.flatten(1).double())  # [B]
    t, q = choice // perms.shape[0], choice % perms.shape[0]
    band = perms[q]  # [B, D]
    chosen = which[torch.arange(B)[:, None], drone[None], t[:, None], band]  # [B, D]
    pattern = t[:, None] * (table.shape[0] // 2) + chosen
    return table[pattern, band].flatten(0, 1)


# Headings (multiples of 30°, counter-clockwise from east) facing each grid direction.
FACING = {(1, 0): 9, (-1, 0): 3, (0, 1): 0, (0, -1): 6}


def fan_lanes(size: int, spacing: int) -> tuple[list[int], list[int]]:
    """Lane rows of a sweep for a sensor that faces one way: the first pass from row 0 down,
    `spacing` apart, each lane facing down (the unswept side); the second pass back up on
    the lanes halfway between, facing up (reading from the other side what buildings hid).
    N = 25, spacing 6: (0, 6, 12, 18, 24), (21, 15, 9, 3)."""
    down = list(range(0, size, spacing))
    up = [row + spacing // 2 for row in down if row + spacing // 2 < size]
    return down, up[::-1]


def fan_sweep_patterns(size: int, spacing: int) -> tuple[torch.Tensor, torch.Tensor]:
    """The eight boustrophedon orders of `fan_lanes`, as `sweep_patterns` (transpose, mirror,
    flip), and the heading to hold at each lane cell: → cells `[8, M]` flat, headings `[8, M]`."""
    down, up = fan_lanes(size, spacing)
    base = [(row, 1) for row in down] + [(row, -1) for row in up]  # (lane, facing rows ±)
    patterns, headings = [], []
    for transpose, mirror, flip in itertools.product((0, 1), repeat=3):
        cells, faces = [], []
        for i, (lane, face) in enumerate(base):
            row = size - 1 - lane if mirror else lane
            face = -face if mirror else face
            cols = list(range(size))
            if (i + flip) % 2:
                cols.reverse()
            cells += [(c, row) if transpose else (row, c) for c in cols]
            faces += [FACING[(0, face) if transpose else (face, 0)]] * size
        patterns.append([r * size + c for r, c in cells])
        headings.append(faces)
    return torch.tensor(patterns), torch.tensor(headings)


def turn_steps(heading: torch.Tensor, wanted: torch.Tensor) -> torch.Tensor:
    """Turns of 30° from `heading` to `wanted` the short way (both `[...]` long) → `[...]`."""
    left = (wanted - heading) % NUM_HEADINGS
    return torch.minimum(left, NUM_HEADINGS - left)


def turn_towards(heading: torch.Tensor, wanted: torch.Tensor) -> torch.Tensor:
    """The turn action the short way from `heading` to `wanted` (4: +30°, 5: −30°; ties of
    180° to 4) `[...]` → `[...]` long."""
    left = (wanted - heading) % NUM_HEADINGS
    return torch.where(left <= NUM_HEADINGS // 2, 4, 5)


def first_pattern(
    patterns: torch.Tensor,
    pose: torch.Tensor,
    size: int,
    headings: torch.Tensor | None = None,
    heading: torch.Tensor | None = None,
) -> torch.Tensor:
    """For each start pose `[B, 2]`, the pattern whose first lane cell is nearest (Manhattan,
    plus the turns to its heading for a sensor that turns), ties to the lowest pattern. → `[B]`."""
    first = patterns[:, 0].to(pose.device)
    rows, cols = first // size, first % size
    dist = (pose[:, :1] - rows).abs() + (pose[:, 1:] - cols).abs()  # [B, 8]
    if headings is not None and heading is not None:
        dist = dist + turn_steps(heading[:, None], headings[:, 0].to(pose.device)[None])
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

    A sensor that turns (the range sensor's fan) sweeps `fan_sweep_patterns`: lanes
    `lane_spacing` apart (None: its reach + 1) holding the heading that faces the unswept
    side, then back on the lanes between facing the other way; the drone turns the short way
    to a lane's heading before it moves on, and the fallback frontier looks around.

    With `skip_nats` > 0 (ours), a lane cell whose view (`lane_view`: the cells the sensor
    covers from it at the lane's heading, the cell itself included, blind to buildings) holds
    fewer nats than that is not worth a visit: the way back on a fan sweep's lanes between, where
    most of the ground is read, runs only where something is left to read.
    """

    def __init__(
        self,
        oracle: bool = False,
        carry_on: bool = False,
        replan: bool = False,
        lane_spacing: int | None = None,
        skip_nats: float = 0.0,
    ):
        if replan and skip_nats:
            raise ValueError("policy sweep_replan: skip_nats is a lane pointer's option")
        self.oracle = oracle
        self.skip_nats = skip_nats
        self.carry_on = carry_on
        self.replan = replan
        self.lane_spacing = lane_spacing
        self.frontier = Frontier()
        self.bumps = self.frontier.bumps  # one memory, shared with the fallback

    def reset(self, env: MappingEnv) -> None:
        name = "oracle_sweep" if self.oracle else "sweep"
        require_env(env, name + ("_replan" if self.replan else ""))
        if not env.turning and not isinstance(env.sensor, LocalSensor):
            raise ValueError(f"policy {name} sweeps for the local or a turning sensor")
        self.frontier.reset(env)
        self.headings: torch.Tensor | None = None
        if env.turning:
            self.spacing = self.lane_spacing or env.sensor.reach + 1
            patterns, headings = fan_sweep_patterns(env.size, self.spacing)
            self.patterns, self.headings = patterns.to(env.device), headings.to(env.device)
            self.first_pass_cells = len(fan_lanes(env.size, self.spacing)[0]) * env.size
        else:
            radius = env.sensor.radius  # type: ignore[attr-defined]
            self.spacing = self.lane_spacing or 2 * radius + 1
            self.patterns = sweep_lanes(env.size, radius, self.spacing).to(env.device)
            self.first_pass_cells = self.patterns.shape[1]  # one pass: every lane
        if env.num_agents == 1:
            self.pattern = first_pattern(
                self.patterns,
                env.pose,
                env.size,
                self.headings,
                env.heading if env.turning else None,
            )
            self.lane_cells = self.patterns[self.pattern]  # [B, M]
            if self.headings is not None:
                self.lane_headings = self.headings[self.pattern]
        else:  # the lanes split between the drones (the local sensor's patterns)
            self.lane_cells = team_lanes(self.patterns, env.pose, env.size, env.num_agents)
        if self.skip_nats:
            self.view_index, self.view_valid = self.lane_views(env)
        self.next = torch.zeros(len(self.lane_cells), dtype=torch.long, device=env.device)
        self.unreachable = torch.zeros(
            env.num_envs, env.size**2, dtype=torch.bool, device=env.device
        )

    def lane_views(self, env: MappingEnv) -> tuple[torch.Tensor, torch.Tensor]:
        """Where each lane cell's view lies in the map padded by the sensor's reach: flat
        indices `[B·D, M·K]` and which are real `[B·D, M, K]` (a fan's padding is not), for
        the sensor's offsets at the heading the sweep holds there (the one window of a sensor
        that does not turn)."""
        sensor, N = env.sensor, env.size
        reach, cells = sensor.reach, self.lane_cells
        heading = self.lane_headings if self.headings is not None else torch.zeros_like(cells)
        offsets = sensor.offsets.to(env.device)[heading]  # [B·D, M, K, 2]
        rows = (cells // N)[..., None] + reach + offsets[..., 0]
        cols = (cells % N)[..., None] + reach + offsets[..., 1]
        return (rows * (N + 2 * reach) + cols).flatten(1), sensor.valid.to(env.device)[heading]

    def lane_view(self, env: MappingEnv) -> torch.Tensor:
        """The nats in each lane cell's view now (`lane_views`; off the map 0) `[B·D, M]`."""
        reach = env.sensor.reach
        entropy = env.rows_of(env.cell_entropy)  # [B·D, N, N]
        padded = torch.nn.functional.pad(entropy, (reach,) * 4).flatten(1)
        view = padded.gather(1, self.view_index).view(self.view_valid.shape)
        return (view * self.view_valid).sum(-1)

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
            self.in_first_pass = left & reachable
            return self.follow(env, dist, left & reachable, ok)
        lane_cells = self.lane_cells  # [B·D, M]
        order = torch.arange(lane_cells.shape[1], device=env.device)
        ok_rows = env.rows_of(ok)  # each drone's copy of its episode's grids (D = 1: a view)
        lane_belief = env.rows_of(logodds).flatten(1).gather(1, lane_cells)
        if self.carry_on:  # a lane cell stood on just ahead moves the sweep on past it
            ahead = (order >= self.next[:, None]) & (order < self.next[:, None] + self.spacing)
            stood = (lane_belief == -torch.inf) & ahead
            furthest = torch.where(stood, order, -1).amax(1)
            self.next = torch.maximum(self.next, furthest + 1)
        worth = (
            (lane_belief > -torch.inf)
            & ok_rows.flatten(1).gather(1, lane_cells)
            & (order >= self.next[:, None])
        )
        if self.skip_nats:
            worth &= self.lane_view(env) >= self.skip_nats
        left = worth.any(1)
        self.next = torch.where(left, worth.to(torch.uint8).argmax(1), lane_cells.shape[1])
        target = lane_cells.gather(1, self.next.clamp(max=lane_cells.shape[1] - 1)[:, None])[:, 0]
        dist = bfs(one_hot(target, N), ok_rows, until=here)
        # A lane cell the drone cannot reach is skipped for good (from the next step on).
        reachable = torch.isfinite(dist[here])
        self.next = torch.where(left & ~reachable, self.next + 1, self.next)
        left = left & reachable
        self.in_first_pass = left & (self.next < self.first_pass_cells)
        turn = None
        if self.headings is not None:  # face the lane's side before moving on
            at = self.next.clamp(max=lane_cells.shape[1] - 1)[:, None]
            wanted = self.lane_headings.gather(1, at)[:, 0]
            facing = env.heading == wanted
            turn = torch.where(left & ~facing, turn_towards(env.heading, wanted), -1)
        return self.follow(env, dist, left, ok, turn)

    def follow(
        self,
        env: MappingEnv,
        dist: torch.Tensor,
        left: torch.Tensor,
        ok: torch.Tensor,
        turn: torch.Tensor | None = None,
    ) -> torch.Tensor:
        """Along `dist` to the target where a lane cell is `left`, else frontier's nearest
        uncertain cell (looking around first with a sensor that turns); never into a trap;
        a `turn` `[B]` (≥ 0) taken instead of the move; the move noted for the memory.
        `in_lanes` keeps `left` (each row still on its lanes: a planner prior's phase;
        `in_first_pass`, set before, the same on a fan sweep's first pass of lanes only)."""
        self.in_lanes = left
        actions = towards(env, dist, per_row=True)
        if not bool(left.all()):
            if env.num_agents > 1:  # a team's done drones: the gain frontier's assigned targets
                value = pose_value(env, self.frontier.logit)
                done = assigned_moves(env, ok, value, self.frontier.distance_cost, 2)
            else:
                done = nearest_uncertain(env, ok, self.bumps.blocked)
            if env.turning:
                done = look_around(env, done)
            actions = torch.where(left, actions, done)
        if not self.oracle:
            actions = unless_trapped(env, actions, ok, self.bumps.blocked)
        if turn is not None:
            actions = torch.where(turn >= 0, turn, actions)
        self.bumps.record(env, actions)
        return actions
