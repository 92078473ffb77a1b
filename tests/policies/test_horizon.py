"""rl_mapping/policies/horizon.py: the richest pull's relaxation bound, and the planner's
working memory as the evaluation's estimate counts it."""

import math
from collections import deque

import pytest
import torch

from rl_mapping.config import ConfigError, EnvConfig
from rl_mapping.env.mapping_env import MappingEnv
from rl_mapping.eval_config import PolicyConfig
from rl_mapping.learners.acting import Searched
from rl_mapping.policies.horizon import Horizon, richest_value
from rl_mapping.policies.registry import make_policy


def slow_richest(entropy, ok, worth, cost):
    """max over passable y reachable from x of (entropy above `worth` in y's 3×3 window) −
    cost · (BFS steps from x to y), cell by cell in Python; −1e9 on impassable cells."""
    B, N, _ = entropy.shape
    out = torch.full((B, N, N), -1e9, dtype=torch.float64)
    for b in range(B):
        rich = torch.where(entropy[b] > worth, entropy[b], 0.0)
        mass = [[float(rich[max(r - 1, 0) : r + 2, max(c - 1, 0) : c + 2].sum()) for c in range(N)]
                for r in range(N)]  # fmt: skip
        for r0 in range(N):
            for c0 in range(N):
                if not ok[b, r0, c0]:
                    continue
                dist, queue = {(r0, c0): 0}, deque([(r0, c0)])
                while queue:
                    r, c = queue.popleft()
                    for dr, dc in ((1, 0), (-1, 0), (0, 1), (0, -1)):
                        q = (r + dr, c + dc)
                        if 0 <= q[0] < N and 0 <= q[1] < N and ok[b, q[0], q[1]] and q not in dist:
                            dist[q] = dist[(r, c)] + 1
                            queue.append(q)
                out[b, r0, c0] = max(mass[r][c] - cost * d for (r, c), d in dist.items())
    return out


def open_env(episode_length: int = 20) -> MappingEnv:
    env = MappingEnv(EnvConfig(size=9, episode_length=episode_length), 2)
    env.reset(seed=0, maps=torch.zeros(2, 9, 9, dtype=torch.bool), poses=torch.tensor([[4, 4]] * 2))
    return env


def test_a_tiny_distance_cost_relaxes_at_most_n_squared_rounds():
    gen = torch.Generator().manual_seed(0)
    entropy = torch.rand(2, 7, 7, generator=gen, dtype=torch.float64) * 0.69
    ok = torch.rand(2, 7, 7, generator=gen) > 0.2
    for tiny in (1e-300, 5e-324):  # ⌈9 ln 2 / cost⌉ would be 6e300 rounds, or overflow
        value = richest_value(entropy, ok, 0.3, tiny, 1)
        exact = richest_value(entropy, ok, 0.3, 1e-9, 1)  # converged: at most 49 rounds anyway
        assert torch.allclose(value, exact, atol=1e-6)
    PolicyConfig(name="horizon", pull="richest", distance_cost=5e-324)  # accepted: it finishes


def peak_bytes(planner, env) -> int:
    """The peak of the bytes torch's allocator holds during one `scores` call (the profiler's
    per-op allocations summed in time order)."""
    from torch.profiler import ProfilerActivity, profile

    with profile(activities=[ProfilerActivity.CPU], profile_memory=True) as prof:
        planner.scores(env)
    live = peak = 0
    for event in sorted(prof.events(), key=lambda e: e.time_range.start):
        live += event.self_cpu_memory_usage
        peak = max(peak, live)
    return peak


def test_the_working_memory_estimate_matches_what_a_search_allocates():
    """The peak during one `scores` call at H = 5 on 200 envs: 256 MB, estimated 254; with the
    range sensor's fan at H = 3 on 50 envs 46 MB, estimated 53."""
    env = MappingEnv(EnvConfig(), 200)
    env.reset(seed=0)
    planner = Horizon(5)
    planner.reset(env)
    planner.bumps.update(env)
    env.step(torch.zeros(200, dtype=torch.long))
    peak, estimate = peak_bytes(planner, env), planner.working_bytes(EnvConfig(), 200)
    assert 0.9 * estimate < peak < 1.1 * estimate, (peak, estimate)
    fan = EnvConfig(sensor="range", num_actions=6)
    env = MappingEnv(fan, 50)
    env.reset(seed=0)
    planner = Horizon(3)
    planner.reset(env)
    peak, estimate = peak_bytes(planner, env), planner.working_bytes(fan, 50)
    assert 0.8 * estimate < peak < 1.0 * estimate, (peak, estimate)  # a little over


def test_the_richest_value_matches_a_slow_reference():
    g = torch.Generator().manual_seed(3)
    entropy = torch.rand(3, 9, 9, generator=g, dtype=torch.float64) * math.log(2)
    ok = torch.rand(3, 9, 9, generator=g) > 0.25
    for cost in (0.3, 0.05):
        got = richest_value(entropy, ok, 0.3, cost, radius=1)
        torch.testing.assert_close(got, slow_richest(entropy, ok, 0.3, cost), rtol=0, atol=1e-9)


def test_the_richest_value_by_hand():
    # a 1×7 corridor, all read down to 0.2 nats but one unread cell (ln 2) at the far end
    entropy = torch.full((1, 1, 7), 0.2, dtype=torch.float64)
    entropy[0, 0, 6] = math.log(2)
    ok = torch.ones(1, 1, 7, dtype=torch.bool)
    value = richest_value(entropy, ok, 0.3, 0.1, radius=1)[0, 0]
    # the window of cells 5 and 6 holds ln 2 (the 0.2s are below 0.3): ln 2 − 0.1 · steps to 5
    want = [max(math.log(2) - 0.1 * (5 - c), 0.0) for c in range(6)] + [math.log(2)]
    assert value.tolist() == pytest.approx(want)


