"""onpolicy.py: the loop's rollouts (the 300-step limit terminal or bootstrapped), a run on
the multi-scale observation, the rollout's memory estimate, odd budgets."""

import math
from dataclasses import replace

import pytest
import torch

from rl_mapping.config import (
    ArchConfig,
    ConfigError,
    EnvConfig,
    TrainApp,
)
from rl_mapping.env.mapping_env import MappingEnv
from rl_mapping.learners import a2c, ppo
from rl_mapping.learners.a2c import train
from rl_mapping.learners.learner import Progress, Rollout, make_learner
from rl_mapping.learners.loading import load_agent
from rl_mapping.learners.onpolicy import collect_rollout, start_batch
from tests.helpers import tiny_app


def step_rewards(env_cfg: EnvConfig, actions: torch.Tensor, seeds, episodes) -> torch.Tensor:
    """The env's own rewards for `actions` `[T, B]` from the same reset."""
    env = MappingEnv(env_cfg, actions.shape[1])
    env.reset(seeds, episodes)
    return torch.stack([env.step(a)[0] for a in actions])


ALL_CHANNELS = dict(time_channel=True, bump_channel=True, visited_channel=True, coord_channels=True)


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


def test_a_multiscale_run_trains_loads_and_refuses_other_nets(tmp_path):
    from rl_mapping.learners.acting import agent_policy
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


def test_odd_budgets_say_what_they_train_and_held_out_range_is_bounded(tmp_path, capsys):
    from rl_mapping.eval_config import EvalConfig

    a2c.train(tiny_app(episodes=10, num_envs=4), tmp_path)
    assert "training 12 episodes" in capsys.readouterr().out
    with pytest.raises(ConfigError, match="eval.episodes"):
        EvalConfig(episodes=2**31 + 1)


def test_two_drones_train_one_shared_net_on_their_own_multiscale_views(tmp_path):
    """Parameter sharing (issue #53's team path): D = 2 drones are two rows each of the
    lock-step batch, each acting on its own view with the other's cell as a channel, and the
    team's return is what both rows learn."""
    from rl_mapping.config import PPOConfig
    from rl_mapping.env.observation import observation_channels

    env = EnvConfig(
        size=8, episode_length=20, num_agents=2, observation="multiscale", levels="7x1,5x3"
    )
    assert observation_channels(env) == 3  # probability, entropy, the other drone
    app = TrainApp(
        env=env,
        arch=ArchConfig(name="egocentric"),
        train=replace(tiny_app(episodes=16).train, bootstrap_at_time_limit=False),
        algo=PPOConfig(minibatches=2),
        device="cpu",
    )
    with pytest.raises(ValueError, match="a2c.train_many trains A2C, but algo is 'ppo'"):
        train(app, tmp_path / "a2c")  # it would train A2C under PPO's name
    ((net, summary),) = a2c.train_many([app], [tmp_path], update_fn=ppo.update)
    assert net.trunk.mlp[0].in_features == 3 * (49 + 25)
    assert summary["episodes_trained"] == 16 and math.isfinite(summary["last100_mean"])
    multi = MappingEnv(env, 3)
    multi.reset(5)
    assert multi.observe().shape == (6, 3 * 74)  # a row per drone


def test_rollout_values_are_the_passes_values_and_the_same_draws():
    """algo.rollout_values keeps V and log π of the acting forwards: the same actions as
    without it, and the numbers a pass over the rollout gives, to float rounding."""
    from rl_mapping.config import PPOConfig

    env_cfg = EnvConfig(size=6, episode_length=8, time_channel=True)
    base = tiny_app(env_cfg)
    app = replace(base, algo=PPOConfig(rollout_values=True), train=replace(base.train, n_steps=4))
    rollouts = []
    for values in (False, True):
        env = MappingEnv(env_cfg, 8)
        learner = make_learner(app, None, slice(0, 8), torch.device("cpu"))
        rollout, progress = Rollout.empty(4, env, values=values), Progress()
        start_batch(env, [learner], progress, rollout.obs[0])
        collect_rollout(env, [learner], rollout, torch.zeros(8), progress)
        rollouts.append(rollout)
    plain, kept = rollouts
    assert plain.values is None and torch.equal(plain.actions, kept.actions)
    with torch.no_grad():
        logits, values = learner.forward(kept.obs[:4].flatten(0, 1))
    log_probs = torch.log_softmax(logits, 1).gather(1, kept.actions.flatten()[:, None])[:, 0]
    assert torch.allclose(kept.values.flatten(), values, atol=1e-5)
    assert torch.allclose(kept.log_probs.flatten(), log_probs, atol=1e-5)
