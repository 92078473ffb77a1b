"""Reliability, round three: no silent wrong result, memory estimates that are the buffers'
real sizes, refusals before work starts (one line, no traceback, nothing written)."""

import errno
import json
import os
import shutil
import subprocess
import sys
from dataclasses import replace

import pytest
import torch

from rl_mapping import checkpoint
from rl_mapping.cli import check_overrides, remove_if_empty
from rl_mapping.compose import validate
from rl_mapping.config import ConfigError, DaggerConfig, EnvConfig, PPOConfig, TrainApp, TrainConfig
from rl_mapping.env.mapping_env import MappingEnv
from rl_mapping.eval_config import PolicyConfig
from rl_mapping.experiments.runs import train_run
from rl_mapping.learners import imitation
from rl_mapping.learners.a2c import train
from rl_mapping.learners.loading import load_agent, write_ensemble
from rl_mapping.policies.evaluation import evaluation_bytes
from rl_mapping.runinfo import atomic_write_bytes
from tests.helpers import ROOT, tiny_app

ALL_CHANNELS = dict(time_channel=True, bump_channel=True, visited_channel=True, coord_channels=True)


def run(*args):
    return subprocess.run(
        [sys.executable, *args], cwd=ROOT, capture_output=True, text=True, timeout=300
    )


def one_line_refusal(proc, key):
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and key in lines[0] and "Traceback" not in proc.stderr, proc.stderr


# 1. silent wrong results are refusals now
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


# 2. memory estimates are the buffers' real sizes
def test_the_replay_estimate_is_the_replay_buffer_allocated():
    env = EnvConfig(size=6, num_agents=2, **ALL_CHANNELS)
    app = TrainApp(env=env, algo=DaggerConfig(teacher="frontier", buffer=100))
    built = MappingEnv(env, 1, "cpu")
    replay = imitation.Replay(100, (built.channels, env.window, env.window), torch.device("cpu"))
    assert imitation.replay_bytes(app) == replay.obs.nbytes + replay.actions.nbytes


def test_the_rollout_estimate_is_the_rollout_storage_allocated():
    from rl_mapping.learners.learner import Rollout
    from rl_mapping.learners.onpolicy import rollout_bytes

    env = EnvConfig(size=6, num_agents=2, **ALL_CHANNELS)
    app = TrainApp(env=env, train=TrainConfig(num_envs=3, n_steps=4))
    storage = Rollout.empty(4, MappingEnv(env, 2 * 3, "cpu"))  # two learners' rows
    allocated = sum(t.nbytes for t in vars(storage).values())
    assert rollout_bytes(app, learners=2) == allocated


@pytest.mark.parametrize(
    "env",
    [
        EnvConfig(size=7, num_agents=2, **ALL_CHANNELS),
        EnvConfig(size=7, sensor="range", num_actions=6, sensor_range=3),
    ],
)
def test_the_evaluation_estimate_is_the_envs_buffers(env):
    built = MappingEnv(env, 3, "cpu")
    built.reset(seed=0)
    allocated = built.observe().nbytes + built.sensor_noise.nbytes + built.policy_noise.nbytes
    assert evaluation_bytes(env, 3) == allocated


def test_a_replay_or_batch_that_cannot_fit_is_refused_before_training(tmp_path):
    app = tiny_app()
    for algo in (
        DaggerConfig(teacher="frontier", buffer=10**12),
        DaggerConfig(teacher="frontier", batch_size=10**11),
    ):
        with pytest.raises(ConfigError, match="algo.buffer|algo.batch_size"):
            imitation.train(replace(app, algo=algo), tmp_path)


# 3. what would raise after work has started is refused at start-up
def test_held_out_counts_beyond_the_held_out_range_are_refused():
    with pytest.raises(ConfigError, match="train.eval_maps"):
        TrainConfig(eval_maps=3_000_000_000)
    with pytest.raises(ConfigError, match="train.eval_episodes"):
        TrainConfig(eval_episodes=3_000_000_000)


