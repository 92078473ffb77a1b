"""run/lineage.py: a carried-on run counts the training of the weights it started from."""

import json

import pytest

from rl_mapping.run.lineage import inherited_seconds, lineage, whole_curve


def test_a_carried_on_run_counts_the_training_of_the_weights_it_started_from(tmp_path):
    """A run from `algo.init` (a carried-on recipe) adds the seconds its start recorded; a
    run from nothing adds none; a start without its record is refused by path."""
    start = tmp_path / "seed0"
    start.mkdir()
    (start / "eval.json").write_text(json.dumps({"train_seconds": 3900.5}))
    carried = {"train_seconds": 10.0, "config": {"algo": {"init": str(start)}}}
    assert inherited_seconds(carried) == 3900.5
    assert inherited_seconds({"train_seconds": 10.0, "config": {"algo": {"init": None}}}) == 0
    assert inherited_seconds({"train_seconds": 10.0}) == 0
    gone = {"config": {"algo": {"init": str(tmp_path / "nothing")}}}
    with pytest.raises(SystemExit, match="nothing/eval.json is missing"):
        inherited_seconds(gone)


def test_the_shipped_carried_on_recipe_starts_from_a_recorded_run():
    """conf/experiment/ppo_reward_v2_long.yaml starts from the shipped round-two weights,
    whose record holds their training time."""
    from rl_mapping.run.recipes import recipe

    app = recipe("ppo_reward_v2_long", "seed=1")
    run = {"config": {"algo": {"init": app.algo.init}}}
    assert app.algo.init == "models/ppo_reward_v2/seed1" and inherited_seconds(run) > 3000


def test_a_carried_on_curve_counts_its_episodes_and_seconds_from_nothing(tmp_path):
    start = tmp_path / "seed0"
    start.mkdir()
    first = [{"episode": 100, "return": 1.0, "train_seconds": 50.0}]
    record = {"train_seconds": 60.0, "episodes_trained": 128, "evals": first}
    (start / "eval.json").write_text(json.dumps(record))
    run = {
        "config": {"algo": {"init": str(start)}},
        "evals": [{"episode": 64, "return": 2.0, "train_seconds": 5.0}],
    }
    carried = [{"episode": 192, "return": 2.0, "train_seconds": 65.0}]
    assert whole_curve(run) == carried
    assert whole_curve(run, with_start=True) == first + carried
    fresh = {"config": {"algo": {"init": None}}, "evals": run["evals"]}
    assert whole_curve(fresh) == whole_curve(fresh, with_start=True) == run["evals"]


def test_a_recipe_carried_on_twice_counts_both_starts(tmp_path):
    """models/a → models/b (started from a) → the run (started from b): the run's seconds and
    curve count a's and b's training, each once, in order."""
    a, b = tmp_path / "a", tmp_path / "b"
    for folder, init, seconds, evals in (
        (a, None, 100.0, [{"episode": 10, "return": 1.0, "train_seconds": 90.0}]),
        (b, str(a), 40.0, [{"episode": 5, "return": 2.0, "train_seconds": 30.0}]),
    ):
        folder.mkdir()
        record = {"config": {"algo": {"init": init}}, "train_seconds": seconds}
        (folder / "eval.json").write_text(
            json.dumps({**record, "episodes_trained": 10, "evals": evals})
        )
    run = {
        "config": {"algo": {"init": str(b)}},
        "train_seconds": 7.0,
        "evals": [{"episode": 4, "return": 3.0, "train_seconds": 6.0}],
    }
    assert [r["train_seconds"] for r in lineage(run)] == [40.0, 100.0]
    assert inherited_seconds(run) == 140.0
    assert whole_curve(run) == [{"episode": 24, "return": 3.0, "train_seconds": 146.0}]
    assert [(e["episode"], e["train_seconds"]) for e in whole_curve(run, with_start=True)] == [
        (10, 90.0),
        (15, 130.0),
        (24, 146.0),
    ]
