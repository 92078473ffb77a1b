"""Crash safety, safe checkpoints, numerical guard, strict configs, seed hygiene."""

import os
import pickle
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import torch
from hydra import compose, initialize_config_dir
from hydra.errors import HydraException

from rl_mapping import checkpoint
from rl_mapping.compose import validate
from rl_mapping.config import ConfigError, TrainApp
from rl_mapping.env import seeding
from rl_mapping.env.seeding import EVAL_EPISODES, TRAIN_EPISODES, episode_seed, eval_episode
from rl_mapping.eval_config import EvalApp
from rl_mapping.learners import a2c, learner
from tests.helpers import ROOT, TINY, tiny_app

TINY = [*TINY, "train.eval_episodes=0"]


def start_train(run_dir, episodes):
    return subprocess.Popen(
        [
            sys.executable,
            str(ROOT / "train.py"),
            *TINY,
            f"train.episodes={episodes}",
            f"hydra.run.dir={run_dir}",
            *(["train.resume=true"] if run_dir.exists() else []),
        ],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def wait_for(path: Path, proc, timeout=120):
    deadline = time.time() + timeout
    while not path.exists():
        assert proc.poll() is None, proc.communicate()
        assert time.time() < deadline, f"{path} never appeared"
        time.sleep(0.02)


def final_state(run_dir):
    return checkpoint.load(run_dir / "checkpoints" / "final.pt")


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory):
    run_dir = tmp_path_factory.mktemp("straight") / "run"
    proc = start_train(run_dir, 400)
    out, err = proc.communicate(timeout=300)
    assert proc.returncode == 0, err
    return final_state(run_dir)


def same_run(a, b):
    assert a["history"] == b["history"] and a["episode"] == b["episode"]
    for key, value in a["model"].items():
        assert torch.equal(value, b["model"][key]), key


@pytest.mark.slow
def test_sigkill_then_resume_matches_an_uninterrupted_run(tmp_path, uninterrupted):
    run_dir = tmp_path / "run"
    proc = start_train(run_dir, 400)
    wait_for(checkpoint.episode_path(run_dir, 96), proc)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert not (run_dir / "checkpoints" / "final.pt").exists()
    proc = start_train(run_dir, 400)
    out, err = proc.communicate(timeout=300)
    assert proc.returncode == 0, err
    assert "resumed from" in out
    same_run(final_state(run_dir), uninterrupted)


@pytest.mark.slow
def test_sigint_saves_a_checkpoint_then_resume_matches(tmp_path, uninterrupted):
    run_dir = tmp_path / "run"
    proc = start_train(run_dir, 400)
    wait_for(checkpoint.episode_path(run_dir, 16), proc)
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    assert f"train.resume={run_dir}" in err  # one resume instruction, the one usage.md gives
    proc = start_train(run_dir, 400)
    out, err = proc.communicate(timeout=300)
    assert proc.returncode == 0, err
    same_run(final_state(run_dir), uninterrupted)


@pytest.mark.slow
def test_sigterm_stops_within_one_update_and_resume_matches(tmp_path, uninterrupted):
    """A stop mid-episode saves the env state too: exit 143, then an exact resume."""
    run_dir = tmp_path / "run"
    proc = start_train(run_dir, 400)
    wait_for(checkpoint.episode_path(run_dir, 24), proc)
    time.sleep(0.05)
    proc.send_signal(signal.SIGTERM)
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 143, err
    stops = list((run_dir / "checkpoints").glob("episode_*_update_*.pt"))
    assert len(stops) == 1
    proc = start_train(run_dir, 400)
    out, err = proc.communicate(timeout=300)
    assert proc.returncode == 0, err
    assert f"resumed from {stops[0]}" in out
    same_run(final_state(run_dir), uninterrupted)


