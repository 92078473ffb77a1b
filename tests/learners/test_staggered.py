import json
from dataclasses import replace

import pytest
import torch

from rl_mapping.config import ConfigError, EnvConfig
from rl_mapping.learners import staggered
from rl_mapping.learners.a2c import train
from tests.helpers import tiny_app


def test_offsets_spread_the_starts_over_the_episode():
    assert staggered.offsets(4, 20) == [0, 5, 10, 15]
    assert staggered.offsets(16, 300)[:3] == [0, 18, 37] and staggered.offsets(1, 300) == [0]


def test_one_staggered_env_is_bit_for_bit_the_lock_step_run(tmp_path):
    """With E = 1 there is nothing to stagger: the same episodes, actions and updates."""
    app = tiny_app(episodes=6, num_envs=1, eval_every=3, eval_maps=4)
    plain, plain_summary = train(app, tmp_path / "plain")
    app = replace(app, train=replace(app.train, stagger=True))
    net, summary = staggered.train(app, tmp_path / "staggered")
    for (name, a), b in zip(plain.state_dict().items(), net.state_dict().values(), strict=True):
        assert torch.equal(a, b), name
    assert summary["updates"] == plain_summary["updates"]
    assert [e["return"] for e in summary["evals"]] == [e["return"] for e in plain_summary["evals"]]
    returns = [
        json.loads((tmp_path / d / "train_returns.json").read_text())["returns"]
        for d in ("plain", "staggered")
    ]
    assert returns[0] == returns[1]


def test_staggered_envs_run_out_of_phase_on_distinct_episodes(tmp_path):
    app = tiny_app(num_envs=4, stagger=True)  # 20-step episodes: starts 0, 5, 10, 15 ahead
    env = EnvConfig(size=6, episode_length=20)
    learner = staggered.make_learner(app, tmp_path, slice(0, 4), torch.device("cpu"))
    envs = [staggered.MappingEnv(env, 1, "cpu") for _ in range(4)]
    rollout = staggered.Rollout.empty(5, envs[0], rows=4)
    staggered.start(envs, learner, rollout.obs[0])
    assert [e.t for e in envs] == [0, 5, 10, 15]
    progress, started = staggered.Progress(), [1] * 4
    staggered.collect(envs, learner, rollout, torch.zeros(4), started, progress)
    assert progress.episodes == 1 and started == [1, 1, 1, 2]  # env 3 ended at step 5
    assert rollout.dones[:, 3].tolist() == [False] * 4 + [True]
    assert int(envs[3].episodes[0]) == 4 + 3  # its second episode: training episode 1·E + 3
    _, summary = staggered.train(app, tmp_path / "run")
    assert summary["episodes_trained"] >= 32 and len(learner.history) == 1


def test_a_staggered_run_refuses_what_it_cannot_do(tmp_path):
    app = tiny_app(stagger=True, resume=True)
    with pytest.raises(ConfigError, match="not resumable"):
        staggered.train(app, tmp_path)
    two = replace(tiny_app(stagger=True), env=EnvConfig(size=6, episode_length=20, num_agents=2))
    with pytest.raises(ConfigError, match="num_agents=1"):
        staggered.train(two, tmp_path)


def test_a_signal_stops_a_staggered_run_after_its_update_saying_it_cannot_resume(
    tmp_path, monkeypatch
):
    """The staggered trainer runs the shared loop (onpolicy.loop): SIGINT/SIGTERM stop it after
    the current update, as any run, but it has no env state to save, so it says to start anew."""
    import signal

    from rl_mapping.learners import onpolicy
    from rl_mapping.learners.learner import Stopped, StopRequested

    class AlreadyRequested(StopRequested):
        def __enter__(self):
            self.requested, self.signum = True, signal.SIGTERM
            return self

    monkeypatch.setattr(onpolicy, "StopRequested", AlreadyRequested)
    with pytest.raises(Stopped, match="stopped at episode 1, update 1; a staggered run is not"):
        staggered.train(tiny_app(num_envs=4, stagger=True), tmp_path)
