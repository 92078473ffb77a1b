"""resuming.py: a run stopped by a signal or killed resumes to the bits of an uninterrupted
one; resumes that would train something else, or find nothing, are refused and write nothing."""

import math
import shutil
import signal
import subprocess
import sys
import time
from dataclasses import replace
from pathlib import Path

import pytest
import torch

from rl_mapping import checkpoint
from rl_mapping.config import ConfigError, EnvConfig, TrainConfig
from rl_mapping.learners import a2c, learner, resuming
from rl_mapping.learners.a2c import train
from rl_mapping.learners.loading import load_agent
from rl_mapping.run.runs import train_run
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


def test_resume_refuses_settings_that_change_the_updates(tmp_path):
    app = tiny_app(episodes=16)
    a2c.train(app, tmp_path)
    for key, value in (("lr", 1e-3), ("gamma", 0.9), ("n_steps", 4), ("num_envs", 4)):
        changed = replace(app, train=replace(app.train, episodes=32, resume=True, **{key: value}))
        with pytest.raises(checkpoint.CheckpointError, match=f"train.{key}="):
            a2c.train(changed, tmp_path)
    longer = replace(app, train=replace(app.train, episodes=24, resume=True, eval_maps=5))
    assert a2c.train(longer, tmp_path)[1]["episodes_trained"] == 24  # lengths may change


def test_resume_that_finds_nothing_is_an_error(tmp_path):
    missing = tiny_app(resume=str(tmp_path / "nowhere"))
    with pytest.raises(checkpoint.CheckpointError, match="no such run directory"):
        a2c.train(missing, tmp_path / "run")
    (tmp_path / "empty").mkdir()
    with pytest.raises(checkpoint.CheckpointError, match="no checkpoint to resume"):
        a2c.train(tiny_app(resume=str(tmp_path / "empty")), tmp_path / "run")
    with pytest.raises(checkpoint.CheckpointError, match="weights only"):
        a2c.train(
            replace(tiny_app(resume=str(ROOT / "models" / "mlp" / "seed0"))), tmp_path / "run2"
        )


def test_nonfinite_values_are_refused_at_start_and_never_saved(tmp_path):
    with pytest.raises(ConfigError, match="train.lr"):
        TrainConfig(lr=math.inf)
    with pytest.raises(ConfigError, match="train.gamma"):
        TrainConfig(gamma=math.nan)
    app = tiny_app(episodes=16)
    one = learner.make_learner(app, tmp_path, slice(0, 8), torch.device("cpu"))
    with torch.no_grad():
        one.net.policy.weight.fill_(math.nan)
    with pytest.raises(learner.NonFiniteError, match="not saved"):
        resuming.save(one, learner.Progress(), tmp_path / "x.pt")
    assert not (tmp_path / "x.pt").exists()
    # a file with NaN weights written by other means is refused when loaded
    state = {"config": {}, "model": {"w": torch.tensor([math.nan])}, "episode": 0}
    checkpoint.save(tmp_path / "nan.pt", state)
    with pytest.raises(checkpoint.CheckpointError, match="non-finite weights in w"):
        load_agent(str(tmp_path / "nan.pt"), EnvConfig(), "cpu")


def test_a_refused_resume_writes_nothing_into_its_target(tmp_path):
    target = tmp_path / "shipped"
    shutil.copytree(ROOT / "models" / "mlp" / "seed0", target)
    before = sorted(p.relative_to(target) for p in target.rglob("*"))
    app = replace(tiny_app(), env=EnvConfig(), train=replace(tiny_app().train, resume=True))
    with pytest.raises(checkpoint.CheckpointError, match="weights only"):
        train_run(app, target)
    assert sorted(p.relative_to(target) for p in target.rglob("*")) == before


def test_a_refused_changed_settings_resume_leaves_no_events_file(tmp_path):
    app = tiny_app(episodes=8)
    train(app, tmp_path)
    before = sorted(p.name for p in tmp_path.iterdir())
    changed = replace(app, train=replace(app.train, episodes=16, lr=1e-3, resume=True))
    with pytest.raises(checkpoint.CheckpointError, match="train.lr"):
        train_run(changed, tmp_path)
    assert sorted(p.name for p in tmp_path.iterdir()) == before
