"""Hand-made policies. Each maps the env's current state to actions `[B·D]`, batched.

A policy is any callable `(env) -> actions [B·D] long` (one per drone; D = 1: one per env);
`rl_mapping.policies.registry.POLICIES`, the one registry, names them for
`evaluate.py policy=<name>`.
They read the belief,
never the true map. With several drones, myopic and infogain choose greedily drone by drone
(`one_target_each`); random and frontier choose for each drone on its own.
"""

from __future__ import annotations

from collections.abc import Callable

import torch
import torch.nn.functional as F

from rl_mapping.env import belief
from rl_mapping.env.mapping_env import MappingEnv
from rl_mapping.env.sensors import NUM_HEADINGS, LocalSensor

Policy = Callable[[MappingEnv], torch.Tensor]

# Scores closer than this count as tied (ties go to the lowest action index), so that sums
# of equal entropies taken in another order do not break a tie by rounding.
TIE_TOLERANCE = 1e-9


def first_best(scores: torch.Tensor) -> torch.Tensor:
    """`[B, A]` scores → `[B]` index of the highest, ties (within TIE_TOLERANCE) to the lowest."""
    best = scores.max(1, keepdim=True).values
    return (scores >= best - TIE_TOLERANCE).to(torch.uint8).argmax(1)


def box_sum(grid: torch.Tensor, radius: int) -> torch.Tensor:
    """Sum over the (2r+1)² window around each cell, cells off the map counting 0.
    `[B, N, N]` → `[B, N, N]`."""
    # Separable sums of shifted slices: a loop over the 2r+1 offsets, exact in any dtype (a
    # float64 conv2d has no fast kernel on the CPU).
    n, span = grid.shape[-1], 2 * radius + 1
    padded = F.pad(grid, (radius, radius, radius, radius))
    rows = padded[:, 0:n, :]
    for i in range(1, span):
        rows = rows + padded[:, i : i + n, :]
    total = rows[:, :, 0:n]
    for j in range(1, span):
        total = total + rows[:, :, j : j + n]
    return total


def at_targets(
    env: MappingEnv, grid: torch.Tensor, outside: float, moves: int, per_row: bool = False
) -> torch.Tensor:
    """Value of `grid` `[B, N, N]` (or each drone's own `[B·D, N, N]` with `per_row`) at the
    cell each of the first `moves` actions of each drone aims at (`outside` where it leaves
    the map) → `[B·D, moves]`."""
    padded = F.pad(grid if per_row else env.rows_of(grid), (1, 1, 1, 1), value=outside)
    side = env.size + 2
    deltas = env.moves[:moves]  # [A, 2] (row, col)
    target = env.pose[:, None, :] + deltas[None] + 1  # [B·D, A, 2] in padded coordinates
    return padded.flatten(1).gather(1, target[..., 0] * side + target[..., 1])


def one_target_each(env: MappingEnv, scores: torch.Tensor) -> torch.Tensor:
    """Best action of each drone, `[B·D, A]` scores → `[B·D]`, ties to the lowest action.

    Drones choose in index order; an action whose target cell an earlier drone of the same
    episode has chosen is ruled out (two drones would read the same cells twice). If all are,
    the drone takes action 0. A loop over the D drones, not over envs.
    """
    if env.num_agents == 1:
        return first_best(scores)
    scores = env.episode_of_row(scores)  # [B, D, A]
    targets = env.episode_of_row(env.cell[:, None] + env.move_offsets[None, : scores.shape[-1]])
    chosen: list[torch.Tensor] = []  # [B] target cells of the drones before
    actions = []
    for d in range(env.num_agents):
        mine = scores[:, d]
        for cell in chosen:
            mine = mine.masked_fill(targets[:, d] == cell[:, None], -torch.inf)
        action = first_best(mine)
        actions.append(action)
        chosen.append(targets[:, d].gather(1, action[:, None])[:, 0])
    return torch.stack(actions, 1).view(-1)


def myopic_scores(env: MappingEnv) -> torch.Tensor:
    """The paper's myopic baseline, as the released code computes it. `[B·D, 4]`.

    score(a) = (1 − p_occupied(target)) × Σ H/ln 2 over the 8 neighbours of the target (its
    3×3 window without its centre; cells off the map count 0). A target off the map has
    p_occupied = 1, so score 0. A heuristic, not the exact expected information gain.
    """
    logodds = env.belief_logodds.double()
    bits = belief.entropy_from_logodds(logodds) / belief.LN2
    neighbours = box_sum(bits, 1) - bits
    p_free = 1.0 - belief.logodds_to_prob(logodds)
    return at_targets(env, p_free, 0.0, 4) * at_targets(env, neighbours, 0.0, 4)


