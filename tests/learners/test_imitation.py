"""DAgger: the imitation loss, the β schedule and the replay buffer by hand, and a short
learning tests: imitating the sweep, and the beyond recipe (DART with the carry-on sweep, with
the failed-move, time and visited channels), beat random in a small env."""

import math
from dataclasses import replace

import pytest
import torch

from rl_mapping.config import (
    ConfigError,
    DaggerConfig,
    EnvConfig,
    TrainApp,
    algo_config,
)
from rl_mapping.env.mapping_env import MappingEnv
from rl_mapping.learners import imitation
from rl_mapping.learners.acting import agent_policy
from rl_mapping.learners.imitation import Replay, beta, imitation_loss, train
from rl_mapping.learners.loading import load_agent
from rl_mapping.policies.evaluation import evaluate
from rl_mapping.policies.registry import make_policy
from rl_mapping.run.runs import train_run
from tests.helpers import tiny_app


class AlwaysRight:
    """A teacher that always says "right" (action 2) and notes the moves actually made."""

    def __init__(self):
        self.bumps, self.executed = self, []

    def record(self, env, actions):
        self.executed.append(actions.clone())

    def __call__(self, env):
        return torch.full((env.num_envs,), 2)


ALL_CHANNELS = dict(time_channel=True, bump_channel=True, visited_channel=True, coord_channels=True)


def test_imitation_loss_is_the_teacher_actions_cross_entropy():
    logits = torch.tensor([[0.0, math.log(3.0)], [0.0, math.log(3.0)]])
    # π = (1/4, 3/4): −(log 3/4 + log 1/4) / 2
    loss = imitation_loss(logits, torch.tensor([1, 0]))
    assert loss.item() == pytest.approx(-(math.log(0.75) + math.log(0.25)) / 2)


def test_beta_falls_linearly_from_one_to_zero():
    assert [beta(e, 100) for e in (0, 25, 50, 100, 400)] == [1.0, 0.75, 0.5, 0.0, 0.0]
    assert beta(0, 0) == 0.0  # pure DAgger from the start: the learner always acts


def test_replay_keeps_the_most_recent_pairs():
    replay = Replay(5, (1,), torch.device("cpu"))
    replay.add(torch.tensor([[0.0], [1.0], [2.0]]), torch.tensor([0, 1, 2]))
    replay.add(torch.tensor([[3.0], [4.0], [5.0], [6.0]]), torch.tensor([3, 0, 1, 2]))
    assert replay.size == 5
    assert sorted(replay.obs[:, 0].float().tolist()) == [2.0, 3.0, 4.0, 5.0, 6.0]
    obs, actions = replay.sample(50, torch.Generator().manual_seed(0))
    assert set(obs[:, 0].tolist()) <= {2.0, 3.0, 4.0, 5.0, 6.0}
    assert torch.equal(actions, torch.tensor([2, 3, 0, 1, 2])[(obs[:, 0] - 2).long()])


@pytest.mark.slow
def test_dagger_imitating_the_sweep_beats_random_in_a_small_env(tmp_path):
    env = EnvConfig(size=8, episode_length=30)
    app = tiny_app(env, episodes=96, num_envs=16, eval_every=48, eval_maps=20)
    app.arch.name = "egocentric"
    app.algo = DaggerConfig(beta_episodes=48, lr=3e-3)
    net, summary = train(app, tmp_path)
    assert [e["episode"] for e in summary["evals"]] == [48, 96]
    net.eval()
    learned = evaluate(agent_policy(net), env, 100)
    rand = evaluate(make_policy("random"), env, 100)
    assert learned["ci95"][0] > rand["ci95"][1], (learned["mean"], rand["mean"])
    loaded, _, _ = load_agent(str(tmp_path), env, "cpu")  # an ordinary checkpoint
    assert (
        evaluate(agent_policy(loaded), env, 20)["returns"]
        == evaluate(agent_policy(net), env, 20)["returns"]
    )


def test_dagger_config_errors_name_the_key():
    with pytest.raises(ConfigError, match="algo.teacher"):
        DaggerConfig(teacher="oracle")
    with pytest.raises(ConfigError, match="algo.name"):
        algo_config({"name": "ppo2"})
    with pytest.raises(ConfigError, match="algo.lr"):
        DaggerConfig(lr=float("inf"))


