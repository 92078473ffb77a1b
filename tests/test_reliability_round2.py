"""Reliability, round two: the newest checkpoint wins, one run per dir, a resume computes as
before or refuses, non-finite weights are never saved or evaluated, one-line errors."""

import json
import math
import os
import stat
import subprocess
import sys
from dataclasses import replace

import pytest
import torch

from rl_mapping import checkpoint
from rl_mapping.config import ConfigError, EnvConfig, TrainConfig
from rl_mapping.hardware import resolve_device
from rl_mapping.learners import a2c, learner, resuming
from rl_mapping.learners.loading import load_agent
from rl_mapping.runinfo import atomic_write_bytes, run_lock
from tests.helpers import ROOT, TINY, tiny_app


def run(*args, check=True):
    proc = subprocess.run(
        [sys.executable, *args], cwd=ROOT, capture_output=True, text=True, timeout=300
    )
    assert not check or proc.returncode == 0, proc.stderr
    return proc


def test_the_newest_checkpoint_wins_whatever_its_name(tmp_path):
    app = tiny_app(episodes=16, checkpoint_every=8, keep_checkpoints=0)
    a2c.train(app, tmp_path)  # final.pt at episode 16, episode_000000008.pt
    resumed = replace(app, train=replace(app.train, episodes=40, resume=True))
    state = checkpoint.load(tmp_path / "checkpoints" / "final.pt")
    # the resumed run writes episode_24/32 and a new final at 40; fake an interrupted one
    # at 32 by removing the new final: episode_32 must win over an older final
    a2c.train(resumed, tmp_path)
    (tmp_path / "checkpoints" / "final.pt").unlink()
    checkpoint.save(tmp_path / "checkpoints" / "final.pt", state)  # the old final (16)
    order = [p.name for p in checkpoint.candidates(tmp_path)]
    assert order[0] == "episode_000000032.pt" and order.index("final.pt") > 0
    assert checkpoint.resolve(tmp_path).name == "episode_000000032.pt"


def test_only_the_newest_episode_checkpoints_are_kept(tmp_path):
    a2c.train(tiny_app(episodes=48, checkpoint_every=8, keep_checkpoints=2), tmp_path)
    names = sorted(p.name for p in (tmp_path / "checkpoints").iterdir())
    assert names == ["episode_000000032.pt", "episode_000000040.pt", "final.pt"]


def test_a_run_dir_takes_one_run_at_a_time(tmp_path):
    with run_lock(tmp_path):
        with pytest.raises(ConfigError, match=f"in use by another run \\(pid {os.getpid()}\\)"):
            with run_lock(tmp_path):
                pass
    with run_lock(tmp_path):  # released
        pass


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


@pytest.mark.slow
def test_checkpoints_without_their_parts_and_cuda_on_a_cpu_build_are_one_line(tmp_path):
    checkpoint.save(tmp_path / "bare.pt", {"model": {}})
    with pytest.raises(checkpoint.CheckpointError, match="lacks config, episode"):
        checkpoint.load(tmp_path / "bare.pt")
    if not torch.cuda.is_available():
        with pytest.raises(ConfigError, match="sees no CUDA GPU"):
            resolve_device("cuda:0")
        proc = run("evaluate.py", "policy=random", "eval.device=cuda", check=False)
        assert proc.returncode == 2 and len(proc.stderr.strip().splitlines()) == 1
    with pytest.raises(ConfigError, match="device"):
        from rl_mapping.config import check_device

        check_device("cuda:abc")


def test_atomic_writes_clean_up_after_a_killed_writer_and_keep_the_usual_mode(tmp_path):
    target = tmp_path / "file.json"
    stale = tmp_path / ".file.json.abc123.tmp"
    stale.write_bytes(b"half")
    atomic_write_bytes(target, b"{}")
    assert not stale.exists() and target.read_bytes() == b"{}"
    mask = os.umask(0)
    os.umask(mask)
    assert stat.S_IMODE(target.stat().st_mode) == 0o644 & ~mask


