"""experiments/beyond.py: the beyond table's spec (conf/table/beyond.yaml) says what its rows
do, its recipes are the ones its records were made with, and its rows are built from their
agents' records as TRAIN=0 builds them."""

import json
from dataclasses import asdict

import pytest

from rl_mapping.eval_config import search_overrides, search_settings
from rl_mapping.experiments import beyond
from rl_mapping.figures import plot_beyond_curves
from rl_mapping.run.recipes import recipe
from rl_mapping.runinfo import REPO

RUNS = REPO / "results" / "beyond" / "runs"


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_the_fine_tuning_recipe_is_the_one_its_committed_runs_were_trained_with(seed):
    """conf/experiment/dagger_ppo.yaml (once a Python constant) composes to the config each
    committed fine-tuning run recorded, but for the seed and the weights it started from (keys
    added since, at their defaults, are not in the records)."""
    trained = json.loads((RUNS / "ppo" / f"seed{seed}" / "eval.json").read_text())["config"]
    ours = asdict(recipe(beyond.ROWS["dagger_ppo"]["recipe"]))
    for part in ("env", "arch", "train", "algo"):
        recorded = {**trained[part], "init": None} if part == "algo" else trained[part]
        recorded = {k: v for k, v in recorded.items() if k in ours[part]}  # old union keys
        mine = {k: ours[part][k] for k in recorded} | ({"init": None} if part == "algo" else {})
        assert mine == recorded, part
    assert trained["algo"]["init"] and trained["seed"] == seed


def test_the_row_specs_labels_say_what_the_recipes_do():
    """The labels spell out the ensembles' sizes and the searches' settings: they are the
    spec's (a change there must change the label), and every row's search, records, recipe and
    agents name things that exist."""
    from rl_mapping.run.planners import PLANNERS

    label = {name: row["label"] for name, row in beyond.ROWS.items()}
    plain, timed = beyond.SEARCHES[beyond.PLAIN_ROW], beyond.SEARCHES[beyond.TIMED_ROW]
    for name, size in beyond.ENSEMBLES.items():
        assert label[name].startswith(f"{size} DART students")
    assert label[beyond.ALONE].startswith(f"{beyond.ENSEMBLE} DART students")
    assert (
        f"timed horizon-{timed.horizon} search (weight {timed.search_weight:g} → "
        f"{timed.search_weight_final:g}" in label[beyond.TIMED_ROW]
    )
    assert (
        f"horizon-{plain.horizon} search on their logits (weight {plain.search_weight:g};"
        in (label[beyond.PLAIN_ROW])
    )
    assert list(beyond.SEARCHES) == [n for n, row in beyond.ROWS.items() if "search" in row]
    assert timed.search_weight_final > timed.search_weight  # greedier late, not early
    allowed = {"label", "signal", "agents", "recipe", "search", "greedy", "records", "selected_on"}
    for name, row in beyond.ROWS.items():
        assert set(row) <= allowed, name
        assert (RUNS / beyond.records_of(name)).is_dir(), name
        assert beyond.env_of(name) == recipe(row.get("recipe", beyond.SPEC["recipe"])).env
        if "agents" in row:
            assert (REPO / "models" / row["agents"] / "seed0").is_dir(), name
    assert set(beyond.STUDY.planners) <= set(PLANNERS)


def test_a_row_keeps_its_records_under_its_name_unless_the_spec_says():
    assert beyond.records_of("dart") == "dart"
    assert beyond.records_of("dagger_two_channels") == "two_channels"
    assert beyond.records_of("dagger_ppo") == "ppo"


def test_the_plain_search_keeps_the_name_of_its_records():
    """The plain row's records name its search by three settings (so they stay reused); the
    timed row's add the options it sets, and its evaluate.py overrides name them all."""
    plain, timed = beyond.SEARCHES[beyond.PLAIN_ROW], beyond.SEARCHES[beyond.TIMED_ROW]
    assert search_settings(plain) == {
        "search_weight": 2.0,
        "horizon": 4,
        "distance_cost": 0.3,
    }
    settings = search_settings(timed)
    assert settings["search_weight_final"] == 4.0 and settings["pull"] == "richest"
    assert settings["truncate"]
    assert search_overrides(timed) == (
        "policy.search_weight=1 policy.search_weight_final=4 policy.horizon=4 "
        "policy.distance_cost=0.3 policy.pull=richest policy.truncate=true"
    )