@pytest.mark.slow
def test_the_beyond_recipe_beats_random_in_a_small_env(tmp_path):
    """The recipe (rl_mapping.experiments.beyond.RECIPE: DART with the carry-on sweep at the
    controls, three channels more than the paper's) on an 8×8 map."""
    from dataclasses import replace

    from rl_mapping.experiments.beyond import RECIPE

    env = replace(RECIPE.env, size=8, episode_length=30)
    app = tiny_app(env, episodes=96, num_envs=16)
    app = replace(app, arch=RECIPE.arch, algo=replace(RECIPE.algo, lr=3e-3))
    net, _ = train(app, tmp_path)
    net.eval()
    learned = evaluate(agent_policy(net), env, 100)
    rand = evaluate(make_policy("random"), env, 100)
    assert net.trunk.mlp[0].in_features == 5 * (15**2 + 49)  # the paper's two + three
    assert learned["ci95"][0] > rand["ci95"][1], (learned["mean"], rand["mean"])


@pytest.mark.parametrize("noise", [0.0, 0.4])
def test_dart_noise_moves_that_share_of_the_teachers_steps_and_keeps_its_labels(noise):
    from rl_mapping.env.mapping_env import MappingEnv
    from rl_mapping.learners.imitation import dagger_episodes
    from rl_mapping.learners.learner import adam, make_net

    app = tiny_app(EnvConfig(size=6, episode_length=50), num_envs=64)
    app.algo = DaggerConfig(teacher_noise=noise, buffer=64 * 50)
    env = MappingEnv(app.env, 64)
    env.reset(0)
    net = make_net(app, "cpu")
    replay = Replay(app.algo.buffer, (env.channels, env.cfg.window, env.cfg.window), "cpu")
    teacher, gen = AlwaysRight(), torch.Generator().manual_seed(0)
    dagger_episodes(env, teacher, net, adam(net.parameters(), 1e-3), replay, app, gen, 1.0)
    executed = torch.stack(teacher.executed)  # [T, B]: the teacher acts on every step (β = 1)
    assert torch.equal(replay.actions, torch.full((64 * 50,), 2))  # every label its own
    # a random move is "right" a quarter of the time: (3/4)·noise of the moves differ
    assert abs(float((executed != 2).float().mean()) - 0.75 * noise) < 0.03


def test_dart_noise_outside_zero_to_one_names_the_key():
    with pytest.raises(ConfigError, match=r"algo\.teacher_noise"):
        DaggerConfig(teacher_noise=1.0)


def test_teacher_carry_on_is_refused_for_a_teacher_without_a_pointer():
    with pytest.raises(ConfigError, match=r"algo\.teacher_carry_on.*sweep or oracle_sweep"):
        DaggerConfig(teacher="horizon", teacher_carry_on=True)
    assert DaggerConfig(teacher="sweep", teacher_carry_on=True).teacher_carry_on


def test_a_planner_teachers_options_reach_it_and_a_wrong_one_is_named():
    from rl_mapping.config import TrainApp
    from rl_mapping.learners import imitation

    env = EnvConfig(sensor="range", num_actions=6)
    algo = DaggerConfig(teacher_carry_on=True, teacher_options={"lane_spacing": 5, "skip_nats": 2})
    teacher = imitation.make_teacher(TrainApp(env=env, algo=algo), "cpu")
    assert (teacher.carry_on, teacher.lane_spacing, teacher.skip_nats) == (True, 5, 2)
    for wrong, key in (({"lane_gap": 5}, "algo.teacher_options"), ({"horizon": 2}, "horizon")):
        bad = TrainApp(env=env, algo=DaggerConfig(teacher_options=wrong))
        with pytest.raises((ValueError, ConfigError), match=key):
            imitation.make_teacher(bad, "cpu")
    with pytest.raises(ConfigError, match=r"algo\.teacher_options.*checkpoint"):
        DaggerConfig(teacher="checkpoint", teacher_path="x", teacher_options={"horizon": 2})


