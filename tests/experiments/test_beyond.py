"""experiments/beyond*.py: the beyond table's recipes are the ones its records were made with."""

import json
from dataclasses import asdict

import pytest

from rl_mapping.experiments.beyond_runs import FINE_TUNE
from rl_mapping.runinfo import REPO


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_the_fine_tuning_recipe_is_the_one_its_committed_runs_were_trained_with(seed):
    """conf/experiment/dagger_ppo.yaml (once a Python constant) composes to the config each
    committed fine-tuning run recorded, but for the seed and the weights it started from (keys
    added since, at their defaults, are not in the records)."""
    record = REPO / "results" / "beyond" / "runs" / "ppo" / f"seed{seed}" / "eval.json"
    trained = json.loads(record.read_text())["config"]
    ours = asdict(FINE_TUNE)
    for part in ("env", "arch", "train", "algo"):
        recorded = {**trained[part], "init": None} if part == "algo" else trained[part]
        recorded = {k: v for k, v in recorded.items() if k in ours[part]}  # old union keys
        mine = {k: ours[part][k] for k in recorded} | ({"init": None} if part == "algo" else {})
        assert mine == recorded, part
    assert trained["algo"]["init"] and trained["seed"] == seed