def test_a_lever_row_is_built_from_its_records_and_a_missing_one_is_named(tmp_path):
    """A row without shipped weights (dagger_ppo) comes from its committed records (each
    seed's eval.json with its held-out curve) and pools them; missing records, a missing
    shipped agent or ensemble are refused with the path and the command that makes it."""
    from types import SimpleNamespace

    args = SimpleNamespace(train=0, seeds=3)
    runs = beyond.agents_of("dagger_ppo", args, "cpu", tmp_path, [])
    assert [r["config"]["seed"] for r in runs] == [0, 1, 2]
    assert all(r["evals"] and r["train_seconds"] > 0 and len(r["returns"]) == 1000 for r in runs)
    row = beyond.learned_row("dagger_ppo", runs, "cpu")
    assert row["seeds"] == 3 and row["mean"] == pytest.approx(sum(r["mean"] for r in runs) / 3)
    assert row["evaluate"] is None and row["selected_on"] == 0 and row["time_to"]
    with pytest.raises(SystemExit, match="PROFILE=beyond"):
        beyond.recorded_runs(tmp_path)
    with pytest.raises(SystemExit, match="TRAIN=1 SHIP=1"):
        beyond.agents_of("dart", SimpleNamespace(train=0, seeds=99), "cpu", tmp_path, [])
    with pytest.raises(SystemExit, match="TRAIN=1 SHIP=1"):
        beyond.ensemble_run(tmp_path, 0, "cpu", shipped=True)


def test_an_ensemble_counts_its_students_training_and_reuses_an_evaluation_of_the_same_ones(
    tmp_path, monkeypatch
):
    """An ensemble's seed is the students its ensemble.json names: their seeds, their training
    (with that of the weights each started from: expert iteration counts its imitation) and
    its 1000-map evaluation, kept in its folder while it names the same students."""
    from rl_mapping.learners.loading import write_ensemble
    from rl_mapping.run.shipping import SHIPPED

    calls = []

    def fake_evaluate(policy, env, episodes, **kw):
        calls.append(episodes)
        return {"mean": 1.0, "returns": [1.0] * episodes}

    monkeypatch.setattr(beyond, "evaluate", fake_evaluate)
    tuned = [SHIPPED / "dart_search" / f"seed{s}" for s in (5, 6)]
    write_ensemble(tmp_path / "e1", tuned)
    run = beyond.ensemble_run(tmp_path / "e1", 1, "cpu", shipped=False)
    records = [json.loads((f / "eval.json").read_text()) for f in tuned]
    starts = [json.loads((SHIPPED / "dart" / f"seed{s}" / "eval.json").read_text()) for s in (5, 6)]
    assert run["config"] == {"seed": 1, "members": [5, 6]} and calls == [1000]
    own = sum(r["train_seconds"] for r in records)
    assert run["train_seconds"] == pytest.approx(own + sum(r["train_seconds"] for r in starts))
    assert run["episodes_trained"] == sum(r["episodes_trained"] for r in records)
    beyond.ensemble_run(tmp_path / "e1", 1, "cpu", shipped=False)
    assert calls == [1000]  # reused
    write_ensemble(tmp_path / "e1", tuned[::-1])
    beyond.ensemble_run(tmp_path / "e1", 1, "cpu", shipped=False)
    assert calls == [1000, 1000]  # other students (in another order): evaluated anew
    beyond.ensemble_run(tmp_path / "e1", 1, "cpu", shipped=True)
    assert calls == [1000] * 3  # a shipped one: always anew (what TRAIN=0 checks)


def test_beyond_curves_draw_from_the_committed_records(tmp_path):
    """learning_curves.png can be redrawn from what is committed: each student's held-out
    curve (results/beyond/runs/dart/) and the table's rows, the ensemble's level among them."""
    runs = beyond.recorded_runs(RUNS / "dart")
    rows = json.loads((RUNS.parent / "table.json").read_text())["rows"]
    first = [beyond.TIMED_ROW, beyond.PLAIN_ROW, beyond.ALONE]
    assert [r["approach"] for r in rows[:4]] == [*first, "dart_search_ensemble"]
    assert all(r["evals"] for r in runs)
    plot_beyond_curves(runs, rows, tmp_path / "curves.png")
    assert (tmp_path / "curves.png").stat().st_size > 10_000


