"""learner.py: the learning-rate schedules, one clipped Adam step, the rollout storage."""

import pytest
import torch

from rl_mapping import checkpoint
from rl_mapping.config import ConfigError, TrainConfig
from rl_mapping.learners import a2c, learner
from rl_mapping.learners.learner import learning_rate
from tests.helpers import tiny_app


def test_the_linear_schedule_reaches_zero_at_the_last_episode():
    cfg = TrainConfig(lr=2e-4, episodes=1000, lr_schedule="linear")
    assert learning_rate(cfg, 0) == 2e-4
    assert learning_rate(cfg, 250) == pytest.approx(1.5e-4)
    assert learning_rate(cfg, 1000) == 0.0 and learning_rate(cfg, 1200) == 0.0
    assert learning_rate(TrainConfig(), 5000) == 5e-5  # the paper's halvings stay the default
    with pytest.raises(ConfigError, match="train.lr_schedule='cosine'"):
        TrainConfig(lr_schedule="cosine")


def test_nonfinite_loss_stops_training_and_keeps_the_last_good_checkpoint(tmp_path, monkeypatch):
    real = a2c.a2c_loss
    calls = {"n": 0}

    def poisoned(*args, **kwargs):
        calls["n"] += 1
        loss, stats = real(*args, **kwargs)
        return (loss * float("nan") if calls["n"] > 20 else loss), stats

    monkeypatch.setattr(a2c, "a2c_loss", poisoned)
    with pytest.raises(learner.NonFiniteError, match="update 20, episode 40"):
        a2c.train(tiny_app(episodes=64), tmp_path)
    path, state = checkpoint.load_latest(tmp_path)
    assert state["episode"] == 40 and not (tmp_path / "checkpoints" / "final.pt").exists()
    assert all(torch.isfinite(v).all() for v in state["model"].values())


def test_the_rollout_estimate_is_the_rollout_storage_allocated():
    from dataclasses import replace

    from rl_mapping.config import EnvConfig, PPOConfig, TrainApp
    from rl_mapping.env.mapping_env import MappingEnv
    from rl_mapping.learners.learner import Rollout, rollout_bytes

    channels = dict(time_channel=True, bump_channel=True, visited_channel=True, coord_channels=True)
    env = EnvConfig(size=6, num_agents=2, **channels)
    app = TrainApp(env=env, train=TrainConfig(num_envs=3, n_steps=4))
    for kept, prior in ((False, None), (True, None), (False, "sweep")):
        ppo = replace(app, algo=PPOConfig(rollout_values=kept, prior=prior))
        storage = Rollout.empty(  # two learners' rows
            4, MappingEnv(env, 6, "cpu"), values=kept, suggestions=prior is not None
        )
        allocated = sum(t.nbytes for t in vars(storage).values() if t is not None)
        assert rollout_bytes(ppo, learners=2) == allocated
