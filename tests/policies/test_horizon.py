"""rl_mapping/policies/horizon.py: the richest pull's relaxation bound, and the planner's
working memory as the evaluation's estimate counts it."""

import torch

from rl_mapping.config import EnvConfig
from rl_mapping.eval_config import PolicyConfig
from rl_mapping.policies.horizon import Horizon, richest_value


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
