"""How a trained net acts: sampling from π, greedy, at a sampling temperature, or with a search."""

import math

import pytest
import torch

from rl_mapping.config import ArchConfig, ConfigError, EnvConfig, PPOConfig
from rl_mapping.env.mapping_env import MappingEnv
from rl_mapping.eval_config import PolicyConfig
from rl_mapping.learners.acting import (
    Prioritised,
    Searched,
    act,
    agent_policy,
    prior_planner,
    prior_weights,
    with_prior,
)
from rl_mapping.learners.nets import build
from rl_mapping.policies.evaluation import evaluate
from tests.helpers import set_belief


def fixed(logits):
    """A net that returns `logits` `[B, A]` whatever it sees."""
    return lambda obs: (logits, torch.zeros(len(logits)))


def test_temperature_sharpens_pi_as_worked_by_hand():
    # logits (0, ln 2): π = (1/3, 2/3); at T = 1/2 the logits double: (1/5, 4/5).
    # A draw at u = 0.25 falls below π's first CDF step (1/3), above the cooled one (1/5).
    net = fixed(torch.tensor([[0.0, math.log(2.0)]]))
    u = torch.tensor([0.25])
    assert act(net, None, u).item() == 0
    assert act(net, None, u, temperature=0.5).item() == 1
    assert act(net, None, torch.tensor([0.19]), temperature=0.5).item() == 0


def test_temperature_one_is_pi_bit_for_bit_and_a_cold_one_is_greedy():
    g = torch.Generator().manual_seed(0)
    logits, u = torch.randn(500, 4, generator=g), torch.rand(500, generator=g)
    net = fixed(logits)
    cdf = torch.softmax(logits, 1).cumsum(1)
    reference = (u[:, None] >= cdf).sum(1).clamp(max=3)
    assert torch.equal(act(net, None, u, temperature=1.0), reference)
    assert torch.equal(act(net, None, u, temperature=1e-3), act(net, None, u, greedy=True))


@pytest.mark.parametrize("value", [0.0, -1.0, math.inf, math.nan])
def test_a_temperature_outside_zero_to_infinity_names_the_key(value):
    with pytest.raises(ConfigError, match=r"policy\.temperature.*> 0"):
        PolicyConfig(name="checkpoint", path="x", temperature=value)


def test_a_temperature_needs_a_sampling_agent():
    with pytest.raises(ConfigError, match=r"policy\.temperature.*checkpoint"):
        PolicyConfig(name="myopic", temperature=0.5)
    with pytest.raises(ConfigError, match=r"policy\.temperature.*greedy"):
        PolicyConfig(name="checkpoint", path="x", greedy=True, temperature=0.5)
    assert PolicyConfig(name="checkpoint", path="x", temperature=0.5).temperature == 0.5


def test_a_search_of_weight_zero_acts_as_pi_bit_for_bit():
    torch.manual_seed(0)
    env_cfg = EnvConfig(size=8, episode_length=12)
    net = build(ArchConfig(name="mlp", hidden=16), env_cfg.window, env_cfg.num_actions)
    alone = evaluate(agent_policy(net), env_cfg, episodes=4, seed=3)
    searched = evaluate(Searched(net, 0.0), env_cfg, episodes=4, seed=3)
    assert searched["returns"] == alone["returns"]


def test_a_heavy_search_overrules_the_logits_and_a_light_one_does_not():
    # The case of test_planners' move-score test: the drone at (1, 2) of an unknown 5×5 map, a
    # known building to its right; the planner's best first move is left (3). Logits that
    # favour "right" by 5 nats win at weight 0 and lose at weight 10 per planned nat.
    env = MappingEnv(EnvConfig(size=5, episode_length=20), 1)
    maps = torch.zeros(1, 5, 5, dtype=torch.bool)
    maps[0, 1, 3] = True
    env.reset(seed=0, maps=maps, poses=torch.tensor([[1, 2]]))
    lo = torch.zeros(1, 5, 5)
    lo[0, 1, 2], lo[0, 1, 3] = -math.inf, math.inf
    set_belief(env, lo)
    net = fixed(torch.tensor([[0.0, 0.0, 5.0, 0.0]]))
    for weight, move in ((0.0, 2), (10.0, 3)):
        policy = Searched(net, weight, horizon=2, greedy=True)
        policy.reset(env)
        assert policy(env).tolist() == [move]


@pytest.mark.parametrize("value", [-1.0, math.inf, math.nan])
def test_a_search_weight_outside_zero_to_infinity_names_the_key(value):
    with pytest.raises(ConfigError, match=r"policy\.search_weight.*a number in \[0, "):
        PolicyConfig(name="checkpoint", path="x", search_weight=value)


def test_a_search_weight_needs_a_trained_net():
    with pytest.raises(ConfigError, match=r"policy\.search_weight.*checkpoint"):
        PolicyConfig(name="horizon", search_weight=2.0)


