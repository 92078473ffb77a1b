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


def test_one_planner_tuned_alone_keeps_the_others_as_made(tmp_path, monkeypatch):
    """--planner KEY runs that grid alone; the rest of the setting's record is kept, each
    entry marked with the git and date it was made; a bad key or a record of other maps is
    refused by name."""
    import pytest

    from rl_mapping.config import ConfigError

    setting = "drones2"
    committed = json.loads((tuning.RECORDS / f"{setting}.json").read_text())
    records = tmp_path / "records"
    records.mkdir()
    (records / f"{setting}.json").write_text(json.dumps({**committed, "maps": 2}))
    record = tuning.tune_setting(setting, "cpu", tmp_path, 2, ("sweep",), records)
    assert list(record["planners"]) == list(tuning.spec()["settings"][setting]["planners"])
    made = {"git": committed["git"], "date": committed["date"]}
    for key, entry in record["planners"].items():
        if key == "sweep":  # run anew on 2 maps
            assert "made" not in entry and len(entry["points"]) == 3
        else:
            assert entry == {"made": made, **committed["planners"][key]}
    with pytest.raises(ConfigError, match=r"--planner \['nobody'\]: drones2's planners are"):
        tuning.tune_setting(setting, "cpu", tmp_path, 2, ("nobody",), records)
    with pytest.raises(ConfigError, match="it needs 2 maps"):
        tuning.tune_setting(setting, "cpu", tmp_path, 3, ("sweep",), records)
    other_grid = json.loads(json.dumps(committed))
    other_grid["planners"]["frontier"]["points"].pop()
    (records / f"{setting}.json").write_text(json.dumps({**other_grid, "maps": 2}))
    with pytest.raises(ConfigError, match="has no grid of 'frontier' to keep"):
        tuning.tune_setting(setting, "cpu", tmp_path, 2, ("sweep",), records)
    (records / f"{setting}.json").write_text(json.dumps(record))
    assert "; made at git" in tuning.markdown(records)
