"""run/runs.py: run dirs that resume the latest, threads, and exit codes of one line."""

import json
import subprocess
import sys

import pytest

from tests.helpers import ROOT, TINY


def run(*args):
    return subprocess.run(
        [sys.executable, *args], cwd=ROOT, capture_output=True, text=True, timeout=300
    )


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
    proc = run("train.py", *TINY, "train.resume=/no/such/run")
    assert proc.returncode == 2 and "no such run directory" in proc.stderr
    proc = run(
        "-c",
        "from rl_mapping.run.runs import set_threads; import torch; set_threads(1); "
        "print(torch.get_num_threads())",
    )
    assert proc.stdout.strip() == "1"


def test_a_file_system_error_is_one_line(capsys):
    from rl_mapping.run.runs import exit_codes

    with pytest.raises(SystemExit) as stop:
        with exit_codes():
            raise OSError(28, "No space left on device", "/full/disk/x.pt")
    assert stop.value.code == 1
    assert capsys.readouterr().err.strip() == "error: No space left on device (/full/disk/x.pt)"


def test_every_algorithm_writes_the_same_eval_json_keys(tmp_path):
    """A2C, PPO, staggered and DAgger runs (each through train_run, as train.py makes them)
    write one set of keys into eval.json, so any table reads any run."""
    from dataclasses import replace

    from rl_mapping.config import DaggerConfig, PPOConfig
    from rl_mapping.run.runs import train_run
    from tests.helpers import tiny_app

    app = tiny_app(episodes=16, eval_episodes=4)
    apps = {
        "a2c": app,
        "ppo": replace(app, algo=PPOConfig(minibatches=2)),
        "dagger": replace(app, arch=replace(app.arch, name="egocentric"), algo=DaggerConfig()),
        "staggered": replace(app, train=replace(app.train, stagger=True)),
    }
    keys = {name: set(train_run(a, tmp_path / name)) for name, a in apps.items()}
    assert keys["a2c"] == keys["ppo"] == keys["dagger"] == keys["staggered"], keys
    assert {"num_envs", "n_steps", "eval_seconds_during_training", "notebook_window_mean"} <= (
        keys["a2c"]
    )
