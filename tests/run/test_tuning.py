"""rl_mapping/run/tuning.py: grids, the choice on validation maps, and the tables
reading what was chosen."""

import json

from rl_mapping.run import planners, tuning


def test_grid_points_in_spec_order():
    assert tuning.grid_points({"a": [1, 2], "b": [3]}) == [{"a": 1, "b": 3}, {"a": 2, "b": 3}]
    assert len(tuning.grid_points({"x": [1, 2, 3], "y": [0, 1]})) == 6


def test_a_list_of_grids_joins_their_points_in_order():
    grids = [{"a": [1, 2]}, {"a": [3], "b": [4, 5]}]
    assert tuning.grid_points(grids) == [{"a": 1}, {"a": 2}, {"a": 3, "b": 4}, {"a": 3, "b": 5}]


def test_the_best_validation_mean_is_chosen_ties_to_the_first():
    points = [{"options": {"c": 1}, "mean": 3.0}, {"options": {"c": 2}, "mean": 5.0},
              {"options": {"c": 3}, "mean": 5.0}]  # fmt: skip
    assert tuning.best_point(points)["options"] == {"c": 2}


def test_every_setting_of_the_spec_has_its_committed_record_and_tables_run_the_choice():
    for setting, the in tuning.spec()["settings"].items():
        record = json.loads((tuning.RECORDS / f"{setting}.json").read_text())
        assert record["validation_seed"] == tuning.spec()["validation_seed"] != 0  # never test
        for key, planner in the["planners"].items():
            points = record["planners"][key]["points"]
            assert [p["options"] for p in points] == tuning.grid_points(planner["grid"])
            chosen = planners.tuned(setting, key)
            best = max(points, key=lambda p: p["mean"])
            assert all(getattr(chosen, k) == v for k, v in best["options"].items())