# 4. tracebacks at start: ensembles that name themselves, teachers that cannot run, agreement
def test_ensembles_that_nest_or_grow_without_bound_are_refused(tmp_path):
    member = ROOT / "models" / "mlp" / "seed0"
    (tmp_path / "self").mkdir()
    (tmp_path / "self" / "ensemble.json").write_text(json.dumps({"members": ["."]}))
    write_ensemble(tmp_path / "a", [member])
    (tmp_path / "b").mkdir()
    (tmp_path / "b" / "ensemble.json").write_text(json.dumps({"members": ["../a"]}))
    for folder in ("self", "b"):
        with pytest.raises(checkpoint.CheckpointError, match="is an ensemble itself"):
            load_agent(str(tmp_path / folder), EnvConfig(), "cpu")
    many = {"members": [str(member)] * 33}
    (tmp_path / "many").mkdir()
    (tmp_path / "many" / "ensemble.json").write_text(json.dumps(many))
    with pytest.raises(checkpoint.CheckpointError, match="at most 32"):
        load_agent(str(tmp_path / "many"), EnvConfig(), "cpu")


@pytest.mark.slow
@pytest.mark.parametrize(
    ("args", "key"),
    [
        (["models/mlp/seed0", "nope"], "policy.name"),
        (["models/mlp/seed0", "myopic", "--maps", "0"], "--maps"),
        (["models/nothing", "myopic"], "models/nothing"),
        (["models/dart/seed0", "myopic"], "env.time_channel=true env.bump_channel=true"),
        (["models/mlp/seed0", "horizon", "--carry-on"], "policy.carry_on"),
        (["models/mlp/seed0", "myopic", "size=7"], "env.size"),
    ],
)
def test_agreement_refuses_in_one_line(args, key):
    proc = run("-m", "rl_mapping.experiments.agreement", *args)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr, proc.stderr
    assert key in proc.stderr.strip().splitlines()[-1]


# 5. unbounded work
def test_the_range_sensors_reach_is_bounded():
    with pytest.raises(ConfigError, match="env.sensor_range"):
        EnvConfig(size=30, sensor="range", num_actions=6, sensor_range=50)
    EnvConfig(size=30, sensor="range", num_actions=6, sensor_range=32)


# 6. nothing written into a directory a refused command names
def test_a_refused_resume_writes_nothing_into_its_target(tmp_path):
    target = tmp_path / "shipped"
    shutil.copytree(ROOT / "models" / "mlp" / "seed0", target)
    before = sorted(p.relative_to(target) for p in target.rglob("*"))
    app = replace(tiny_app(), env=EnvConfig(), train=replace(tiny_app().train, resume=True))
    with pytest.raises(checkpoint.CheckpointError, match="weights only"):
        train_run(app, target)
    assert sorted(p.relative_to(target) for p in target.rglob("*")) == before


def test_a_replay_too_large_is_refused_before_the_run_dir_is_written(tmp_path):
    app = replace(tiny_app(), algo=DaggerConfig(teacher="frontier", batch_size=10**11))
    with pytest.raises(ConfigError, match="algo.batch_size"):
        train_run(app, tmp_path / "run")
    assert not (tmp_path / "run").exists()


def test_a_refused_changed_settings_resume_leaves_no_events_file(tmp_path):
    app = tiny_app(episodes=8)
    train(app, tmp_path)
    before = sorted(p.name for p in tmp_path.iterdir())
    changed = replace(app, train=replace(app.train, episodes=16, lr=1e-3, resume=True))
    with pytest.raises(checkpoint.CheckpointError, match="train.lr"):
        train_run(changed, tmp_path)
    assert sorted(p.name for p in tmp_path.iterdir()) == before


def test_a_full_disk_is_refused_before_the_run_dir_is_made(tmp_path, monkeypatch):
    from collections import namedtuple

    from rl_mapping import cli

    usage = namedtuple("usage", "total used free")
    monkeypatch.setattr(cli.shutil, "disk_usage", lambda path: usage(1, 1, 2**20))
    with pytest.raises(OSError, match="no space left") as err:
        cli.check_disk([f"hydra.run.dir={tmp_path}/new/run"])
    assert err.value.filename == str(tmp_path)