def test_a_learned_teacher_names_its_keys():
    with pytest.raises(ConfigError, match=r"algo\.teacher_path"):
        DaggerConfig(teacher="checkpoint")  # no path
    with pytest.raises(ConfigError, match=r"algo\.teacher_path"):
        DaggerConfig(teacher="sweep", teacher_path="models/dart/seed0")  # a path for a planner
    with pytest.raises(ConfigError, match=r"algo\.teacher_search_weight.*0 unless"):
        DaggerConfig(teacher="sweep", teacher_search_weight=2.0)
    for bad in (-1.0, math.inf, math.nan):
        with pytest.raises(ConfigError, match=r"algo\.teacher_search_weight"):
            DaggerConfig(teacher="checkpoint", teacher_path="x", teacher_search_weight=bad)
    with pytest.raises(ConfigError, match=r"algo\.teacher_horizon"):
        DaggerConfig(teacher="checkpoint", teacher_path="x", teacher_horizon=0)
    with pytest.raises(ConfigError, match=r"algo\.init"):
        DaggerConfig(init=" ")


def test_expert_iteration_starts_from_its_init_and_labels_with_the_searching_teacher(tmp_path):
    """algo.teacher=checkpoint: a trained agent searching (learners.acting.Searched) labels the
    states; algo.init: the student starts from those weights, not a fresh net."""
    from dataclasses import replace

    from rl_mapping.learners import imitation
    from rl_mapping.learners.acting import Searched

    env = EnvConfig(size=6, episode_length=20)
    app = tiny_app(env, episodes=16, num_envs=16)
    app.algo = DaggerConfig(lr=3e-3)
    first, _ = train(app, tmp_path / "first")
    tuned = replace(
        app,
        algo=DaggerConfig(
            teacher="checkpoint",
            teacher_path=str(tmp_path / "first"),
            teacher_search_weight=2.0,
            teacher_horizon=2,
            init=str(tmp_path / "first"),
            lr=1e-12,  # Adam moves each weight by about lr a step: the init stays
        ),
    )
    teacher = imitation.make_teacher(tuned, "cpu")
    assert isinstance(teacher, Searched) and teacher.planner.horizon == 2
    assert teacher.bumps is teacher.planner.bumps  # the move made is recorded there
    assert not any(p.requires_grad for p in teacher.net.parameters())  # frozen
    net, _ = train(tuned, tmp_path / "tuned")
    for name, weight in first.state_dict().items():
        torch.testing.assert_close(net.state_dict()[name], weight, atol=1e-8, rtol=0)
    fresh, _ = train(replace(tuned, algo=replace(tuned.algo, init=None)), tmp_path / "fresh")
    weight = "policy.weight"
    assert not torch.allclose(fresh.state_dict()[weight], first.state_dict()[weight])
    alone = replace(tuned.algo, teacher_search_weight=0.0)
    plain = imitation.make_teacher(replace(tuned, algo=alone), "cpu")
    assert not isinstance(plain, Searched)  # the net alone, as evaluate.py would act


def test_the_expert_iteration_recipe_pairs_each_student_with_its_own_ensemble():
    """conf/experiment/dart_search.yaml: student s starts from models/dart/seed<s> and learns
    from ensemble s // 5 searching as the beyond table's first row does."""
    from rl_mapping.experiments.beyond import PLAIN_ROW, SEARCHES
    from rl_mapping.run.recipes import recipe

    for seed, ensemble in ((0, 0), (4, 0), (5, 1), (14, 2)):
        algo = recipe("dart_search", f"seed={seed}").algo
        assert algo.init == f"models/dart/seed{seed}"
        assert algo.teacher_path == f"models/dart_ensemble/seed{ensemble}"
    search = SEARCHES[PLAIN_ROW]
    assert (algo.teacher_search_weight, algo.teacher_horizon, algo.teacher_distance_cost) == (
        search.search_weight,
        search.horizon,
        search.distance_cost,
    )


