"""The receding-horizon planner (`policy=horizon`): score every short move sequence by its
exact expected entropy drop, play the first move, plan again.

Built on the shared planning helpers of rl_mapping/policies/planners.py (passability from the
posterior with the prior, failed-move memory, `expected_drop`); for one drone and the local
sensor.
"""

from __future__ import annotations

import itertools
import math

import torch
import torch.nn.functional as F

from rl_mapping.env import belief
from rl_mapping.env.mapping_env import MappingEnv
from rl_mapping.env.sensors import LocalSensor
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
    tiny cost, 1e-300, would otherwise ask for 1e301)."""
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
        value = torch.where(ok, torch.maximum(value, best - cost), -1e9)
    return value


def move_sequences(horizon: int) -> torch.Tensor:
    """Every non-reversing sequence of `horizon` moves (no move straight back), in
    lexicographic action order: 4·3^(H−1) rows. `[Q, H]` long."""
    opposite = {0: 1, 1: 0, 2: 3, 3: 2}
    seqs = [
        s
        for s in itertools.product(range(4), repeat=horizon)
        if all(s[i + 1] != opposite[s[i]] for i in range(horizon - 1))
    ]
    return torch.tensor(seqs)


class Horizon:
    """Receding-horizon planner: score every non-reversing sequence of H moves by the exact
    expected entropy drop of the cells it visits and reads, then execute its first move.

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
        patch's read counts (float32), gains (float64, twice while one replaces the other),
        a mask and the landed cells (bool) over S² = (2(H + r) + 1)² cells, and the reads'
        indices (int64) and ones (float32) over H·K cells."""
        H, r = self.horizon, cfg.sensor_radius
        side, K = 2 * (H + r) + 1, (2 * r + 1) ** 2
        Q = 4 * 3 ** (H - 1)
        return batch * Q * ((4 + 8 + 8 + 1 + 1) * side * side + (8 + 4) * H * K)

    def reset(self, env: MappingEnv) -> None:
        require_env(env, "horizon")
        self.bumps.reset(env)
        self.logit = prior_logit(env.cfg, env.device)
        H, radius = self.horizon, env.sensor.radius  # type: ignore[attr-defined]
        self.reach = reach = H + radius  # patch radius around the drone
        side = 2 * reach + 1
        moves = torch.tensor([[1, 0], [-1, 0], [0, 1], [0, -1]])
        self.sequences = move_sequences(H).to(env.device)  # [Q, H]
        self.deltas = (moves[:, 0] * side + moves[:, 1]).to(env.device)[self.sequences]
        span = torch.arange(-radius, radius + 1)
        window = (span[:, None] * side + span[None, :]).reshape(-1)
        self.window = window.to(env.device)  # [K] patch offsets of the sensor window
        self.centre = reach * side + reach
        rel = torch.arange(-reach, reach + 1, device=env.device)
        self.patch_rel = (rel[:, None], rel[None, :])
        # the last steps' planners: horizon h with h steps left, one failed-move memory for all
        self.ends = {h: Horizon(h, 0.0) for h in range(1, H)} if self.truncate else {}
        for end in self.ends.values():
            end.reset(env)
            end.bumps = self.bumps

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
        """Score of every move sequence `[B, Q]`: expected drop + terminal value."""
        sensor = env.sensor
        assert isinstance(sensor, LocalSensor)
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
            value = richest_value(entropy, ok, self.worth_nats, self.distance_cost, sensor.radius)
            pull = self.patch(value, pose, 0.0)
        lo = self.patch(logodds, pose, torch.inf)  # [B, S²]
        ok_patch = self.patch(ok.to(torch.uint8), pose, 0).bool()

        # Play every sequence: positions [B, Q, H] as patch indices.
        B, (Q, H) = len(pose), self.sequences.shape
        at = torch.full((B, Q), self.centre, dtype=torch.long, device=env.device)
        positions = []
        failures = torch.zeros(B, Q, device=env.device)
        for h in range(H):
            aim = at + self.deltas[:, h]
            moved = ok_patch.gather(1, aim)
            at = torch.where(moved, aim, at)
            failures += ~moved
            positions.append(at)
        pos = torch.stack(positions, 2)
        reads = (pos[..., None] + self.window).view(B, Q, -1)
        counts = torch.zeros(B, Q, lo.shape[1], device=env.device)
        counts.scatter_add_(2, reads, torch.ones_like(reads, dtype=counts.dtype))
        landed = torch.zeros(B, Q, lo.shape[1], dtype=torch.bool, device=env.device)
        landed.scatter_(2, pos, True)

        logit = self.logit  # a structured prior's cells: patched like the belief
        if isinstance(logit, torch.Tensor):
            logit = self.patch(logit.expand(B, -1, -1), pose, SETTLED_LOGIT)
        p_true = belief.logodds_to_prob(lo + logit)
        gain = torch.zeros(B, Q, lo.shape[1], dtype=torch.float64, device=env.device)
        for k in range(1, H + 1):
            drop_k = expected_drop(lo, k, sensor.logodds_step, sensor.accuracy, p_true)
            gain = torch.where(counts == k, drop_k[:, None, :], gain)
        gain = torch.where(landed, belief.entropy_from_logodds(lo)[:, None, :], gain)
        terminal = pull.gather(1, pos[..., -1])
        if self.pull == "nearest":  # each pull's order of sums: its records' bits
            return gain.sum(-1) + terminal - FAILED_MOVE_COST * failures
        return gain.sum(-1) - FAILED_MOVE_COST * failures + terminal

    def move_scores(self, env: MappingEnv) -> torch.Tensor:
        """Each first move's best sequence score minus the best of all, in nats `[B, 4]`
        float32 (0 for the best move, ≤ 0 else; at most SCORE_FLOOR below it, so that a move
        into a cell believed impassable stays finite). Call after `bumps.update(env)`."""
        planner = self.active(env)
        scores = planner.scores(env)  # [B, Q]
        first = planner.sequences[:, 0].expand(len(scores), -1)
        best = torch.full((len(scores), 4), -torch.inf, dtype=scores.dtype, device=env.device)
        best = best.scatter_reduce(1, first, scores, "amax")
        return (best - best.max(1, keepdim=True).values).clamp(min=SCORE_FLOOR).float()

    def __call__(self, env: MappingEnv) -> torch.Tensor:
        self.bumps.update(env)
        planner = self.active(env)
        best = first_best(planner.scores(env))
        actions = planner.sequences[best, 0]
        ok = passable(env.belief_logodds, self.logit, self.bumps.blocked)
        actions = unless_trapped(env, actions, ok, self.bumps.blocked)
        self.bumps.record(env, actions)
        return actions
