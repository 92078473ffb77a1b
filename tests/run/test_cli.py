"""train.py and evaluate.py as a newcomer meets them: the budget and an estimate first, the
run dir at the end, a GIF in the run dir before the evaluation, nothing left by a refusal."""

import os
import subprocess
import sys

import pytest

from rl_mapping.config import ConfigError, EnvConfig, TrainApp
from rl_mapping.run.cli import check_overrides, evaluate_command, remove_if_empty
from rl_mapping.runinfo import run_lock
from tests.helpers import ROOT, TINY


def run(*args):
    return subprocess.run(
        [sys.executable, *args], cwd=ROOT, capture_output=True, text=True, timeout=300
    )


def one_line_refusal(proc, key):
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and key in lines[0] and "Traceback" not in proc.stderr, proc.stderr


@pytest.mark.slow  # subprocess runs
def test_train_says_its_budget_an_estimate_and_where_it_went(tmp_path):
    run_dir = tmp_path / "run"
    proc = run(
        "train.py", *TINY, "train.episodes=40", "train.eval_episodes=2", f"hydra.run.dir={run_dir}"
    )
    assert proc.returncode == 0, proc.stderr
    out = proc.stdout
    assert f"run dir {run_dir}" in out and "40 episodes (5 batches × 8 env(s)), 20 updates" in out
    assert "estimate:" in out and f"done: {run_dir}" in out


@pytest.mark.slow  # subprocess runs
def test_evaluate_writes_its_gif_into_the_run_dir_and_names_it(tmp_path):
    run_dir = tmp_path / "eval"
    proc = run(
        "evaluate.py",
        "policy=myopic",
        "eval.episodes=2",
        "render.gif=m.gif",
        f"hydra.run.dir={run_dir}",
    )
    assert proc.returncode == 0, proc.stderr
    assert (run_dir / "m.gif").stat().st_size > 0 and f"wrote {run_dir / 'm.gif'}" in proc.stdout
    assert f"done: {run_dir / 'eval.json'}" in proc.stdout


@pytest.mark.slow  # subprocess runs
def test_a_refused_evaluation_leaves_no_run_dir(tmp_path):
    run_dir = tmp_path / "eval"
    proc = run(
        "evaluate.py", "policy=checkpoint", "policy.path=nowhere", f"hydra.run.dir={run_dir}"
    )
    assert proc.returncode == 2 and "Traceback" not in proc.stderr, proc.stderr
    assert not run_dir.exists()


@pytest.mark.slow  # subprocess runs
def test_an_algo_key_is_checked_against_the_chosen_algorithm():
    from rl_mapping.config import ConfigError
    from rl_mapping.eval_config import EvalApp

    check_overrides(["algo=ppo", "algo.clip=0.3"], TrainApp)
    check_overrides(["+experiment=dart", "algo.teacher=frontier"], TrainApp)  # Hydra checks it
    with pytest.raises(ConfigError, match=r"algo.teacher: not a key of algo=ppo \(PPOConfig\)"):
        check_overrides(["algo=ppo", "algo.teacher=frontier"], TrainApp)
    with pytest.raises(ConfigError, match=r"algo.clip: not a key of algo=a2c"):
        check_overrides(["algo.clip=0.3"], TrainApp)  # a2c by default
    with pytest.raises(ConfigError, match="not a key of the config"):
        check_overrides(["algo.clip=0.3"], EvalApp)


@pytest.mark.slow  # subprocess runs
def test_a_refused_resume_leaves_the_run_dir_as_it_was(tmp_path):
    run_dir = tmp_path / "run"
    first = run("train.py", *TINY, "train.episodes=16", "train.eval_episodes=0",
                f"hydra.run.dir={run_dir}")  # fmt: skip
    assert first.returncode == 0, first.stderr
    before = {p: p.read_bytes() for p in run_dir.rglob("*") if p.is_file()}
    refused = run("train.py", *TINY, "env.size=7", "train.episodes=32", "train.resume=true",
                  f"hydra.run.dir={run_dir}")  # fmt: skip
    assert refused.returncode == 2 and "env.size=6 but this run has 7" in refused.stderr
    after = {p: p.read_bytes() for p in run_dir.rglob("*") if p.is_file()}
    assert after == before  # .hydra/*.yaml and train.log are the first run's