def test_the_search_row_is_read_from_its_records_and_its_gain_is_paired_by_seed(
    tmp_path, monkeypatch
):
    """The first row pools its records per seed (evaluated once, then reused while they name
    the same students and search); what it buys is its seed means minus the ensemble's."""

    calls = []

    def fake_evaluate(policy, env, episodes, seed, **kw):
        calls.append(seed)
        return {"mean": 10.0 + seed, "returns": [10.0 + seed] * episodes, "seed": seed}

    monkeypatch.setattr(beyond, "COMMITTED", tmp_path)
    monkeypatch.setattr(beyond, "evaluate", fake_evaluate)
    monkeypatch.setattr(beyond, "load_agent", lambda *a, **k: (None, None, None))
    ensembles = [
        {
            "config": {"seed": e, "members": list(range(5 * e, 5 * e + 5))},
            "run_dir": f"models/dart_ensemble/seed{e}",
            "train_seconds": 100.0,
            "episodes_trained": 7500,
        }
        for e in range(3)
    ]
    row = beyond.learned_row(beyond.PLAIN_ROW, ensembles, "cpu")
    assert calls == [0, 0, 0, 1, 1, 1] and row["selected_on"] == beyond.VALIDATION_SEED
    assert row["mean"] == 10.0 and row["validation_mean"] == 11.0 and row["seeds"] == 3
    assert row["train_seconds"] == 300.0 and row["students_selected_on"] == 0
    search = beyond.SEARCHES[beyond.PLAIN_ROW]
    assert row["evaluate"].endswith(
        f"policy.search_weight={search.search_weight:g} policy.horizon={search.horizon} "
        f"policy.distance_cost={search.distance_cost:g}"
    )
    assert (
        beyond.learned_row(beyond.PLAIN_ROW, ensembles, "cpu") == row and len(calls) == 6
    )  # reused
    alone = {
        "approach": "dart_ensemble",
        "seed_means": [9.0, 8.0, 10.0],
        "validation_seed_means": [11.0, 11.0, 11.0],
    }
    gain = beyond.search_gain([row, alone])
    assert gain["test"]["seeds"] == [1.0, 2.0, 0.0] and gain["test"]["mean"] == 1.0
    assert gain["validation"] == {"seeds": [0.0, 0.0, 0.0], "mean": 0.0, "std": 0.0}


def test_the_expert_row_is_chosen_on_validation_and_names_its_shipped_weights(
    tmp_path, monkeypatch
):
    """The expert-iteration row: its own choices on the validation maps (its students' recipe,
    before the protocol, on the test maps), the validation mean from its records, and the
    evaluate.py overrides of its shipped ensemble."""

    monkeypatch.setattr(beyond, "COMMITTED", tmp_path)
    experts = []
    for e in range(3):
        record = tmp_path / "runs" / "dart_search_ensemble" / f"seed{e}" / "eval_validation.json"
        record.parent.mkdir(parents=True)
        record.write_text(json.dumps({"mean": 20.0 + e, "returns": [20.0 + e] * 4}))
        experts.append(
            {
                "config": {"seed": e, "members": list(range(5 * e, 5 * e + 5))},
                "run_dir": f"models/dart_search_ensemble/seed{e}",
                "mean": 10.0 + e,
                "returns": [10.0 + e] * 4,
                "train_seconds": 100.0,
                "episodes_trained": 1600,
                "shipped": True,
            }
        )
    row = beyond.learned_row("dart_search_ensemble", experts, "cpu")
    assert row["approach"] == "dart_search_ensemble" and row["signal"] == "imitation+search"
    assert row["selected_on"] == beyond.VALIDATION_SEED and row["students_selected_on"] == 0
    assert row["mean"] == 11.0 and row["validation_mean"] == 21.0 and row["seeds"] == 3
    assert row["train_seconds"] == 300.0
    assert "policy.path=models/dart_search_ensemble/seed0" in row["evaluate"]


def test_the_beyond_pages_are_their_table():
    """results/beyond/table.md and summary.md (README's paragraph) are beyond.py's rendering of
    table.json: no figure on them is typed by hand."""
    root = RUNS.parent
    table = json.loads((root / "table.json").read_text())
    assert beyond.table_markdown(table) == (root / "table.md").read_text()
    assert beyond.summary_markdown(table) == (root / "summary.md").read_text()
    assert table["rows"][0]["evaluate"] in beyond.summary_markdown(table)


def test_train_1_puts_the_recipes_students_together_as_the_specs_ensembles(tmp_path, monkeypatch):
    """TRAIN=1: the recipe's ENSEMBLE × SEEDS students (their runs from the cache), each of the
    spec's ensembles written from students eK … eK + K − 1 and read back as that row's seeds;
    the students' row is the first SEEDS of them."""
    from types import SimpleNamespace

    from rl_mapping.run.shipping import SHIPPED

    def fake_run(app, root, name):  # the shipped students stand in for the cache's runs
        return {"run_dir": str(SHIPPED / "dart" / f"seed{app.seed}"), "config": {"seed": app.seed}}

    monkeypatch.setattr(beyond, "app_run", fake_run)
    monkeypatch.setattr(beyond, "evaluate", lambda *a, **k: {"mean": 1.0, "returns": [1.0]})
    args = SimpleNamespace(train=1, seeds=2)
    students = beyond.trained_students(args, "cpu", tmp_path)
    assert [s["config"]["seed"] for s in students] == list(range(2 * beyond.ENSEMBLE))
    assert beyond.agents_of("dart", args, "cpu", tmp_path, students) == students[:2]
    for name, size in beyond.ENSEMBLES.items():
        runs = beyond.agents_of(name, args, "cpu", tmp_path, students)
        assert [r["config"]["members"] for r in runs] == [
            list(range(e * size, (e + 1) * size)) for e in range(2)
        ]
        assert not any(r["shipped"] for r in runs)