@pytest.mark.slow
def test_unique_run_dirs_resume_latest_and_threads(tmp_path):
    base = [*TINY, "train.episodes=16", "train.eval_episodes=0", "threads=1"]
    root = f"hydra.run.dir={tmp_path}/mlp/seed0/" + "${now:%H-%M-%S-%f}"
    run("train.py", *base, root)
    run("train.py", *base, root)  # a second run of the same command gets its own dir
    dirs = sorted((tmp_path / "mlp" / "seed0").iterdir())
    assert len(dirs) == 2 and all((d / "checkpoints" / "final.pt").is_file() for d in dirs)
    proc = run("train.py", *base[:-2], "train.episodes=24", "train.resume=latest", root)
    assert (
        f"resumed from {dirs[-1]}" in proc.stdout and "training to train.episodes=24" in proc.stdout
    )
    assert json.loads((dirs[-1] / "train_returns.json").read_text())["returns"].__len__() == 24
    proc = run("train.py", *TINY, "train.resume=/no/such/run", check=False)
    assert proc.returncode == 2 and "no such run directory" in proc.stderr
    proc = run(
        "-c",
        "from rl_mapping.experiments.runs import set_threads; import torch; set_threads(1); "
        "print(torch.get_num_threads())",
    )
    assert proc.stdout.strip() == "1"


@pytest.mark.slow
def test_evaluate_writes_an_annotated_gif_of_the_chosen_map(tmp_path):
    gif = tmp_path / "sweep.gif"
    proc = run(
        "evaluate.py",
        "policy=sweep",
        "env.size=8",
        "env.episode_length=20",
        "eval.episodes=4",
        "eval.progress=false",
        f"render.gif={gif}",
        "render.episode=2",
        f"hydra.run.dir={tmp_path}",
    )
    from PIL import Image

    image = Image.open(gif)
    assert image.n_frames == 11  # the start, then every second step
    returns = json.loads((tmp_path / "eval.json").read_text())["returns"]
    assert f"(return {returns[2]:.2f})" in proc.stdout  # the GIF's episode is eval.json's


HUGE = [
    ({"env": {"sensor": "range", "num_actions": 6, "sensor_range": 1000}}, "env.sensor_range"),
    ({"env": {"sensor_radius": 1000}}, "env.sensor_radius"),
    ({"env": {"num_agents": 1000}}, "env.num_agents"),
    ({"env": {"size": 100_000}}, "env.size"),
    ({"train": {"num_envs": 10**7}}, "train.num_envs"),
    ({"train": {"n_steps": 10**6, "num_envs": 16}}, "train.n_steps"),
    ({"arch": {"hidden": 10**7}}, "arch.hidden"),
]


@pytest.mark.parametrize(("override", "key"), HUGE)
def test_huge_sizes_are_refused_in_one_line_before_allocating(tmp_path, override, key):
    from rl_mapping.compose import validate
    from rl_mapping.config import TrainApp

    with pytest.raises(ConfigError, match=key.replace(".", r"\.")) as err:
        a2c.train(validate(override, TrainApp), tmp_path)
    assert len(str(err.value).splitlines()) == 1
    assert "GiB" in str(err.value) or "is not allowed" in str(err.value)


def test_odd_budgets_say_what_they_train_and_held_out_range_is_bounded(tmp_path, capsys):
    from rl_mapping.eval_config import EvalConfig

    a2c.train(tiny_app(episodes=10, num_envs=4), tmp_path)
    assert "training 12 episodes" in capsys.readouterr().out
    with pytest.raises(ConfigError, match="eval.episodes"):
        EvalConfig(episodes=2**31 + 1)


def test_checkpoint_paths_that_are_not_files_and_bad_configs_name_the_file(tmp_path):
    loop = tmp_path / "loop.pt"
    loop.symlink_to(loop)
    with pytest.raises(checkpoint.CheckpointError, match="symlink loop"):
        checkpoint.load(loop)
    with pytest.raises(checkpoint.CheckpointError, match="does not exist"):
        checkpoint.load(tmp_path / "none.pt")
    bad = tmp_path / "bad.pt"
    checkpoint.save(bad, {"config": {"env": {"size": -3}}, "model": {}, "episode": 0})
    with pytest.raises(checkpoint.CheckpointError, match=f"{bad} holds a bad config: env.size"):
        load_agent(str(bad), EnvConfig(), "cpu")


def test_a_file_system_error_is_one_line(capsys):
    from rl_mapping.experiments.runs import exit_codes

    with pytest.raises(SystemExit) as stop:
        with exit_codes():
            raise OSError(28, "No space left on device", "/full/disk/x.pt")
    assert stop.value.code == 1
    assert capsys.readouterr().err.strip() == "error: No space left on device (/full/disk/x.pt)"


def test_run_dirs_of_the_same_second_differ():
    """Run dirs carry microseconds: two evaluations (or trainings) started in one second
    never share a dir."""
    for name in ("config", "evaluate"):
        text = (ROOT / "conf" / f"{name}.yaml").read_text()
        assert "${now:%Y-%m-%d_%H-%M-%S-%f}" in text, name