def test_the_last_steps_plan_only_the_moves_left():
    env = open_env()
    planner = Horizon(4, 0.3, pull="richest", truncate=True)
    planner.reset(env)
    for t, horizon in ((0, 4), (16, 4), (17, 3), (18, 2), (19, 1)):
        env.t = t
        active = planner.active(env)
        assert active.horizon == horizon and active.bumps is planner.bumps
        assert planner.move_scores(env).shape == (2, 4)
    assert planner(env).shape == (2,)


def test_beta_runs_on_a_line_from_the_first_step_to_the_last():
    env = open_env(episode_length=300)
    searched = Searched(lambda obs: (obs.new_zeros(len(obs), 4), None), 1.0, weight_final=4.0)
    for t, beta in ((0, 1.0), (150, 2.5), (300, 4.0)):
        env.t = t
        assert searched.weight_at(env) == pytest.approx(beta)
    assert Searched(None, 2.0).weight_at(env) == 2.0  # no final weight: constant


def test_the_richest_pull_without_a_cost_and_a_wrong_pull_are_named():
    with pytest.raises(ConfigError, match="policy.pull"):
        PolicyConfig(name="horizon", pull="farthest")
    with pytest.raises(ConfigError, match="policy.distance_cost"):
        PolicyConfig(name="horizon", pull="richest", distance_cost=0.0)
    with pytest.raises(ConfigError, match="policy.search_weight_final"):
        PolicyConfig(name="checkpoint", path="x", search_weight_final=4.0)  # no search
    with pytest.raises(ValueError, match="pull"):
        Horizon(3, 0.1, pull="farthest")


def test_the_horizon_planner_takes_the_pull_and_truncation_from_the_config():
    planner = make_policy("horizon", PolicyConfig(name="horizon", pull="richest", truncate=True))
    assert (planner.pull, planner.truncate) == ("richest", True)


def slow_fan_scores(env, planner) -> list[float]:
    """Every sequence's score for env 0 by playing it cell by cell in Python on the most
    likely map (the planner's passability): moves that fail stay put, turns change the
    heading, each step reads the fan cells whose every cell between is passable; landed cells
    drop all their entropy, a cell read k times `expected_drop(k)`, plus the richest pull's
    value of the end cell."""
    from rl_mapping.env import belief
    from rl_mapping.env.mapping_env import MOVES, TURNS
    from rl_mapping.policies.planners import expected_drop, passable

    sensor, N = env.sensor, env.size
    logodds = env.belief_logodds.double()[0]
    ok = passable(logodds, planner.logit, planner.bumps.blocked[0])
    entropy = belief.entropy_from_logodds(logodds)
    pull = richest_value(entropy[None], ok[None], planner.worth_nats, planner.distance_cost, 5)
    p_true = belief.logodds_to_prob(logodds + planner.logit)

    def free(r, c):
        return 0 <= r < N and 0 <= c < N and bool(ok[r, c])

    scores = []
    for sequence in planner.sequences.tolist():
        (r, c), h = env.pose[0].tolist(), int(env.heading[0])
        counts, landed, failures = {}, set(), 0
        for a in sequence:
            if a < 4:
                target = (r + MOVES[a][0], c + MOVES[a][1])
                if free(*target):
                    r, c = target
                else:
                    failures += 1
            h = (h + TURNS[a]) % 12
            landed.add((r, c))
            for k in range(sensor.offsets.shape[1]):
                if not sensor.valid[h, k]:
                    continue
                (dr, dc), sight = sensor.offsets[h, k].tolist(), sensor.blockers[h, k].tolist()
                if all(free(r + br, c + bc) for br, bc in sight):
                    cell = (r + dr, c + dc)
                    counts[cell] = counts.get(cell, 0) + 1
        gain = 0.0
        for cell in set(counts) | landed:
            if not (0 <= cell[0] < N and 0 <= cell[1] < N):
                continue  # off the map: known occupied, nothing to gain
            lo, p = logodds[cell], p_true[cell]
            if cell in landed:
                gain += float(belief.entropy_from_logodds(lo))
            else:
                step, acc = sensor.logodds_step, sensor.accuracy
                gain += float(expected_drop(lo, counts[cell], step, acc, p))
        scores.append(gain - 1e3 * failures + float(pull[0, r, c]))
    return scores


def test_the_fan_horizon_scores_match_a_slow_reference():
    """The range sensor's planner (6 actions, its fan occluded on the most likely map) on a
    belief made by a few steps among buildings, a failed move remembered."""
    cfg = EnvConfig(size=12, sensor="range", num_actions=6, episode_length=40)
    env = MappingEnv(cfg, 1)
    maps = torch.zeros(1, 12, 12, dtype=torch.bool)
    maps[0, 3:5, 6:9] = maps[0, 7:10, 2:4] = maps[0, 6, 7] = True
    env.reset(seed=0, maps=maps, poses=torch.tensor([[5, 5]]))
    planner = Horizon(3, 0.3, pull="richest")
    planner.reset(env)
    for action in (4, 4, 0, 2, 5, 1, 1, 0, 2, 2):  # turns, moves, one into (4, 6)
        planner.bumps.record(env, torch.tensor([action]))
        env.step(torch.tensor([action]))
        planner.bumps.update(env)
    assert planner.bumps.blocked.any() and len(planner.sequences) == 6 * 5**2
    want = slow_fan_scores(env, planner)
    got = planner.scores(env)[0].tolist()
    assert got == pytest.approx(want, rel=1e-9, abs=1e-9)