def test_a_missing_teacher_is_refused_naming_its_key_before_the_run_writes(tmp_path):
    from rl_mapping.checkpoint import CheckpointError
    from rl_mapping.run.runs import preflight

    app = tiny_app()
    app.algo = DaggerConfig(teacher="checkpoint", teacher_path=str(tmp_path / "nothing"))
    with pytest.raises(CheckpointError, match=r"algo\.teacher_path: checkpoint .* does not exist"):
        preflight(app, tmp_path / "run", "cpu")
    assert not (tmp_path / "run").exists()


def test_a_teacher_that_cannot_run_in_the_env_is_refused_before_the_run():
    from rl_mapping.config import TrainApp

    for env, teacher in [
        (EnvConfig(sensor="range", num_actions=6), "infogain"),
        (EnvConfig(num_agents=2), "horizon"),
    ]:
        with pytest.raises(ConfigError, match="algo.teacher.*(needs env.sensor=local|one drone)"):
            TrainApp(env=env, algo=DaggerConfig(teacher=teacher))
    with pytest.raises(ConfigError, match=r"algo.teacher_horizon=1000.*\[1, 5\]"):
        DaggerConfig(teacher_horizon=1000)


def test_dagger_trains_several_drones_with_the_teacher_drawn_per_episode(tmp_path):
    env = EnvConfig(size=6, episode_length=20, num_agents=2)
    app = tiny_app(env, episodes=16, num_envs=8)
    app.arch.name = "egocentric"
    app.algo = DaggerConfig(teacher="infogain", beta_episodes=8, teacher_noise=0.2)
    net, summary = train(app, tmp_path)
    assert math.isfinite(summary["last100_mean"]), summary.keys()


def test_the_replay_estimate_is_the_replay_buffer_allocated():
    env = EnvConfig(size=6, num_agents=2, **ALL_CHANNELS)
    app = TrainApp(env=env, algo=DaggerConfig(teacher="frontier", buffer=100))
    built = MappingEnv(env, 1, "cpu")
    replay = imitation.Replay(100, (built.channels, env.window, env.window), torch.device("cpu"))
    assert imitation.replay_bytes(app) == replay.obs.nbytes + replay.actions.nbytes


def test_a_replay_or_batch_that_cannot_fit_is_refused_before_training(tmp_path):
    app = tiny_app()
    for algo in (
        DaggerConfig(teacher="frontier", buffer=10**12),
        DaggerConfig(teacher="frontier", batch_size=10**11),
    ):
        with pytest.raises(ConfigError, match="algo.buffer|algo.batch_size"):
            imitation.train(replace(app, algo=algo), tmp_path)


def test_a_replay_too_large_is_refused_before_the_run_dir_is_written(tmp_path):
    app = replace(tiny_app(), algo=DaggerConfig(teacher="frontier", batch_size=10**11))
    with pytest.raises(ConfigError, match="algo.batch_size"):
        train_run(app, tmp_path / "run")
    assert not (tmp_path / "run").exists()


def test_evaluations_come_every_whole_number_of_batches():
    # eval_every 250 with batches of 32 episodes: every 7 batches (224, 448, …), as always
    every = imitation.EveryBatches(250, 32)
    assert [e for e in range(32, 1000, 32) if every.due(e)] == [224, 448, 672, 896]
    assert [e for e in range(8, 40, 8) if imitation.EveryBatches(4, 8).due(e)] == [8, 16, 24, 32]


def test_dagger_runs_the_shared_loop_and_a_signal_stops_it_saying_it_cannot_resume(
    tmp_path, monkeypatch
):
    import signal

    from rl_mapping.learners import onpolicy
    from rl_mapping.learners.learner import Stopped, StopRequested

    class AlreadyRequested(StopRequested):
        def __enter__(self):
            self.requested, self.signum = True, signal.SIGTERM
            return self

    app = tiny_app(EnvConfig(size=6, episode_length=10), episodes=16, num_envs=8)
    app.algo = DaggerConfig(beta_episodes=8)
    _, summary = train(app, tmp_path / "whole")  # DAgger's units: gradient steps, episodes
    assert summary["updates"] == 16 * 10 // 8 and summary["n_steps"] == 10
    monkeypatch.setattr(onpolicy, "StopRequested", AlreadyRequested)
    with pytest.raises(Stopped, match="stopped at episode 8: a DAgger run is not resumable"):
        train(app, tmp_path / "stopped")