@pytest.mark.slow  # subprocess runs
def test_a_kernel_that_cannot_run_the_command_is_refused_before_its_run_dir(tmp_path):
    import os

    run_dir = tmp_path / "run"
    env = {**os.environ, "RL_MAPPING_KERNEL": "fused"}
    proc = subprocess.run(
        [sys.executable, "train.py", *TINY, "train.num_envs=16", f"hydra.run.dir={run_dir}"],
        cwd=ROOT, capture_output=True, text=True, timeout=300, env=env,
    )  # fmt: skip
    assert proc.returncode == 2 and "Traceback" not in proc.stderr, proc.stderr
    assert "RL_MAPPING_KERNEL='fused' is not possible" in proc.stderr and not run_dir.exists()
    env["RL_MAPPING_KERNEL"] = "bogus"
    proc = subprocess.run(
        [sys.executable, "evaluate.py", "policy=random", "eval.episodes=2",
         f"hydra.run.dir={run_dir}"],
        cwd=ROOT, capture_output=True, text=True, timeout=300, env=env,
    )  # fmt: skip
    assert proc.returncode == 2 and "RL_MAPPING_KERNEL='bogus' is not allowed" in proc.stderr
    assert not run_dir.exists()


@pytest.mark.slow  # subprocess runs
def test_a_refusal_removes_the_empty_folders_made_for_it_inside_outputs(tmp_path):
    from rl_mapping.run.cli import remove_if_empty

    run = tmp_path / "outputs" / "eval" / "checkpoint" / "2026-12-21_07-00-00"
    (run / ".hydra").mkdir(parents=True)
    (tmp_path / "outputs" / "eval" / "myopic").mkdir()  # another policy's: kept
    remove_if_empty(run)
    assert not (tmp_path / "outputs" / "eval" / "checkpoint").exists()
    assert (tmp_path / "outputs" / "eval" / "myopic").is_dir()
    mine = tmp_path / "mine" / "run"  # outside outputs/: only the run dir goes
    mine.mkdir(parents=True)
    remove_if_empty(mine)
    assert not mine.exists() and (tmp_path / "mine").is_dir()


def test_a_run_dir_takes_one_run_at_a_time(tmp_path):
    with run_lock(tmp_path):
        with pytest.raises(ConfigError, match=f"in use by another run \\(pid {os.getpid()}\\)"):
            with run_lock(tmp_path):
                pass
    with run_lock(tmp_path):  # released
        pass


def test_run_dirs_of_the_same_second_differ():
    """Run dirs carry microseconds: two evaluations (or trainings) started in one second
    never share a dir."""
    for name in ("config", "evaluate"):
        text = (ROOT / "conf" / f"{name}.yaml").read_text()
        assert "${now:%Y-%m-%d_%H-%M-%S-%f}" in text, name


def test_a_full_disk_is_refused_before_the_run_dir_is_made(tmp_path, monkeypatch):
    from collections import namedtuple

    from rl_mapping.run import cli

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


@pytest.mark.slow
def test_train_py_refuses_a_misspelt_key_in_one_line_and_leaves_no_run_dir(tmp_path):
    run_dir = tmp_path / "run"
    proc = run("train.py", "train.episods=10", f"hydra.run.dir={run_dir}")
    one_line_refusal(proc, "train.episods")
    proc = run("train.py", "algo=ppo", "algo.init=", f"hydra.run.dir={run_dir}")
    one_line_refusal(proc, "algo.init")
    assert not run_dir.exists()


def test_evaluate_command_names_every_changed_env_key():
    env = EnvConfig(time_channel=True, bump_channel=True)
    cmd = evaluate_command("models/x/seed0", env, temperature=0.0)
    assert cmd == (
        "python evaluate.py policy=checkpoint policy.path=models/x/seed0 "
        "env.time_channel=true env.bump_channel=true policy.greedy=true"
    )
    cooled = evaluate_command("models/x/seed0", env, temperature=0.6)
    assert cooled.endswith("env.bump_channel=true policy.temperature=0.6")
    assert evaluate_command("models/x/seed0", env) == cmd.removesuffix(" policy.greedy=true")
