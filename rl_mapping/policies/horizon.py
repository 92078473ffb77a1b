"""The receding-horizon planner (`policy=horizon`): score every short action sequence by its
exact expected entropy drop, play the first action, plan again.

Built on the shared planning helpers of rl_mapping/policies/planners.py (passability from the
posterior with the prior, failed-move memory, `expected_drop`); for one drone, with the local
sensor (4 moves) or one that turns (the range sensor's fan: 4 moves and 2 turns, the fan's
cells seen where the most likely map leaves their line of sight free).
"""

from __future__ import annotations

import itertools
import math

import torch
import torch.nn.functional as F

from rl_mapping.env import belief
from rl_mapping.env.mapping_env import MOVES, TURNS, MappingEnv
from rl_mapping.env.sensors import NUM_HEADINGS, SENSORS
from rl_mapping.eval_config import PULLS
from rl_mapping.policies.baselines import bfs, first_best
from rl_mapping.policies.planners import (
    FAR,
    SETTLED_LOGIT,
    Bumps,
    expected_drop,
    one_hot,
    passable,
    prior_logit,
    require_env,
    unless_trapped,
)

# A cell is still worth flying to while its entropy is above this (a cell read once has
# 0.50 nats, twice the same way 0.23): the horizon planner's terminal value pulls towards them.
WORTH_NATS = 0.3
# A planned move into a cell believed impassable wastes a step (it only reads again): so
# that the planner never puts off moving, each one costs more than any sequence can gain.
FAILED_MOVE_COST = 1e3
# `move_scores` floors a move's score this many nats below the best move's: far below any
# gain a sequence can make, finite where a failed move's cost would swamp a policy's logits.
SCORE_FLOOR = -50.0


def richest_value(
    entropy: torch.Tensor, ok: torch.Tensor, worth: float, cost: float, radius: int
) -> torch.Tensor:
    """The `richest` pull's value of standing on each cell `[B, N, N]` float64: the best, over
    the passable cells y, of m(y) − `cost` · (passable steps from x to y), where m(y) is the
    entropy above `worth` nats in y's sensor window; −1e9 on impassable cells. `entropy`,
    `ok` `[B, N, N]`. Exact: a target more than max m / cost steps away is worth less than
    standing still (m ≥ 0), so that many rounds of relaxation reach the fixed point; and no
    shortest path in an N×N grid has more than N² − 1 steps, so never more than N² rounds (a
    tiny cost, 1e-300, would otherwise ask for 1e301). A round that changes nothing is the
    fixed point: the relaxation stops there, with the same values (far sooner where rich
    cells lie near: early in an episode, or the fan's wide window)."""
    k = 2 * radius + 1
    rich = torch.where(entropy > worth, entropy, 0.0)
    mass = F.avg_pool2d(rich[:, None], k, 1, radius, count_include_pad=True)[:, 0] * (k * k)
    value = torch.where(ok, mass, -1e9)
    cells = entropy.shape[-1] * entropy.shape[-2]
    reach = k * k * math.log(2) / cost  # inf for a cost that underflows the division
    for _ in range(cells if reach >= cells else math.ceil(reach) + 1):
        p = F.pad(value, (1, 1, 1, 1), value=-1e9)
        best = torch.maximum(
            torch.maximum(p[:, :-2, 1:-1], p[:, 2:, 1:-1]),
            torch.maximum(p[:, 1:-1, :-2], p[:, 1:-1, 2:]),
        )
        relaxed = torch.where(ok, torch.maximum(value, best - cost), -1e9)
        if torch.equal(relaxed, value):
            break
        value = relaxed
    return value


def fan_size(cfg) -> tuple[int, int]:
    """A turning sensor's fan: its most cells K and most line-of-sight cells L (`[12, K, L]`)."""
    blockers = SENSORS[cfg.sensor](cfg).blockers
    return blockers.shape[1], blockers.shape[2]


def move_sequences(horizon: int, actions: int = 4) -> torch.Tensor:
    """Every non-reversing sequence of `horizon` actions (no move straight back, and with the
    turns, actions 4 and 5, no turn straight back), in lexicographic action order:
    4·3^(H−1) rows of moves, 6·5^(H−1) with the turns. `[Q, H]` long."""
    opposite = {0: 1, 1: 0, 2: 3, 3: 2, 4: 5, 5: 4}
    seqs = [
        s
        for s in itertools.product(range(actions), repeat=horizon)
        if all(s[i + 1] != opposite[s[i]] for i in range(horizon - 1))
    ]
    return torch.tensor(seqs)