def footprint_sum(
    env: MappingEnv, values: torch.Tensor, origin: torch.Tensor, heading: torch.Tensor
) -> torch.Tensor:
    """Sum of `values` `[B, P²]` (padded grid) over the cells a turning sensor would see from
    cells `origin` at headings `heading` (both `[B·D, A]`) → `[B·D, A]`. A cell counts as seen
    when no cell on its line of sight is believed occupied (p > 0.5)."""
    B = env.num_envs
    footprint = env.sensor_offsets[heading]  # [B·D, A, K]
    blockers = env.sensor_blockers[heading]  # [B·D, A, K, L]
    cells = (origin[..., None] + footprint).view(B, -1)
    between = (origin[..., None, None] + blockers).view(B, -1)
    hidden = (env.logodds > 0).gather(1, between).view(*blockers.shape).any(-1)
    gathered = values.gather(1, cells).view(footprint.shape)
    return torch.where(env.sensor_valid[heading] & ~hidden, gathered, 0.0).sum(-1)


def headings_after(env: MappingEnv) -> torch.Tensor:
    """Each drone's heading after each action `[B·D, A]`."""
    return (env.heading[:, None] + env.turns[None]) % NUM_HEADINGS


def footprint_scores(env: MappingEnv) -> torch.Tensor:
    """Myopic score for a sensor that turns: the expected entropy drop (`expected_cell_gain`)
    of the cells its footprint would see after each action, at the heading the action leaves,
    from the target if the move succeeds (prob 1 − p_target), else from here. `[B·D, A]`."""
    sensor = env.sensor
    gain = expected_cell_gain(env.logodds, sensor.logodds_step, sensor.accuracy)  # [B, P²]
    heading = headings_after(env)
    here = env.cell[:, None].expand(-1, env.num_actions)
    target = here + env.move_offsets[None]
    p_target = belief.logodds_to_prob(env.rows_of(env.logodds).gather(1, target))
    target = torch.where(p_target == 1.0, here, target)  # outside: the footprint would be too
    return (1.0 - p_target) * footprint_sum(env, gain, target, heading) + (
        p_target * footprint_sum(env, gain, here, heading)
    )


def myopic(env: MappingEnv) -> torch.Tensor:
    """Highest myopic score, ties to the lowest action; every score 0 gives action 0.
    The paper's score (`myopic_scores`) for sensors that ignore the heading, the footprint's
    entropy (`footprint_scores`) for those that turn."""
    scores = footprint_scores(env) if env.turning else myopic_scores(env)
    return one_target_each(env, scores)


def expected_cell_gain(logodds: torch.Tensor, step: float, accuracy: float) -> torch.Tensor:
    """Expected entropy drop of each cell from one reading, in nats. `[...]` → `[...]`.

    A reading says "occupied" with probability q = p·acc + (1 − p)(1 − acc) under the
    belief p, and moves the log-odds by +step, else by −step; so
    E[H after] = q·H(l + step) + (1 − q)·H(l − step). Certain cells (l = ±inf) gain 0.
    """
    p = belief.logodds_to_prob(logodds)
    q = p * accuracy + (1.0 - p) * (1.0 - accuracy)
    certain = torch.isinf(logodds)
    up = torch.where(certain, logodds, logodds + step)
    down = torch.where(certain, logodds, logodds - step)
    after = q * belief.entropy_from_logodds(up) + (1.0 - q) * belief.entropy_from_logodds(down)
    return belief.entropy_from_logodds(logodds) - after


def infogain_scores(env: MappingEnv) -> torch.Tensor:
    """Exact one-step expected information gain of every action (paper Section 2.2).
    `[B·D, A]`, each drone's as if it moved alone.

    IG(a) = H(b_t) − E[H(b_{t+1}) | a] = Σ_{x'} P(x' | x, a) · E_z[H(b_t) − H(b_{t+1}) | x'].
    The move to target t succeeds with probability 1 − p_t (p_t = 1 off the map), else the
    robot stays at x. From a pose y the sensor reads each cell of its window once,
    independently, and y itself becomes known free, so by independence of cells
        G(y) = H(y) + Σ_{i ∈ W(y), i ≠ y} g_i,
    with g_i the closed-form expected drop of one reading (`expected_cell_gain`); cells off
    the map have g = 0. Then IG(a) = (1 − p_t) G(t) + p_t G(x). The sum over the 2^|W|
    joint readings collapses to |W| two-term sums, which is what makes it cheap.
    """
    sensor = env.sensor
    if not isinstance(sensor, LocalSensor):
        raise ValueError(f"policy infogain needs env.sensor=local, not {env.cfg.sensor!r}")
    logodds = env.belief_logodds.double()
    entropy = belief.entropy_from_logodds(logodds)
    gain = expected_cell_gain(logodds, sensor.logodds_step, sensor.accuracy)
    from_pose = box_sum(gain, sensor.radius) - gain + entropy  # G(y) `[B, N, N]`
    p_occ = belief.logodds_to_prob(logodds)
    moves = env.num_actions
    g_target = at_targets(env, from_pose, 0.0, moves)
    p_target = at_targets(env, p_occ, 1.0, moves)
    here = (env.pose[:, 0] * env.size + env.pose[:, 1])[:, None]
    g_here = env.rows_of(from_pose.flatten(1)).gather(1, here)
    return (1.0 - p_target) * g_target + p_target * g_here


def infogain(env: MappingEnv) -> torch.Tensor:
    """Greedy on the exact one-step expected information gain, ties to the lowest action."""
    return one_target_each(env, infogain_scores(env))


