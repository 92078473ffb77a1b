"""experiments/beyond.py and beyond_runs.py: the beyond table's recipes are the ones its records
were made with, and its row spec (conf/table/beyond.yaml) says what they do."""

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


def test_the_row_specs_labels_say_what_the_recipes_do():
    """conf/table/beyond.yaml's labels spell out the ensembles' sizes and the searches' settings:
    they are the recipes' (a change there must change the label), and every row's search,
    records and weights name things that exist."""
    from rl_mapping.experiments.beyond import STUDY
    from rl_mapping.experiments.beyond_runs import (
        ENSEMBLE,
        ROWS,
        SEARCH,
        SEARCHES,
        SMALL_ENSEMBLE,
        TIMED,
        records_of,
    )
    from rl_mapping.run.planners import PLANNERS

    label = {name: row["label"] for name, row in ROWS.items()}
    assert label["dart_ensemble"].startswith(f"{ENSEMBLE} DART students")
    assert label["dart_ensemble3"].startswith(f"{SMALL_ENSEMBLE} DART students")
    assert (
        f"timed horizon-{TIMED.horizon} search (weight {TIMED.search_weight:g} → "
        f"{TIMED.search_weight_final:g}" in label["dart_ensemble_timed_search"]
    )
    assert (
        f"horizon-{SEARCH.horizon} search on their logits (weight {SEARCH.search_weight:g};"
        in label["dart_ensemble_search"]
    )
    assert SEARCHES == {"dart_ensemble_timed_search": TIMED, "dart_ensemble_search": SEARCH}
    for name, row in ROWS.items():
        assert set(row) <= {"label", "signal", "search", "records", "weights"}, name
        assert (REPO / "results" / "beyond" / "runs" / records_of(name)).is_dir(), name
        if "weights" in row:
            assert (REPO / "models" / row["weights"] / "seed0").is_dir(), name
    assert set(STUDY.planners) <= set(PLANNERS)
