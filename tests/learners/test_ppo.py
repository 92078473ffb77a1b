"""ppo.py: GAE and the clipped loss against sums by hand, terminal targets, short runs."""

import math
from dataclasses import replace

import pytest
import torch

from rl_mapping import checkpoint
from rl_mapping.config import (
    ConfigError,
    PPOConfig,
    TrainApp,
    algo_config,
)
from rl_mapping.env.mapping_env import MappingEnv
from rl_mapping.env.seeding import train_episode
from rl_mapping.learners.a2c import nstep_returns, train, train_many
from rl_mapping.learners.acting import prior_planner
from rl_mapping.learners.loading import load_agent
from rl_mapping.learners.ppo import gae, ppo_loss, update
from rl_mapping.runinfo import read_json
from tests.helpers import tiny_app


def ppo_app(**algo) -> TrainApp:
    app = tiny_app()
    return replace(app, algo=PPOConfig(**algo))


def test_gae_by_hand():
    rewards = torch.tensor([[1.0], [2.0]])
    values = torch.tensor([[0.5], [1.0]])
    no_done = torch.zeros(2, 1, dtype=torch.bool)
    # γ = 0.5, λ = 0.5, V(s_2) = 4: δ1 = 2 + .5·4 − 1 = 3, δ0 = 1 + .5·1 − .5 = 1,
    # A1 = 3, A0 = 1 + .25·3 = 1.75; R = A + V: 2.25, 4
    adv, ret = gae(rewards, values, no_done, torch.tensor([4.0]), 0.5, 0.5)
    assert adv[:, 0].tolist() == [1.75, 3.0]
    assert ret[:, 0].tolist() == [2.25, 4.0]


def test_gae_cuts_at_a_done():
    rewards = torch.tensor([[1.0], [2.0]])
    values = torch.tensor([[0.5], [1.0]])
    dones = torch.tensor([[True], [False]])
    # the episode ends after r_0: δ0 = 1 − .5 = .5, nothing of step 1 flows back
    adv, _ = gae(rewards, values, dones, torch.tensor([4.0]), 0.5, 0.5)
    assert adv[:, 0].tolist() == [0.5, 3.0]


def test_gae_with_lambda_one_gives_the_nstep_returns():
    gen = torch.Generator().manual_seed(0)
    rewards = torch.rand(7, 3, generator=gen)
    values = torch.rand(7, 3, generator=gen)
    dones = torch.rand(7, 3, generator=gen) < 0.2
    bootstrap = torch.rand(3, generator=gen)
    _, returns = gae(rewards, values, dones, bootstrap, 0.9, 1.0)
    torch.testing.assert_close(returns, nstep_returns(rewards, dones, bootstrap, 0.9))


def test_ppo_loss_by_hand():
    # π(a=1) = .75 now, .5 before: ρ = 1.5, clipped to 1.2 for a positive advantage
    logits = torch.log(torch.tensor([[0.25, 0.75], [0.25, 0.75]]))
    old = torch.log(torch.tensor([0.5, 0.5]))
    actions = torch.tensor([1, 1])
    advantages = torch.tensor([2.0, -2.0])
    values, returns = torch.tensor([1.0, 1.0]), torch.tensor([3.0, 1.0])
    loss, stats = ppo_loss(logits, values, actions, old, advantages, returns, 0.2, 0.5, 0.1)
    # sample 0: min(1.5·2, 1.2·2) = 2.4; sample 1: min(1.5·−2, 1.2·−2) = −3 (no clip gain)
    assert stats["policy"].item() == pytest.approx(-(2.4 - 3.0) / 2)
    assert stats["value"].item() == pytest.approx(2.0)  # (4 + 0) / 2
    entropy = -(0.25 * math.log(0.25) + 0.75 * math.log(0.75))
    assert loss.item() == pytest.approx(0.3 + 0.5 * 2.0 - 0.1 * entropy)
    assert stats["clip_fraction"].item() == 1.0
    assert stats["approx_kl"].item() == pytest.approx(0.5 - math.log(1.5))


def test_ppo_loss_at_ratio_one_is_the_policy_gradient_loss():
    logits = torch.randn(5, 4, requires_grad=True)
    actions = torch.tensor([0, 1, 2, 3, 0])
    advantages = torch.randn(5)
    old = torch.distributions.Categorical(logits=logits.detach()).log_prob(actions)
    _, stats = ppo_loss(logits, torch.zeros(5), actions, old, advantages, torch.zeros(5), 0.2, 0, 0)
    assert stats["policy"].item() == pytest.approx(-advantages.mean().item(), abs=1e-6)
    assert stats["clip_fraction"].item() == 0.0


def test_ppo_trains_checkpoints_and_resumes_exactly(tmp_path):
    _, straight = train_many([ppo_app()], [tmp_path / "a"], update_fn=update)[0]
    assert straight["episodes_trained"] == 32
    assert_half_then_resumed_is_straight(ppo_app(), tmp_path)


