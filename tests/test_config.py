"""One config class per algorithm (A2CConfig, PPOConfig, DaggerConfig), and the saved configs
and cache keys of runs trained when one AlgoConfig held every algorithm's keys."""

import pytest

from rl_mapping.compose import validate
from rl_mapping.config import (
    ALL_ALGO_DEFAULTS,
    A2CConfig,
    ConfigError,
    DaggerConfig,
    EnvConfig,
    PPOConfig,
    TrainApp,
    TrainConfig,
    algo_config,
)
from rl_mapping.eval_config import PolicyConfig
from rl_mapping.learners import a2c
from rl_mapping.run.cache import run_key

HUGE = [
    ({"env": {"sensor": "range", "num_actions": 6, "sensor_range": 1000}}, "env.sensor_range"),
    ({"env": {"sensor_radius": 1000}}, "env.sensor_radius"),
    ({"env": {"num_agents": 1000}}, "env.num_agents"),
    ({"env": {"size": 100_000}}, "env.size"),
    ({"train": {"num_envs": 10**7}}, "train.num_envs"),
    ({"train": {"n_steps": 10**6, "num_envs": 16}}, "train.n_steps"),
    ({"arch": {"hidden": 10**7}}, "arch.hidden"),
]


def test_algo_values_build_the_class_of_their_algorithm():
    assert algo_config({"name": "ppo", "clip": 0.3}) == PPOConfig(clip=0.3)
    assert TrainApp(algo={"name": "dagger", "lr": 3e-3}).algo == DaggerConfig(lr=3e-3)
    assert TrainApp().algo == A2CConfig() and algo_config({}) == A2CConfig()


def test_a_saved_config_with_every_algorithm_s_keys_loads_if_the_others_are_at_defaults():
    assert algo_config({**ALL_ALGO_DEFAULTS, "name": "ppo", "epochs": 2}) == PPOConfig(epochs=2)
    with pytest.raises(ConfigError, match=r"algo.teacher: not a key of algo=ppo"):
        algo_config({**ALL_ALGO_DEFAULTS, "name": "ppo", "teacher": "frontier"})
    with pytest.raises(ConfigError, match="algo.name"):
        PPOConfig(name="a2c")
    with pytest.raises(ConfigError, match="algo.name"):
        algo_config({"name": "sac"})


def test_cache_keys_are_those_of_the_single_algo_config():
    """Only the keys off their (old, shared) defaults name a run, so cached and shipped runs
    keep their run dirs."""
    assert "algo" not in run_key(TrainApp())
    assert run_key(TrainApp(algo=PPOConfig(clip=0.3)))["algo"] == {"name": "ppo", "clip": 0.3}
    assert run_key(TrainApp(algo=DaggerConfig()))["algo"] == {"name": "dagger"}


@pytest.mark.parametrize(("override", "key"), HUGE)
def test_huge_sizes_are_refused_in_one_line_before_allocating(tmp_path, override, key):
    from rl_mapping.config import TrainApp

    with pytest.raises(ConfigError, match=key.replace(".", r"\.")) as err:
        a2c.train(validate(override, TrainApp), tmp_path)
    assert len(str(err.value).splitlines()) == 1
    assert "GiB" in str(err.value) or "is not allowed" in str(err.value)


@pytest.mark.parametrize(
    ("kwargs", "key"),
    [
        (dict(train=TrainConfig(stagger=True), algo=PPOConfig(init="x")), "stagger"),
        (dict(train=TrainConfig(stagger=True), algo=DaggerConfig()), "stagger"),
        (dict(algo=PPOConfig(minibatches=1000)), "algo.minibatches"),
        (
            dict(env=EnvConfig(num_agents=2), algo=DaggerConfig(teacher="horizon")),
            "algo.teacher",
        ),
    ],
)
def test_combinations_that_would_train_something_else_are_refused(kwargs, key):
    with pytest.raises(ConfigError, match=key):
        TrainApp(**kwargs)


def test_empty_init_and_infinite_distance_cost_are_refused():
    with pytest.raises(ConfigError, match="algo.init"):
        PPOConfig(init="")
    with pytest.raises(ConfigError, match="policy.distance_cost"):
        PolicyConfig(name="frontier", distance_cost=float("inf"))
    with pytest.raises(ConfigError, match="train.resume"):
        TrainConfig(resume="")


def test_held_out_counts_beyond_the_held_out_range_are_refused():
    with pytest.raises(ConfigError, match="train.eval_maps"):
        TrainConfig(eval_maps=3_000_000_000)
    with pytest.raises(ConfigError, match="train.eval_episodes"):
        TrainConfig(eval_episodes=3_000_000_000)
