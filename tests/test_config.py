"""One config class per algorithm (A2CConfig, PPOConfig, DaggerConfig), and the saved configs
and cache keys of runs trained when one AlgoConfig held every algorithm's keys."""

import pytest

from rl_mapping.config import (
    ALL_ALGO_DEFAULTS,
    A2CConfig,
    ConfigError,
    DaggerConfig,
    PPOConfig,
    TrainApp,
    algo_config,
)
from rl_mapping.experiments.cache import run_key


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
