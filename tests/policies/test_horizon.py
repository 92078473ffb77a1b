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


def test_the_working_memory_estimate_matches_what_a_search_allocates():
    """The peak of the bytes torch's allocator holds during one `scores` call at H = 5 on 200
    envs (the profiler's per-op allocations summed in time order): 274 MB, estimated 276."""
    from torch.profiler import ProfilerActivity, profile

    from rl_mapping.env.mapping_env import MappingEnv

    env = MappingEnv(EnvConfig(), 200)
    env.reset(seed=0)
    planner = Horizon(5)
    planner.reset(env)
    planner.bumps.update(env)
    env.step(torch.zeros(200, dtype=torch.long))
    with profile(activities=[ProfilerActivity.CPU], profile_memory=True) as prof:
        planner.scores(env)
    live = peak = 0
    for event in sorted(prof.events(), key=lambda e: e.time_range.start):
        live += event.self_cpu_memory_usage
        peak = max(peak, live)
    estimate = planner.working_bytes(EnvConfig(), 200)
    assert 0.9 * estimate < peak < 1.1 * estimate, (peak, estimate)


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
