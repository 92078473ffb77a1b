"""make reproduce-table (experiments/__main__.py, Table 1 in experiments/reproduce.py) as a
user runs it, its switches, and Table 1's figures."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from rl_mapping.experiments.reproduce import BASELINE_NAMES
from tests.helpers import ROOT


def reproduce(tmp_path, *args):
    """`make reproduce-table PROFILE=smoke` into tmp_path; returns the process."""
    cmd = [
        sys.executable,
        "-m",
        "rl_mapping.experiments",
        "--profile",
        "smoke",
        "--root",
        str(tmp_path / "outputs"),
        "--out",
        str(tmp_path / "results"),
        *args,
    ]
    return subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)


@pytest.mark.slow  # subprocess runs of the make targets
def test_smoke_profile_writes_every_file_from_the_runs(tmp_path):
    out = tmp_path / "results"
    proc = reproduce(tmp_path, "--seeds", "2", "--maze", "1")
    assert proc.returncode == 0, proc.stderr
    for name in ("table.md", "table.json", "learning_curves.png", "environment.png", "rollout.gif"):
        assert (out / name).stat().st_size > 0, name
    table = json.loads((out / "table.json").read_text())
    rows = {r["approach"]: r for r in table["rows"]}
    assert rows["resnet"]["not_run"] and rows["mlp"]["seeds"] == 2
    # the table's figures are the runs' own: recompute the MLP row from its eval.json files
    returns = np.concatenate(
        [
            json.loads((Path(d) / "eval.json").read_text())["returns"]
            for d in rows["mlp"]["run_dirs"]
        ]
    )
    assert rows["mlp"]["mean"] == float(returns.mean())
    maze = json.loads((out / "maze_table.json").read_text())["rows"]
    assert {r["approach"] for r in maze} == {"mlp", "cnn", *BASELINE_NAMES}
    assert "184.61" not in (out / "maze_table.md").read_text()
    md = (out / "table.md").read_text()
    assert "Profile **smoke**" in md and "across seeds" in md and "not run" in md
    # a second run reuses every finished run instead of training again
    proc = reproduce(tmp_path, "--seeds", "2", "--maze", "1")
    assert proc.returncode == 0 and proc.stdout.count("reusing") == 4


@pytest.mark.slow  # subprocess runs of the make targets
def test_train_0_evaluates_the_shipped_checkpoints(tmp_path):
    out = tmp_path / "results"
    proc = reproduce(tmp_path, "--train", "0")
    assert proc.returncode == 0, proc.stderr
    rows = {r["approach"]: r for r in json.loads((out / "table.json").read_text())["rows"]}
    assert rows["mlp"]["episodes_trained"] == 10_000 and rows["mlp"]["maps"] == 20
    assert "shipped checkpoint" in rows["cnn"]["budget"]
    # a budget this device cannot run says why, as TRAIN=1 would (the paper's: "needs a GPU"),
    # not "train it (TRAIN=1)"
    from rl_mapping.experiments.reproduce import profile_budgets

    assert rows["resnet"]["not_run"]
    assert rows["resnet"]["note"] == profile_budgets("smoke", "cpu")["resnet"].note
    assert "needs a GPU" in profile_budgets("paper", "cpu")["resnet"].note


@pytest.mark.slow  # subprocess runs of the make targets
def test_train_only_fills_the_run_cache_that_the_table_then_reuses(tmp_path):
    proc = reproduce(tmp_path, "--seeds", "2", "--train-only", "mlp")
    assert proc.returncode == 0, proc.stderr
    assert not (tmp_path / "results").exists()  # no table written
    assert len(list((tmp_path / "outputs" / "smoke").glob("mlp-seed*/eval.json"))) == 2
    proc = reproduce(tmp_path, "--seeds", "2")
    assert proc.returncode == 0 and proc.stdout.count("reusing") == 2  # the MLP's two seeds
    refused = reproduce(tmp_path, "--train-only", "resnet")
    assert refused.returncode != 0 and "resnet" in refused.stderr


@pytest.mark.slow  # subprocess runs of the make targets
def test_shipped_seeds_are_what_train_0_evaluates(tmp_path, monkeypatch):
    """`--ship 1` exports each seed's weights and eval.json to models/<arch>/seed<s>/; TRAIN=0
    evaluates every shipped seed anew, map for map the run's own returns, and keeps its
    training figures."""
    from rl_mapping.experiments.tables import arch_row
    from rl_mapping.run import shipping as module

    assert reproduce(tmp_path, "--seeds", "2", "--train-only", "mlp").returncode == 0
    dirs = sorted((tmp_path / "outputs" / "smoke").glob("mlp-seed*"))
    runs = [{**json.loads((d / "eval.json").read_text()), "run_dir": str(d)} for d in dirs]
    monkeypatch.setattr(module, "SHIPPED", tmp_path / "models")
    module.ship(runs, "mlp")
    assert (tmp_path / "models" / "mlp" / "seed1" / "eval.json").is_file()
    shipped = module.shipped_runs("mlp", "cpu", 20)
    assert [r["config"]["seed"] for r in shipped] == [0, 1]
    for run, trained in zip(shipped, runs, strict=True):
        assert run["returns"] == pytest.approx(trained["returns"], abs=1e-4)
        assert run["train_seconds"] == trained["train_seconds"] and run["learners_in_batch"] == 2
    row = arch_row("mlp", shipped, trained_here=False)
    assert row["seeds"] == 2 and "shipped checkpoint" in row["budget"]
    assert module.shipped_runs("cnn", "cpu", 20) == []  # nothing shipped: no row
    refused = reproduce(tmp_path, "--ship", "1")  # smoke runs never overwrite models/
    assert refused.returncode != 0 and "SHIP=1" in refused.stderr


@pytest.mark.slow  # subprocess runs of the make targets
def test_profile_budgets_are_the_paper_tables_data_with_its_cpu_budgets_off_a_gpu():
    """conf/table/paper.yaml: a profile's budgets per arch, its `cpu:` ones replacing them on
    a machine without a GPU; an unknown profile is refused with the allowed ones."""
    from rl_mapping.experiments.reproduce import Budget, profile_budgets

    assert profile_budgets("quick", "cuda")["resnet"] == Budget(500, 1000, "", 16)
    assert profile_budgets("quick", "cpu")["resnet"] == Budget(16, 20, "a CPU-sized smoke run", 16)
    assert profile_budgets("quick", "cpu")["cnn"] == Budget(2500, 1000, "", 16)
    assert profile_budgets("paper", "cpu")["resnet"].episodes == 0
    with pytest.raises(SystemExit, match="'moon' is not allowed: choose one of"):
        profile_budgets("moon", "cpu")
