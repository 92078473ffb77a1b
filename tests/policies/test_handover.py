"""rl_mapping/policies/handover.py: the sweep's moves while each episode is on its first pass,
the search's from the step it leaves it on, for good; one memory; two drones refused."""

import pytest
import torch

from rl_mapping.config import ConfigError, EnvConfig
from rl_mapping.env.mapping_env import MappingEnv
from rl_mapping.eval_config import PolicyConfig
from rl_mapping.policies.handover import Handover
from rl_mapping.policies.horizon import Horizon
from rl_mapping.policies.registry import make_policy
from rl_mapping.policies.sweeps import Sweep

SENSORS = {
    "local": ({"size": 12, "episode_length": 150}, {"lane_spacing": 3}),
    "range": ({"size": 12, "episode_length": 70, "sensor": "range", "num_actions": 6}, {}),
}


def env_of(sensor: str, envs: int = 3, seed: int = 4) -> MappingEnv:
    env = MappingEnv(EnvConfig(**SENSORS[sensor][0]), envs)
    env.reset(seed=seed)
    return env


@pytest.mark.parametrize("sensor", sorted(SENSORS))
def test_the_sweep_flies_the_first_pass_and_the_search_the_rest(sensor):
    """Each step's moves, against a plain sweep flying the same maps beside it (until its
    episodes hand over) and a fresh search given the handover's memory (after)."""
    options = SENSORS[sensor][1]
    env, alone = env_of(sensor), env_of(sensor)
    handover, sweep = Handover(carry_on=True, **options), Sweep(carry_on=True, **options)
    handover.reset(env)
    sweep.reset(alone)
    search = Horizon(pull="richest")
    search.reset(env)
    searching = torch.zeros(env.num_envs, dtype=torch.bool)
    phases = []
    for _ in range(env.episode_length):
        was = searching.clone()
        actions = handover(env)
        searching = handover.searching.clone()
        assert (searching | ~was).all()  # once handed over, for good
        on_lanes = ~searching
        if not was.any():  # the same episodes as the plain sweep's until one hands over
            expected = sweep(alone)
            assert torch.equal(actions[on_lanes], expected[on_lanes])
            alone.step(expected)
        if searching.any():
            search.bumps.blocked = handover.bumps.blocked.clone()
            expected = search.plan(env)
            assert torch.equal(actions[searching], expected[searching])
        assert torch.equal(handover.in_first_pass, on_lanes)
        phases.append(searching)
        env.step(actions)
    phases = torch.stack(phases)
    assert not phases[0].any() and phases[-1].all()  # by the end every episode has handed over


def test_the_search_waits_while_every_episode_is_on_its_lanes(monkeypatch):
    env = env_of("range")
    handover = Handover()
    handover.reset(env)

    def no_search(env):
        raise AssertionError("the search ran before any episode handed over")

    monkeypatch.setattr(handover.search, "plan", no_search)
    for _ in range(5):  # a fan sweep's first pass lasts far longer than 5 steps
        env.step(handover(env))
    assert handover.in_first_pass.all()


def test_a_failed_move_is_remembered_once_for_both():
    handover = Handover()
    handover.reset(env_of("range"))
    assert handover.search.bumps is handover.bumps is handover.sweep.bumps


def test_handover_reads_the_sweeps_options_and_the_searchs():
    cfg = PolicyConfig(name="handover", carry_on=True, lane_spacing=4, skip_nats=2, horizon=2)
    policy = make_policy("handover", cfg)
    sweep, search = policy.sweep, policy.search
    assert (sweep.lane_spacing, sweep.skip_nats, sweep.carry_on) == (4, 2, True)
    assert (search.horizon, search.pull) == (2, "nearest")
    with pytest.raises(ConfigError, match="policy.claim_radius"):
        PolicyConfig(name="handover", claim_radius=3)  # a frontier's option


def test_two_drones_are_refused():
    env = MappingEnv(EnvConfig(size=8, num_agents=2), 1)
    env.reset(seed=0)
    with pytest.raises(ConfigError, match="policy handover plans for one drone"):
        Handover().reset(env)
