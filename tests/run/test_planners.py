"""rl_mapping/run/planners.py: the planners a table runs, tuned ones at their chosen point."""

import json

import pytest

from rl_mapping.config import ConfigError
from rl_mapping.eval_config import PolicyConfig
from rl_mapping.run import planners


def test_a_missing_record_or_setting_is_one_line(tmp_path):
    with pytest.raises(ConfigError, match="no such file"):
        planners.tuned("maze", "frontier", tmp_path)
    (tmp_path / "maze.json").write_text(json.dumps({"planners": {}}))
    with pytest.raises(ConfigError, match="has no tuned 'frontier'.*make tune"):
        planners.tuned("maze", "frontier", tmp_path)
    with pytest.raises(ConfigError, match="choose one of"):
        planners.setting_env("moon")


def test_a_setting_runs_its_tuned_keys_at_their_point_and_the_others_at_their_defaults(tmp_path):
    record = {
        "planners": {
            "frontier": {
                "base": {"name": "frontier"},
                "chosen": {"options": {"distance_cost": 0.5}},
            }
        }
    }
    (tmp_path / "maze.json").write_text(json.dumps(record))
    ran = planners.planners_for("maze", ("frontier", "myopic"), tmp_path)
    assert ran == {
        "frontier": PolicyConfig(name="frontier", distance_cost=0.5),
        "myopic": planners.PLANNERS["myopic"],
    }


def test_a_planner_a_setting_leaves_out_is_a_row_that_says_why():
    """conf/table/tuning.yaml's `not_run`: range leaves out the H=4 search (its cost), and the
    table's row says so without running it; the other settings leave nothing out."""
    from types import SimpleNamespace

    from rl_mapping.config import EnvConfig
    from rl_mapping.experiments.study import planner_row

    assert "750 sequences" in planners.not_run("range")["horizon4"]
    assert planners.not_run("paper") == {} and planners.not_run("moon") == {}
    study = SimpleNamespace(setting="range")
    policy = planners.PLANNERS["horizon4"]
    row = planner_row(study, "horizon4", policy, EnvConfig(), "cpu", "/nonexistent", 1)
    assert row["left_out"] and "750 sequences" in row["cannot_run"] and "mean" not in row
