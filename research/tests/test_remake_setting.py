"""research/remake_setting.py: with every seed's committed records it re-makes the committed
maze rows of the settings table, key for key (their evaluations read, nothing trained); its
test maps evaluated in parallel (--jobs) are those evaluated one at a time."""

import json
from pathlib import Path

import pytest

from research.remake_setting import (
    RESULTS,
    committed_run,
    evaluate_tests,
    placed,
    remade_planners,
    remake,
)
from rl_mapping.experiments import learned
from rl_mapping.experiments.study import test_result as on_test_maps
from rl_mapping.run.recipes import recipe


@pytest.mark.slow
def test_the_committed_maze_rows_are_re_made_from_their_own_records(tmp_path):
    record = remake("maze", "a check", ["committed"] * 3, tmp_path)
    committed = json.loads((RESULTS / "table.json").read_text())

    def without_dirs(rows):
        return [{k: v for k, v in r.items() if k != "run_dirs"} for r in rows]

    assert without_dirs(record["rows"]) == without_dirs(committed["rows"])
    assert record["meta"]["settings"] == committed["meta"]["settings"]
    assert (tmp_path / "levers_maze.md").read_text() == (RESULTS / "levers_maze.md").read_text()
    assert not (tmp_path / "remade_runs").exists()


@pytest.mark.slow
def test_the_test_maps_evaluated_two_at_a_time_are_those_one_at_a_time(tmp_path):
    head = learned.studies("settings")["maze"][0]
    runs = [committed_run(head, s, tmp_path / "runs") for s in range(3)]
    app = recipe(head.recipe, "device=cpu")
    evaluate_tests(head, runs, app, jobs=2, maps=3)  # each seed: π, greedy and T = 0.3
    files = sorted((tmp_path / "runs").rglob("eval_test*.json"))
    assert len(files) == 9
    for file in files:
        run = next(r for r in runs if Path(r["run_dir"]) == file.parent)
        suffix = file.stem.removeprefix("eval_test")
        named = {"": 1.0, "_greedy": 0.0}
        temperature = named[suffix] if suffix in named else float(suffix.removeprefix("_t"))
        parallel = json.loads(file.read_text())
        file.unlink()  # uncached: evaluated here, in this process
        serial = on_test_maps(head, run, app.env, "cpu", temperature, 3)
        assert parallel["returns"] == pytest.approx(serial["returns"], abs=1e-4), file.name


def test_the_planners_re_made_are_the_tables_rows_in_its_order(tmp_path):
    # on 2 maps: the same planners, labels (each its tuned point) and refusals as the table's
    head, *_ = learned.studies("settings")["range"]
    rows = remade_planners(head, recipe(head.recipe), maps=2, root=tmp_path)
    committed = json.loads((RESULTS / "table.json").read_text())["rows"]
    table = [r for r in committed if r["setting"] == "range" and r["signal"] == "hand-made"]
    assert [r["approach"] for r in rows] == [r["approach"] for r in table]
    assert [("cannot_run" in r) for r in rows] == [("cannot_run" in r) for r in table]
    assert all(r["maps"] == 2 and r["validation_maps"] == 2 for r in rows if "mean" in r)


def kept_row(kept, key):
    return next(r for r in kept if r["approach"] == key)


def test_one_planner_re_made_alone_keeps_the_others_rows(tmp_path):
    head, *_ = learned.studies("settings")["range"]
    committed = json.loads((RESULTS / "table.json").read_text())["rows"]
    table = [r for r in committed if r["setting"] == "range" and r["signal"] == "hand-made"]
    kept = tuple(r for r in table if r["approach"] != "random")
    app = recipe(head.recipe)
    rows = remade_planners(head, app, maps=2, root=tmp_path, only=("random",), kept=kept)
    assert [r["approach"] for r in rows] == list(head.planners)  # the table's order
    for row in rows:
        if row["approach"] == "random":
            assert row["maps"] == 2 and "mean" in row  # made anew on 2 maps
        else:
            assert row is next(r for r in kept if r["approach"] == row["approach"])
    two_at_a_time = remade_planners(
        head, app, maps=2, root=tmp_path / "pool", only=("random", "myopic"), kept=kept, jobs=2
    )
    assert [r["approach"] for r in two_at_a_time] == list(head.planners)
    pooled = {r["approach"]: r for r in two_at_a_time}
    assert pooled["random"]["mean"] == next(r for r in rows if r["approach"] == "random")["mean"]
    assert pooled["myopic"]["maps"] == 2 and pooled["frontier"] is kept_row(kept, "frontier")
    with pytest.raises(SystemExit, match="nobody"):
        remade_planners(head, app, maps=2, root=tmp_path, only=("nobody",), kept=kept)


def test_a_settings_rows_take_its_place_or_their_place_in_the_spec_order():
    def rows(*settings):
        return [{"setting": s, "i": i} for i, s in enumerate(settings)]

    order = ["maze", "range", "drones2", "drones4"]
    table = rows("maze", "maze", "range", "drones2")
    made = [{"setting": "range", "i": "new"}]
    got = placed(table, "range", made, order)  # its own place
    assert [(r["setting"], r["i"]) for r in got] == [
        ("maze", 0),
        ("maze", 1),
        ("range", "new"),
        ("drones2", 3),
    ]
    new = [{"setting": "drones4", "i": "a"}, {"setting": "drones4", "i": "b"}]
    assert placed(table, "drones4", new, order) == table + new  # last in the spec: the end
    early = [{"setting": "range", "i": "r"}]
    # a new setting before others of the spec: before the first row of a later one
    got = placed(rows("maze", "drones2"), "range", early, order)
    assert [r["setting"] for r in got] == ["maze", "range", "drones2"]