def assert_half_then_resumed_is_straight(app: TrainApp, tmp_path) -> None:
    """`app` trained half its episodes in tmp_path/b, then resumed to the end, gives the
    weights of tmp_path/a (the same app trained straight through) bit for bit."""
    half = replace(app, train=replace(app.train, episodes=app.train.episodes // 2))
    train_many([half], [tmp_path / "b"], update_fn=update)
    resumed = replace(app, train=replace(app.train, resume=True))
    train_many([resumed], [tmp_path / "b"], update_fn=update)
    a = checkpoint.load(tmp_path / "a" / "checkpoints" / "final.pt")
    b = checkpoint.load(tmp_path / "b" / "checkpoints" / "final.pt")
    for key, value in a["model"].items():
        assert torch.equal(value, b["model"][key]), key


def test_warmup_moves_the_value_head_only_and_init_loads_the_weights(tmp_path):
    train(tiny_app(episodes=8), tmp_path / "a2c")
    app = ppo_app(init=str(tmp_path / "a2c"), warmup_updates=1000)
    net, _ = train_many(
        [replace(app, train=replace(app.train, episodes=8))], [tmp_path / "p"], update_fn=update
    )[0]
    start = checkpoint.load(tmp_path / "a2c" / "checkpoints" / "final.pt")["model"]
    for key, value in net.state_dict().items():
        moved = not torch.equal(value, start[key])
        assert moved == key.startswith("value."), key


def test_init_refuses_another_arch(tmp_path):
    train(tiny_app(episodes=8), tmp_path / "a2c")
    app = ppo_app(init=str(tmp_path / "a2c"))
    app = replace(app, arch=replace(app.arch, name="egocentric"))
    with pytest.raises(checkpoint.CheckpointError, match="arch"):
        train_many([app], [tmp_path / "p"], update_fn=update)


def test_ppo_config_errors_name_the_key():
    with pytest.raises(ConfigError, match="algo.clip"):
        PPOConfig(clip=1.5)
    with pytest.raises(ConfigError, match="algo.gae_lambda"):
        PPOConfig(gae_lambda=-0.1)
    with pytest.raises(ConfigError, match="algo.clip: not a key of algo=dagger"):
        algo_config({"name": "dagger", "clip": 0.1})  # a PPO key, not at its default
    with pytest.raises(ConfigError, match="train.reward_scale"):
        tiny_app(reward_scale=0.0)


def test_terminal_targets_by_hand():
    # rewards 1, 2, 3 ending the episode (done at t = 2): with λ = 1 the targets are the
    # discounted sums to the end whatever V says past it; γ = 0.5
    rewards = torch.tensor([[1.0], [2.0], [3.0]])
    values = torch.tensor([[10.0], [20.0], [30.0]])
    dones = torch.tensor([[False], [False], [True]])
    _, returns = gae(rewards, values, dones, torch.tensor([99.0]), 0.5, 1.0)
    assert returns[:, 0].tolist() == [1 + 0.5 * 2 + 0.25 * 3, 2 + 0.5 * 3, 3.0]


def test_prior_config_errors_name_the_key():
    with pytest.raises(ConfigError, match=r"algo\.prior.*true map"):
        PPOConfig(prior="oracle_sweep")
    with pytest.raises(ConfigError, match=r"algo\.prior_weight"):
        PPOConfig(prior="sweep", prior_weight=-1.0)
    with pytest.raises(ConfigError, match=r"algo\.prior_options"):
        PPOConfig(prior_options={"lane_spacing": 5})
    with pytest.raises(ConfigError, match=r"algo\.prior_weight_lanes.*algo\.prior=sweep"):
        PPOConfig(prior="frontier", prior_weight_lanes=20.0)
    with pytest.raises(ConfigError, match=r"algo\.prior_weight_lanes"):
        PPOConfig(prior="sweep", prior_weight_lanes=-1.0)
    with pytest.raises(ConfigError, match=r"algo\.prior_held_on='lane'.*first_pass"):
        PPOConfig(prior="sweep", prior_weight_lanes=30.0, prior_held_on="lane")
    app = ppo_app(prior="infogain")  # the local window's (the horizon search plans the fan too)
    with pytest.raises(ConfigError, match=r"algo\.prior.*range"):
        replace(app, env=replace(app.env, sensor="range", num_actions=6))


def test_a_prior_run_keeps_the_planners_moves_trains_and_resumes_exactly(tmp_path):
    app = ppo_app(prior="frontier", prior_weight=3.0)
    net, summary = train_many([app], [tmp_path / "a"], update_fn=update)[0]
    assert summary["episodes_trained"] == 32 and net.planner_prior.prior == "frontier"
    assert_half_then_resumed_is_straight(app, tmp_path)
    loaded, _, _ = load_agent(str(tmp_path / "a"), app.env, "cpu")
    assert loaded.planner_prior.prior_weight == 3.0  # evaluate.py acts with the prior


def test_a_run_held_to_the_sweeps_lanes_keeps_each_steps_weight_and_resumes_exactly(tmp_path):
    app = ppo_app(prior="sweep", prior_weight=3.0, prior_weight_lanes=30.0)
    net, summary = train_many([app], [tmp_path / "a"], update_fn=update)[0]
    assert summary["episodes_trained"] == 32
    assert_half_then_resumed_is_straight(app, tmp_path)
    loaded, _, _ = load_agent(str(tmp_path / "a"), app.env, "cpu")
    assert loaded.planner_prior.prior_weight_lanes == 30.0  # evaluate.py acts as it trained


def test_an_overwhelming_prior_trains_on_the_planners_own_episodes(tmp_path):
    # κ = 100: π puts all its mass on the planner's move, so the training episodes are the
    # planner's (its memory told each move): the first batch's returns are the frontier's
    app = ppo_app(prior="frontier", prior_weight=100.0)
    app = replace(app, train=replace(app.train, episodes=8))
    _, summary = train_many([app], [tmp_path / "a"], update_fn=update)[0]
    history = read_json(tmp_path / "a" / "train_returns.json")["returns"]
    env = MappingEnv(app.env, 8)
    env.reset([app.seed] * 8, [train_episode(i) for i in range(8)])
    planner = prior_planner(app.algo)
    planner.reset(env)
    total = torch.zeros(8)
    for _ in range(app.env.episode_length):
        total += env.step(planner(env))[0]
    assert history == pytest.approx(total.tolist(), abs=1e-4)