def test_corrupt_and_truncated_checkpoints_name_the_file_and_resume_falls_back(tmp_path):
    a2c.train(tiny_app(episodes=16), tmp_path)
    good = checkpoint.episode_path(tmp_path, 8)
    assert good.is_file()
    final = tmp_path / "checkpoints" / "final.pt"
    data = final.read_bytes()
    final.write_bytes(data[: len(data) // 2])  # truncated
    with pytest.raises(checkpoint.CheckpointError, match="final.pt cannot be read"):
        checkpoint.load(final)
    junk = tmp_path / "junk.pt"
    junk.write_bytes(os.urandom(1000))
    with pytest.raises(checkpoint.CheckpointError, match="junk.pt"):
        checkpoint.load(junk)
    path, state = checkpoint.load_latest(tmp_path)
    assert path == good and state["episode"] == 8
    plain = tmp_path / "plain.pt"
    torch.save({"model": {}}, plain)
    with pytest.raises(checkpoint.CheckpointError, match="not an rl-mapping checkpoint"):
        checkpoint.load(plain)


class Exploit:
    def __reduce__(self):
        return (os.system, (f"touch {self.marker}",))


@pytest.mark.filterwarnings("ignore:Detected pickle protocol")
def test_a_pickle_that_would_run_code_is_refused(tmp_path):
    marker = tmp_path / "pwned"
    Exploit.marker = marker
    evil = tmp_path / "evil.pt"
    evil.write_bytes(pickle.dumps({"format": checkpoint.FORMAT, "model": Exploit()}))
    with pytest.raises(checkpoint.CheckpointError, match="evil.pt"):
        checkpoint.load(evil)
    assert not marker.exists()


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


BAD_TRAIN = [
    ("env.size=1", "env.size"),
    ("env.size=abc", "env.size"),
    ("env.prior=1.5", "env.prior"),
    ("env.prior=-0.1", "env.prior"),
    ("env.sensor_accuracy=0.5", "env.sensor_accuracy"),
    ("env.sensor_accuracy=1.2", "env.sensor_accuracy"),
    ("env.episode_length=0", "env.episode_length"),
    ("env.num_actions=5", "env.num_actions"),
    ("env.map=city", "env.map"),
    ("env.sensor=lidar", "env.sensor"),
    ("train.lr=0", "train.lr"),
    ("train.lr=-1e-4", "train.lr"),
    ("train.num_envs=0", "train.num_envs"),
    ("train.episodes=0", "train.episodes"),
    ("train.episodes=many", "train.episodes"),
    ("train.n_steps=0", "train.n_steps"),
    ("train.gamma=1.5", "train.gamma"),
    ("train.max_grad_norm=0", "train.max_grad_norm"),
    ("train.lr_decay=0", "train.lr_decay"),
    ("train.entropy_coef=-1", "train.entropy_coef"),
    ("+train.typo=1", "train.typo"),
    ("+env.nsize=1", "env.nsize"),
    ("seed=-1", "seed"),
    ("device=tpu", "device"),
    ("arch.hidden=0", "arch.hidden"),
]
BAD_EVAL = [
    ("eval.episodes=0", "eval.episodes"),
    ("eval.batch_size=0", "eval.batch_size"),
    ("eval.seed=-3", "eval.seed"),
    ("eval.device=tpu", "eval.device"),
    ("policy.name=greedy", "policy.name"),
    ("policy.temperature=0", "policy.temperature"),
    ("policy.temperature=0.5", "policy.temperature"),  # myopic has no logits to cool
    ("policy.search_weight=-1", "policy.search_weight"),
    ("policy.search_weight=2", "policy.search_weight"),  # nor logits to search on
    ("+eval.maps=3", "eval.maps"),
]


def composed(config_name, override):
    with initialize_config_dir(str(ROOT / "conf"), version_base="1.3"):
        return compose(config_name, overrides=[override])


# Values of the wrong type fail when Hydra composes conf/ on the typed schema, naming the key.
WRONG_TYPE = {"env.size=abc", "train.episodes=many"}


@pytest.mark.parametrize(("override", "key"), BAD_TRAIN)
def test_bad_train_config_fails_naming_the_key(override, key):
    from hydra.errors import ConfigCompositionException

    if override in WRONG_TYPE:
        with pytest.raises(ConfigCompositionException) as composing:
            composed("config", override)
        assert f"full_key: {key}" in str(composing.value.__cause__)
        return
    with pytest.raises(ConfigError) as err:
        validate(composed("config", override), TrainApp)
    assert str(err.value).startswith(key) and "\n" not in str(err.value)


@pytest.mark.parametrize(("override", "key"), BAD_EVAL)
def test_bad_eval_config_fails_naming_the_key(override, key):
    with pytest.raises(ConfigError) as err:
        validate(composed("evaluate", override), EvalApp)
    assert str(err.value).startswith(key)


@pytest.mark.parametrize(
    ("config_name", "override"), [("config", "arch=transformer"), ("evaluate", "policy=oracle")]
)
def test_unknown_group_choice_lists_the_options(config_name, override):
    with pytest.raises(HydraException, match="Available options"):
        composed(config_name, override)


def test_train_and_eval_seeds_come_from_disjoint_ranges():
    assert TRAIN_EPISODES.stop <= EVAL_EPISODES.start
    train_seeds = {episode_seed(s, k, "map") for s in range(3) for k in range(2000)}
    eval_seeds = {episode_seed(s, eval_episode(k), "map") for s in range(3) for k in range(2000)}
    assert not train_seeds & eval_seeds
    assert all(seed < 2**31 for seed in train_seeds) and all(s >= 2**31 for s in eval_seeds)
    with pytest.raises(AssertionError):
        seeding.train_episode(2**31)