class Horizon:
    """Receding-horizon planner: score every non-reversing sequence of H actions by the exact
    expected entropy drop of the cells it visits and reads, then execute its first action.

    A sequence is played on the most likely map (`passable`, with failed moves remembered): a
    move into an impassable cell leaves the drone in place and it reads again. A cell the
    drone lands on drops all its entropy; a cell read k times drops `expected_drop(k)`, its
    readings drawn under the posterior with the prior. The terminal value
    −`distance_cost`·(steps from the sequence's end to the nearest passable cell whose entropy
    is still above WORTH_NATS) pulls the drone towards unexplored space when nothing near is
    worth a visit; with `pull="richest"` the terminal is instead `richest_value` of the end
    cell (the most entropy still worth reading in one window, less `distance_cost` per step to
    it), so that the drone heads for the largest unread patch, not the nearest unread cell.
    With `truncate`, the episode's last H − 1 steps score only the moves left, with no
    terminal (a sequence's moves past the episode's end gain nothing).
    A sequence with a move into a cell believed impassable ranks below every sequence with
    fewer (FAILED_MOVE_COST): staying put to read again is never worth a step here, and
    without the cost the planner would put off moving forever. Ties go to the lowest
    sequence (so to the lowest first action).

    With a sensor that turns, the sequences hold the two turns too (6·5^(H−1) of them) and a
    step reads the fan of the heading it leaves: each fan cell whose line of sight is free on
    the most likely map (every cell between passable) is read once, the others not at all.
    The richest pull's window is then the fan's reach on every side (a turn away from any
    heading).
    """

    def __init__(
        self,
        horizon: int = 3,
        distance_cost: float = 0.1,
        pull: str = "nearest",
        truncate: bool = False,
    ):
        if pull not in PULLS:
            raise ValueError(f"pull={pull!r}: choose one of {PULLS}")
        if pull == "richest" and not distance_cost > 0:
            raise ValueError(f"pull='richest' needs distance_cost > 0, got {distance_cost}")
        self.horizon = horizon
        self.distance_cost = distance_cost
        self.pull, self.truncate = pull, truncate
        self.worth_nats = WORTH_NATS  # the terminal pull's targets: cells above this entropy
        self.bumps = Bumps()

    def working_bytes(self, cfg, batch: int) -> int:
        """The peak of `scores`' buffers for `batch` envs of `cfg`: per env and sequence, the
        patch's read counts (float32), their index (int64) and the gains gathered by it
        (float64) over S² = (2(H + r) + 1)² cells; with the local sensor the reads' indices
        (int64) and ones (float32) over H·K cells; with a fan, per state a sequence can be in
        (`reset_fan`), its line of sight (int64 and bool over K·L cells), its fan cells
        (int64, a bool and a float32) and its reads (float32 over S²)."""
        H = self.horizon
        if cfg.sensor == "local":
            r, K = cfg.sensor_radius, (2 * cfg.sensor_radius + 1) ** 2
            side, Q = 2 * (H + r) + 1, len(move_sequences(H))
            return batch * Q * (20 * side * side + 12 * H * K)
        K, L = fan_size(cfg)
        side, Q = 2 * (H + cfg.sensor_range) + 1, len(move_sequences(H, 6))
        states = (2 * H + 1) * (2 * H * H + 2 * H + 3) // 3  # |dr| + |dc| + |dh| ≤ H
        per_state = 9 * K * L + 13 * K + 4 * side * side
        return batch * (Q * 20 * side * side + states * per_state)

    def reset(self, env: MappingEnv) -> None:
        require_env(env, "horizon")
        self.bumps.reset(env)
        self.logit = prior_logit(env.cfg, env.device)
        self.turning = env.turning
        sensor, H = env.sensor, self.horizon
        # the richest pull's window: the sensor's reach (the local window's radius, the fan's
        # range on every side); the patch spans every cell a sequence can read
        self.pull_radius = sensor.reach
        self.reach = reach = H + sensor.reach  # patch radius around the drone
        side = 2 * reach + 1
        self.num_actions = 6 if self.turning else 4
        moves = torch.tensor(MOVES[: self.num_actions])
        self.sequences = move_sequences(H, self.num_actions).to(env.device)  # [Q, H]
        self.deltas = (moves[:, 0] * side + moves[:, 1]).to(env.device)[self.sequences]
        if self.turning:
            self.reset_fan(env.sensor, side)
        else:
            span = torch.arange(-sensor.reach, sensor.reach + 1)
            window = (span[:, None] * side + span[None, :]).reshape(-1)
            self.window = window.to(env.device)  # [K] patch offsets of the sensor window
        self.centre = reach * side + reach
        rel = torch.arange(-reach, reach + 1, device=env.device)
        self.patch_rel = (rel[:, None], rel[None, :])
        # the last steps' planners: horizon h with h steps left, one failed-move memory for all
        self.ends = {h: type(self)(h, 0.0) for h in range(1, H)} if self.truncate else {}
        for end in self.ends.values():
            end.reset(env)
        self.use_memory(self.bumps)

    def reset_fan(self, sensor, side: int) -> None:
        """A turning sensor's tables. The fan by heading as patch offsets (`fan` `[12, K]`, its
        line of sight `sight` `[12, K, L]`, `fan_valid` `[12, K]`); each sequence's net turn
        after each step (`turned` `[Q, H]`); and the states a sequence can be in, a position
        and a net turn (dr, dc, dh) with |dr| + |dc| + |dh| ≤ H (`state_offset`,
        `state_turn` `[S]`; `state_of` looks one up by (dr, dc, dh)): their reads are worked
        out once a step, not once for every sequence that passes through them."""
        device, H = self.sequences.device, self.horizon
        offsets, blockers = sensor.offsets.to(device), sensor.blockers.to(device)
        self.fan = offsets[..., 0] * side + offsets[..., 1]
        self.sight = blockers[..., 0] * side + blockers[..., 1]
        self.fan_valid = sensor.valid.to(device)
        self.turned = torch.tensor(TURNS, device=device)[self.sequences].cumsum(1)
        span = range(-H, H + 1)
        states = [s for s in itertools.product(span, span, span) if sum(map(abs, s)) <= H]
        table = torch.tensor(states, device=device)  # [S, 3]
        self.state_offset = table[:, 0] * side + table[:, 1]
        self.state_turn = table[:, 2]
        width = 2 * H + 1
        self.state_of = torch.full((width**3,), -1, dtype=torch.long, device=device)
        key = ((table[:, 0] + H) * width + table[:, 1] + H) * width + table[:, 2] + H
        self.state_of[key] = torch.arange(len(states), device=device)

    def active(self, env: MappingEnv) -> Horizon:
        """The planner of this step: itself, or with `truncate` in the episode's last H − 1
        steps the one whose horizon is the steps left."""
        return self.ends.get(env.episode_length - env.t, self)

    def patch(self, grid: torch.Tensor, pose: torch.Tensor, outside: float) -> torch.Tensor:
        """The `(2·reach + 1)²` cells of `grid` `[B, N, N]` around each pose, flattened;
        `outside` off the map. → `[B, side²]`."""
        r = self.reach
        padded = F.pad(grid, (r, r, r, r), value=outside)
        rows = pose[:, 0, None, None] + r + self.patch_rel[0]
        cols = pose[:, 1, None, None] + r + self.patch_rel[1]
        flat = (rows * padded.shape[-1] + cols).flatten(1)
        return padded.flatten(1).gather(1, flat)

    def scores(self, env: MappingEnv) -> torch.Tensor:
        """Score of every action sequence `[B, Q]`: expected drop + terminal value."""
        sensor = env.sensor
        logodds, pose = env.belief_logodds.double(), env.pose
        blocked = self.bumps.blocked
        ok = passable(logodds, self.logit, blocked)
        entropy = belief.entropy_from_logodds(logodds)
        if self.pull == "nearest":  # exact wherever a sequence can end: within H moves
            here = one_hot(env.cell_index(), env.size)
            worth = entropy > self.worth_nats
            to_go = bfs(worth & ok, ok, until=here, beyond=self.horizon).clamp(max=FAR)
            pull = -self.distance_cost * self.patch(to_go, pose, FAR)
        else:
            radius = self.pull_radius
            value = richest_value(entropy, ok, self.worth_nats, self.distance_cost, radius)
            pull = self.patch(value, pose, 0.0)
        lo = self.patch(logodds, pose, torch.inf)  # [B, S²]
        ok_patch = self.patch(ok.to(torch.uint8), pose, 0).bool()

        # Play every sequence: positions [B, Q, H] as patch indices (a fan's headings follow
        # from the turns alone: `fan_counts`).
        B, (Q, H) = len(pose), self.sequences.shape
        at = torch.full((B, Q), self.centre, dtype=torch.long, device=env.device)
        positions = []
        failures = torch.zeros(B, Q, device=env.device)
        for h in range(H):
            aim = at + self.deltas[:, h]  # a turn aims at its own cell, which is passable
            moved = ok_patch.gather(1, aim)
            at = torch.where(moved, aim, at)
            failures += ~moved
            positions.append(at)
        pos = torch.stack(positions, 2)
        if self.turning:
            counts = self.fan_counts(env.heading, pos, ok_patch)
        else:
            reads = (pos[..., None] + self.window).view(B, Q, -1)
            counts = torch.zeros(B, Q, lo.shape[1], device=env.device)
            counts.scatter_add_(2, reads, torch.ones_like(reads, dtype=counts.dtype))
        # A cell landed on drops all its entropy, whatever it reads: its count becomes H + 1.
        counts.scatter_(2, pos, float(H + 1))

        logit = self.logit  # a structured prior's cells: patched like the belief
        if isinstance(logit, torch.Tensor):
            logit = self.patch(logit.expand(B, -1, -1), pose, SETTLED_LOGIT)
        p_true = belief.logodds_to_prob(lo + logit)
        # each patch cell's drop by its count `[B, H + 2, S²]`: 0 unread, read k times, landed
        drops = [
            expected_drop(lo, k, sensor.logodds_step, sensor.accuracy, p_true) for k in range(H + 1)
        ]
        drops.append(belief.entropy_from_logodds(lo))
        gain = torch.stack(drops, 1).gather(1, counts.long())  # [B, Q, S²]
        terminal = pull.gather(1, pos[..., -1])
        if self.pull == "nearest" and not self.turning:  # the order of sums its records have
            return gain.sum(-1) + terminal - FAILED_MOVE_COST * failures
        return gain.sum(-1) - FAILED_MOVE_COST * failures + terminal

    def fan_counts(
        self, heading: torch.Tensor, pos: torch.Tensor, ok_patch: torch.Tensor
    ) -> torch.Tensor:
        """How often each sequence reads each patch cell `[B, Q, S²]` float32, for a sensor
        that turns: the drones' headings now `[B]`, the sequences' positions `[B, Q, H]` (patch
        indices), `ok_patch` `[B, S²]` (the most likely map). A step reads the fan cells (not
        padding) whose every cell between is passable. Each state's reads `[B, S, S²]` once,
        then (visits of each state `[B, Q, S]`) @ (its reads): a batched matrix product."""
        B, Q, H = pos.shape
        side, width = 2 * self.reach + 1, 2 * H + 1
        dr, dc = pos // side - self.reach, pos % side - self.reach
        key = ((dr + H) * width + dc + H) * width + self.turned + H
        state = self.state_of[key]  # [B, Q, H]
        facing = (heading[:, None] + self.state_turn) % NUM_HEADINGS  # [B, S]
        at = (self.centre + self.state_offset)[None, :, None]  # [1, S, 1]
        cells = at + self.fan[facing]  # [B, S, K]
        between = at[..., None] + self.sight[facing]  # [B, S, K, L]
        clear = ok_patch.gather(1, between.view(B, -1)).view(between.shape).all(-1)
        seen = (self.fan_valid[facing] & clear).float()
        reads = torch.zeros(B, len(self.state_turn), side * side, device=pos.device)
        reads.scatter_add_(2, cells, seen)
        visits = torch.zeros(B, Q, len(self.state_turn), device=pos.device)
        visits.scatter_add_(2, state, torch.ones_like(state, dtype=visits.dtype))
        return torch.bmm(visits, reads)

    def move_scores(self, env: MappingEnv) -> torch.Tensor:
        """Each first action's best sequence score minus the best of all, in nats `[B, A]`
        float32 (A = 4 moves, 6 with the turns; 0 for the best action, ≤ 0 else; at most
        SCORE_FLOOR below it, so that a move into a cell believed impassable stays finite).
        Call after `bumps.update(env)`."""
        planner = self.active(env)
        scores = planner.scores(env)  # [B, Q]
        first = planner.sequences[:, 0].expand(len(scores), -1)
        A = planner.num_actions
        best = torch.full((len(scores), A), -torch.inf, dtype=scores.dtype, device=env.device)
        best = best.scatter_reduce(1, first, scores, "amax")
        return (best - best.max(1, keepdim=True).values).clamp(min=SCORE_FLOOR).float()

    def use_memory(self, bumps: Bumps) -> None:
        """Plan with `bumps`, another planner's failed-move memory that it keeps up to date
        (policies.handover: the sweep's, while the search waits for its turn)."""
        self.bumps = bumps
        for end in self.ends.values():
            end.bumps = bumps

    def plan(self, env: MappingEnv) -> torch.Tensor:
        """The first action of each drone's best sequence `[B]` (never into a trap), from the
        memory as it stands: `__call__` updates it first and notes the move after."""
        planner = self.active(env)
        best = first_best(planner.scores(env))
        actions = planner.sequences[best, 0]
        ok = passable(env.belief_logodds, self.logit, self.bumps.blocked)
        return unless_trapped(env, actions, ok, self.bumps.blocked)

    def __call__(self, env: MappingEnv) -> torch.Tensor:
        self.bumps.update(env)
        actions = self.plan(env)
        self.bumps.record(env, actions)
        return actions