def random(env: MappingEnv) -> torch.Tensor:
    """Uniform over the 4 moves, from the episode's own policy stream (env.action_noise)."""
    return (env.action_noise() * 4).long().clamp_(max=3)


# A cell is uncertain while |log-odds| < 1 (0.27 < p < 0.73): with the paper's sensor, a
# cell no reading has settled, whose log-odds is still 0.
UNCERTAIN_LOGODDS = 1.0


def bfs(
    sources: torch.Tensor,
    passable_cells: torch.Tensor,
    until: torch.Tensor | None = None,
    beyond: int = 0,
) -> torch.Tensor:
    """Steps from each cell to the nearest source, moving through passable cells. `[B, N, N]`
    bool each → `[B, N, N]` float32 (inf: no source reachable).

    Sources are at distance 0 whatever their passability (a target may be unknown); another
    cell is reached only if passable. Written as 4-neighbour min-plus relaxation of the whole
    batch at once, repeated until nothing changes (at most N² rounds). Round k settles every
    cell at distance k, so with `until` (one cell per grid, `[B, N, N]` bool) the search
    stops once every grid's `until` cell is reached: the distances of its neighbours on a
    shortest path are then exact, which is all a move towards the sources needs; `beyond`
    more rounds make exact every cell within `beyond` moves of the `until` cells as well.
    """
    dist = torch.where(sources, 0.0, torch.inf)
    extra = None
    for _ in range(sources.shape[-1] * sources.shape[-2]):
        if until is not None and extra is None and bool(torch.isfinite(dist[until]).all()):
            extra = beyond
        if extra is not None:
            if extra == 0:
                break
            extra -= 1
        padded = F.pad(dist, (1, 1, 1, 1), value=torch.inf)
        nearest = torch.minimum(
            torch.minimum(padded[:, :-2, 1:-1], padded[:, 2:, 1:-1]),
            torch.minimum(padded[:, 1:-1, :-2], padded[:, 1:-1, 2:]),
        )
        relaxed = torch.where(passable_cells, torch.minimum(dist, nearest + 1), dist)
        if torch.equal(relaxed, dist):  # a policy may sync; the env's step never does
            break
        dist = relaxed
    return dist


def frontier_distance(logodds: torch.Tensor) -> torch.Tensor:
    """Steps from each cell to the nearest uncertain cell over the most likely map. `[B, N, N]`.

    Most likely map: a cell is passable when p ≤ 0.5 (log-odds ≤ 0). A multi-source
    breadth-first search (`bfs`) from every uncertain cell; cells that cannot reach one get
    inf. The cells at distance 1 are Yamauchi's frontier: known free, next to the unknown.
    """
    return bfs(logodds.abs() < UNCERTAIN_LOGODDS, logodds <= 0)


def frontier(env: MappingEnv) -> torch.Tensor:
    """Frontier-based exploration (Yamauchi 1997), replanned every step: move to the
    neighbour closest to the nearest uncertain cell on the most likely map; ties to the
    lowest action, and action 0 when nothing uncertain is reachable. A sensor that turns
    first turns towards uncertain cells it could see from here (`look_around`).

    The rule of the first table (policy=frontier_classic): `planners.Frontier` is the
    stronger one (passability with the prior, failed moves remembered)."""
    dist = frontier_distance(env.belief_logodds)
    to_go = at_targets(env, dist, torch.inf, 4)  # off the map: never
    move = first_best(-to_go.clamp(max=1e9))  # inf would tie with inf: clamp first
    return look_around(env, move) if env.turning else move


def look_around(env: MappingEnv, move: torch.Tensor) -> torch.Tensor:
    """For a sensor that turns: if another heading would see more uncertain cells from here
    than the current one, turn towards it the short way (4: left, 5: right), else `move`
    `[B·D]`. Turning only to strictly more keeps it from dithering."""
    H = NUM_HEADINGS
    uncertain = (env.logodds.abs() < UNCERTAIN_LOGODDS).float()
    turns = torch.arange(H, device=env.cell.device)  # left by 0 … H − 1 steps of 30°
    heading = (env.heading[:, None] + turns) % H  # [B·D, H]
    seen = footprint_sum(env, uncertain, env.cell[:, None].expand_as(heading), heading)
    steps = torch.minimum(turns, H - turns).float()  # turning the short way round
    best = first_best(seen - 1e-3 * steps)  # most cells; the nearest heading of those
    look = (seen.gather(1, best[:, None])[:, 0] > seen[:, 0]) & (best > 0)
    return torch.where(look, torch.where(best <= H // 2, 4, 5), move)


def sample(probs: torch.Tensor, uniform: torch.Tensor) -> torch.Tensor:
    """Draw from categorical `probs` `[B, A]` by inverting its CDF at `uniform` `[B]`.

    Used for agents so that their draws, like the baselines', come from the episode's own
    stream and not from the batch's."""
    cdf = probs.cumsum(1)
    return (uniform[:, None] >= cdf).sum(1).clamp_(max=probs.shape[1] - 1)