def test_a_tiny_temperature_draws_the_argmax_instead_of_nan():
    from rl_mapping.learners.acting import tempered

    logits = torch.tensor([[0.5, 2.0, -1.0, 1.9], [3.0, 3.0, 0.0, -2.0]])
    tiny = torch.softmax(tempered(logits, 1e-300), dim=1)
    assert torch.equal(tiny, torch.tensor([[0, 1.0, 0, 0], [0.5, 0.5, 0, 0]]))
    assert torch.equal(tempered(logits, 0.37), logits / 0.37)  # bit for bit where finite
    net = lambda obs: (logits, None)  # noqa: E731
    assert act(net, None, torch.tensor([0.99, 0.2]), temperature=1e-300).tolist() == [1, 0]


def test_a_planner_prior_adds_its_weight_to_the_planners_move_as_worked_by_hand():
    logits = torch.tensor([[0.0, 1.0, 0.0], [2.0, 0.0, 0.0]])
    suggested = with_prior(logits, torch.tensor([2, 1]), 1.5)
    assert suggested.tolist() == [[0.0, 1.0, 1.5], [2.0, 1.5, 0.0]]


def test_prior_weights_hold_the_lanes_weight_where_the_sweep_is_on_its_lanes():
    class OnLanes:  # a sweep's phase after its move: rows 0 and 2 still on their lanes
        in_lanes = torch.tensor([True, False, True])

    assert prior_weights(OnLanes, 3.0, None) == 3.0  # without the option: κ for every row
    weights = prior_weights(OnLanes, 3.0, 40.0)
    assert weights.tolist() == [40.0, 3.0, 40.0]
    suggested = with_prior(torch.zeros(3, 4), torch.tensor([1, 2, 0]), weights)
    assert suggested.tolist() == [[0, 40.0, 0, 0], [0, 0, 3.0, 0], [40.0, 0, 0, 0]]


def test_prior_weights_held_on_the_first_pass_read_the_sweeps_first_pass():
    class OnWayBack:  # rows 0 and 2 on their lanes, only row 0 still on the first pass
        in_lanes = torch.tensor([True, False, True])
        in_first_pass = torch.tensor([True, False, False])

    assert prior_weights(OnWayBack, 3.0, 30.0, "first_pass").tolist() == [30.0, 3.0, 3.0]
    assert prior_weights(OnWayBack, 3.0, 30.0, "lanes").tolist() == [30.0, 3.0, 30.0]


def flat_net(obs):
    """A net whose logits are 0 for every move: with a prior, the planner's policy."""
    return torch.zeros(len(obs), 4), torch.zeros(len(obs))


def test_flat_logits_with_a_prior_act_as_the_planner_bit_for_bit():
    # greedy: the planner's move wins every argmax; the planner is told the move (its memory)
    env_cfg = EnvConfig(size=8, episode_length=15)
    algo = PPOConfig(prior="frontier", prior_options={"distance_cost": 0.05})
    planner = evaluate(prior_planner(algo), env_cfg, episodes=6, seed=2)
    agent = Prioritised(flat_net, prior_planner(algo), 5.0, greedy=True)
    assert evaluate(agent, env_cfg, episodes=6, seed=2)["returns"] == planner["returns"]


def test_held_to_the_lanes_the_agent_moves_as_the_sweep_there_and_draws_after():
    # κ 0 after the lanes, 1e3 on them: a flat net samples the sweep's move on every lane step
    # (π of any other move e^−1000 = 0) and uniformly once the drone's lanes are done
    env = MappingEnv(EnvConfig(size=6, episode_length=40), 4)
    env.reset(seed=3)
    agent = Prioritised(flat_net, prior_planner(PPOConfig(prior="sweep")), 0.0, lanes=1e3)
    agent.reset(env)
    twin = prior_planner(PPOConfig(prior="sweep"))  # the sweep told the agent's moves
    twin.reset(env)
    phases = []
    for _ in range(40):
        move, actions = twin(env), agent(env)
        on = agent.planner.in_lanes
        assert torch.equal(on, twin.in_lanes) and torch.equal(actions[on], move[on])
        twin.bumps.record(env, actions)
        phases.append(on.clone())
        env.step(actions)
    assert phases[0].all() and not phases[-1].any()  # 6×6 lanes end well inside 40 steps


def test_a_net_trained_with_a_prior_acts_with_it():
    env_cfg = EnvConfig(size=8, episode_length=15)
    net = build(ArchConfig(name="mlp", hidden=16), env_cfg.window, env_cfg.num_actions)
    assert not isinstance(agent_policy(net), Prioritised)
    net.planner_prior = PPOConfig(prior="sweep")
    policy = agent_policy(net, greedy=True)
    assert isinstance(policy, Prioritised) and policy.weight == 5.0 and policy.greedy
    assert policy.lanes is None
    net.planner_prior = PPOConfig(prior="sweep", prior_weight=2.0, prior_weight_lanes=30.0)
    assert agent_policy(net).lanes == 30.0 and agent_policy(net).held_on == "lanes"
    net.planner_prior = PPOConfig(
        prior="sweep", prior_weight_lanes=30.0, prior_held_on="first_pass"
    )
    assert agent_policy(net).held_on == "first_pass"


def test_prior_options_the_planner_does_not_read_name_the_key():
    with pytest.raises(ValueError, match=r"algo\.prior_options"):
        prior_planner(PPOConfig(prior="sweep", prior_options={"lane_spacnig": 5}))
