"""The reward recipe's round-two options (issue #51): the limit terminal, the linear learning
rate, CleanRL's initialisation and Adam ε, the egocentric net on the multi-scale view."""

import math
from dataclasses import replace

import pytest
import torch

from rl_mapping.config import ArchConfig, ConfigError, EnvConfig, TrainApp, TrainConfig
from rl_mapping.env.mapping_env import MappingEnv
from rl_mapping.learners.a2c import train
from rl_mapping.learners.learner import Progress, Rollout, learning_rate, make_learner
from rl_mapping.learners.nets import build
from rl_mapping.learners.onpolicy import collect_rollout, start_batch
from rl_mapping.learners.ppo import gae
from tests.helpers import tiny_app


def test_the_linear_schedule_reaches_zero_at_the_last_episode():
    cfg = TrainConfig(lr=2e-4, episodes=1000, lr_schedule="linear")
    assert learning_rate(cfg, 0) == 2e-4
    assert learning_rate(cfg, 250) == pytest.approx(1.5e-4)
    assert learning_rate(cfg, 1000) == 0.0 and learning_rate(cfg, 1200) == 0.0
    assert learning_rate(TrainConfig(), 5000) == 5e-5  # the paper's halvings stay the default
    with pytest.raises(ConfigError, match="train.lr_schedule='cosine'"):
        TrainConfig(lr_schedule="cosine")


def test_orthogonal_init_and_adam_eps_as_cleanrl():
    app = replace(tiny_app(), arch=ArchConfig(name="mlp", init="orthogonal"))
    app = replace(app, train=replace(app.train, adam_eps=1e-5))
    learner = make_learner(app, None, slice(0, 8), torch.device("cpu"))
    net = learner.net
    hidden = net.trunk[1].weight  # [256, 2·11²]: orthonormal columns (the fewer) times √2
    gram = hidden.T @ hidden
    assert torch.allclose(gram, 2 * torch.eye(gram.shape[0]), atol=1e-4)
    policy = net.policy.weight  # [A, 256], gain 0.01
    assert torch.allclose(policy @ policy.T, 1e-4 * torch.eye(4), atol=1e-8)
    assert torch.allclose(net.value.weight.norm(), torch.tensor(1.0))
    assert all(
        float(m.bias.detach().abs().max()) == 0 for m in (net.trunk[1], net.policy, net.value)
    )
    assert learner.optimizer.param_groups[0]["eps"] == 1e-5


def step_rewards(env_cfg: EnvConfig, actions: torch.Tensor, seeds, episodes) -> torch.Tensor:
    """The env's own rewards for `actions` `[T, B]` from the same reset."""
    env = MappingEnv(env_cfg, actions.shape[1])
    env.reset(seeds, episodes)
    return torch.stack([env.step(a)[0] for a in actions])


@pytest.mark.parametrize("bootstrap", [False, True])
def test_the_limit_is_terminal_unless_bootstrapped(bootstrap):
    env_cfg = EnvConfig(size=6, episode_length=4, time_channel=True)
    app = replace(
        tiny_app(env_cfg),
        train=replace(tiny_app().train, n_steps=4, bootstrap_at_time_limit=bootstrap),
    )
    env = MappingEnv(env_cfg, 8)
    learner = make_learner(app, None, slice(0, 8), torch.device("cpu"))
    rollout, progress = Rollout.empty(4, env), Progress()
    start_batch(env, [learner], progress, rollout.obs[0])
    collect_rollout(env, [learner], rollout, torch.zeros(8), progress)
    own = step_rewards(env_cfg, rollout.actions, [1] * 8, list(range(8)))
    assert rollout.dones[-1].all() and not rollout.dones[:-1].any()
    assert torch.equal(rollout.rewards[:-1], own[:-1])
    extra = rollout.rewards[-1] - own[-1]  # γ V(s_T) in reward units, or nothing
    assert (extra.abs() > 0).all() if bootstrap else torch.equal(extra, torch.zeros(8))


def test_terminal_targets_by_hand():
    # rewards 1, 2, 3 ending the episode (done at t = 2): with λ = 1 the targets are the
    # discounted sums to the end whatever V says past it; γ = 0.5
    rewards = torch.tensor([[1.0], [2.0], [3.0]])
    values = torch.tensor([[10.0], [20.0], [30.0]])
    dones = torch.tensor([[False], [False], [True]])
    _, returns = gae(rewards, values, dones, torch.tensor([99.0]), 0.5, 1.0)
    assert returns[:, 0].tolist() == [1 + 0.5 * 2 + 0.25 * 3, 2 + 0.5 * 3, 3.0]


def test_the_egocentric_net_reads_the_window_or_the_envs_multiscale_view():
    cfg = EnvConfig(observation="multiscale", levels="15x1,15x3,7x7")
    window_env, multi_env = MappingEnv(replace(cfg, observation="window"), 2), MappingEnv(cfg, 2)
    for env in (window_env, multi_env):
        env.reset(3)
    net = build(ArchConfig(name="egocentric"), 49, 4, 2, cfg.levels)
    assert net.trunk.mlp[0].in_features == 2 * (225 + 225 + 49)
    for a, b in zip(net(window_env.observe()), net(multi_env.observe()), strict=True):
        assert torch.equal(a, b)  # the same pooling op on the same windows
    default = build(ArchConfig(name="egocentric"), 49, 4, 2)  # the shipped agents' path
    multi_default = MappingEnv(EnvConfig(observation="multiscale"), 2)
    multi_default.reset(3)
    logits, _ = default(window_env.observe())
    assert torch.allclose(logits, default(multi_default.observe())[0], atol=1e-6)


def test_a_multiscale_run_trains_loads_and_refuses_other_nets(tmp_path):
    from rl_mapping.learners.acting import agent_policy
    from rl_mapping.learners.loading import load_agent
    from rl_mapping.policies.evaluation import evaluate

    env = EnvConfig(size=8, episode_length=20, observation="multiscale", levels="7x1,5x3")
    base = tiny_app(episodes=16)
    train_cfg = replace(base.train, lr_schedule="linear")
    app = TrainApp(env=env, arch=ArchConfig(name="egocentric"), train=train_cfg, device="cpu")
    train(app, tmp_path)
    net, _, _ = load_agent(str(tmp_path), env, "cpu")
    assert math.isfinite(evaluate(agent_policy(net), env, 4, seed=1)["mean"])
    with pytest.raises(Exception, match="env.observation=multiscale"):
        load_agent(str(tmp_path), replace(env, observation="window"), "cpu")
    with pytest.raises(ConfigError, match="arch.name='mlp'.*egocentric"):
        TrainApp(env=env)
