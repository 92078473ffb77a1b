"""Hydra sweeps and launchers, the aggregation report, TensorBoard's hparams."""

import json
import subprocess
import sys

import pytest
from hydra import compose, initialize_config_dir

from tests.helpers import ROOT, TINY

TINY = [*TINY, "train.episodes=16", "train.eval_episodes=20"]


@pytest.mark.slow
def test_basic_launcher_sweep_and_report(tmp_path):
    sweep = tmp_path / "sweep"
    proc = subprocess.run(
        [
            sys.executable,
            "train.py",
            "-m",
            "arch=mlp",
            "seed=0,1",
            *TINY,
            f"hydra.sweep.dir={sweep}",
        ],
        cwd=ROOT,
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 0, proc.stderr
    evals = sorted(sweep.rglob("eval.json"))
    assert len(evals) == 2
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "rl_mapping.run.report",
            str(sweep),
            "--json",
            str(tmp_path / "r.json"),
        ],
        cwd=ROOT,
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 0, proc.stderr
    rows = json.loads((tmp_path / "r.json").read_text())["rows"]
    assert len(rows) == 1 and rows[0]["seeds"] == 2 and rows[0]["maps"] == 20
    assert "across seeds" in proc.stdout and "| MLP (size=6, episode_length=20) |" in proc.stdout
    assert "184.61" not in proc.stdout  # not the paper's env: no paper figure beside it

    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    run = evals[0].parent
    tags = EventAccumulator(str(run)).Reload().Tags()
    assert "hparams/heldout_return" in tags["scalars"]


def hydra_cfg(*overrides):
    with initialize_config_dir(str(ROOT / "conf"), version_base="1.3"):
        return compose("config", overrides=list(overrides), return_hydra_config=True)


def test_default_config_needs_no_launcher_plugin():
    launcher = hydra_cfg().hydra.launcher
    assert launcher._target_ == "hydra._internal.core_plugins.basic_launcher.BasicLauncher"


def test_joblib_launcher_resolves():
    pytest.importorskip("hydra_plugins.hydra_joblib_launcher")
    launcher = hydra_cfg("hydra/launcher=joblib", "hydra.launcher.n_jobs=2").hydra.launcher
    assert launcher._target_.endswith("JoblibLauncher") and launcher.n_jobs == 2


def test_submitit_slurm_launcher_resolves():
    pytest.importorskip("hydra_plugins.hydra_submitit_launcher")
    cfg = hydra_cfg(
        "hydra/launcher=submitit_slurm",
        "hydra.launcher.partition=gpu",
        "hydra.launcher.gpus_per_node=1",
        "hydra.launcher.timeout_min=240",
    )
    launcher = cfg.hydra.launcher
    assert launcher._target_.endswith("SlurmLauncher")
    assert launcher.partition == "gpu" and launcher.gpus_per_node == 1
    assert launcher.timeout_min == 240