def test_a_refused_runs_empty_hydra_dir_is_removed(tmp_path):
    (tmp_path / "run" / ".hydra").mkdir(parents=True)
    (tmp_path / "run" / "train.log").write_text("")
    remove_if_empty(tmp_path / "run")
    assert not (tmp_path / "run").exists()
    (tmp_path / "kept" / "checkpoints").mkdir(parents=True)
    remove_if_empty(tmp_path / "kept")
    assert (tmp_path / "kept").exists()


# 7. messages that name the right thing
def test_an_init_of_another_env_names_every_key_and_no_evaluate_option(tmp_path):
    app = TrainApp(algo=PPOConfig(init=str(ROOT / "models" / "dart" / "seed0")))
    app = replace(app, arch=replace(app.arch, name="egocentric"), device="cpu")
    from rl_mapping.learners.resuming import init_weights

    with pytest.raises(checkpoint.CheckpointError) as err:
        init_weights(app, "cpu")
    message = str(err.value)
    assert message.startswith("algo.init")
    assert "env.time_channel=true env.bump_channel=true env.visited_channel=true" in message
    assert "policy.transfer" not in message


def test_a_full_disk_names_the_file_it_was_writing(tmp_path, monkeypatch):
    def full(fd):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(os, "fsync", full)
    with pytest.raises(OSError) as err:
        atomic_write_bytes(tmp_path / "eval.json", b"{}")
    assert err.value.filename == str(tmp_path / "eval.json")
    assert not list(tmp_path.iterdir())  # no temp file left


# 8. small inputs
@pytest.mark.parametrize(
    ("argv", "key"),
    [
        (["train.episods=10"], "did you mean 'episodes'"),
        (["arch=resnett"], "did you mean 'resnet'"),
        (["+experiment=nope"], "experiment='nope'"),
        (["-m", "seed=0,1", "arch=mlp,cnnx"], "arch='cnnx'"),
        (["env.size.x=3"], None),  # below a plain field: Hydra's own checks
    ],
)
def test_misspelt_keys_and_group_options_are_named_in_one_line(argv, key):
    if key is None:
        check_overrides(argv, TrainApp)
        return
    with pytest.raises(ConfigError, match=key.replace("(", r"\(").replace("+", r"\+")):
        check_overrides(argv, TrainApp)


@pytest.mark.slow
def test_train_py_refuses_a_misspelt_key_in_one_line_and_leaves_no_run_dir(tmp_path):
    run_dir = tmp_path / "run"
    proc = run("train.py", "train.episods=10", f"hydra.run.dir={run_dir}")
    one_line_refusal(proc, "train.episods")
    proc = run("train.py", "algo=ppo", "algo.init=", f"hydra.run.dir={run_dir}")
    one_line_refusal(proc, "algo.init")
    assert not run_dir.exists()


@pytest.mark.parametrize("flag", ["--train", "--maze", "--ship"])
def test_reproduce_takes_only_zero_or_one_for_its_switches(flag, capsys, monkeypatch):
    from rl_mapping.experiments import reproduce

    monkeypatch.setattr(sys, "argv", ["reproduce", flag, "7"])
    with pytest.raises(SystemExit) as stop:
        reproduce.parse_args()
    assert stop.value.code == 2 and "invalid choice" in capsys.readouterr().err


def test_the_gymnasium_env_types_its_keywords_and_refuses_a_missing_gpu():
    import gymnasium as gym

    import rl_mapping.env.gym

    env = gym.make(rl_mapping.env.gym.ENV_ID, size="5")  # typed as a Hydra override is
    assert env.reset(seed=0)[0].shape == (2, 9, 9)
    with pytest.raises(ConfigError, match="size"):
        gym.make(rl_mapping.env.gym.ENV_ID, size="five")
    if not torch.cuda.is_available():
        with pytest.raises(ConfigError, match="device='cuda'"):
            rl_mapping.env.gym.DisasterMappingVectorEnv(2, device="cuda")


def test_validate_names_the_key_of_a_wrong_type():
    with pytest.raises(ConfigError, match="train.episodes"):
        validate({"train": {"episodes": "many"}}, TrainApp)
