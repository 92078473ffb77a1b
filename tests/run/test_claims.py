"""rl_mapping/run/claims.py: the comparisons are the tables' own numbers."""

import json

import pytest

from rl_mapping.run import claims


def row(name, mean, lo, hi, signal="hand-made"):
    return {"approach": name, "mean": mean, "ci95": [lo, hi], "signal": signal}


def test_verdicts_by_confidence_interval():
    a, b = row("a", 10, 9, 11), row("b", 12, 11.5, 12.5)
    assert claims.verdict(b, a) == "beats" and claims.verdict(a, b) == "falls below"
    assert claims.verdict(a, row("c", 10.5, 10, 11)) == "ties"


def test_the_best_planner_never_reads_the_true_map():
    rows = [row("oracle_sweep", 99, 98, 100), row("sweep", 50, 49, 51), row("x", 1, 0, 2, "reward")]
    assert claims.best_planner(rows)["approach"] == "sweep"


def test_the_committed_pages_are_the_tables_rendering():
    assert (claims.RESULTS / "claims.md").read_text() == claims.markdown()
    assert (claims.RESULTS / "claims_short.md").read_text() == claims.short()


@pytest.mark.slow
def test_fresh_maps_rerun_the_selected_row_and_the_best_planners_on_a_new_map_set(tmp_path):
    """The rl table's selected row (its shipped seeds, acting as the row acts) and its best
    planner re-run on maps of a seed nothing was chosen on, each on the same maps, with the
    verdict; the record lands where it is told."""
    from rl_mapping.run.claims import fresh_maps

    record = fresh_maps("rl", seed=424242, maps=3, planners=1, out_dir=tmp_path)
    (paper,) = record["settings"].values()
    learned, planner = paper["rows"]
    assert learned["signal"] == "reward" and learned["seeds"] == 3 and learned["maps"] == 3
    assert planner["signal"] == "hand-made" and planner["maps"] == 3
    assert planner["approach"] in paper["verdict"] and "3 maps of seed 424242" in paper["verdict"]
    assert json.loads((tmp_path / "fresh_maps_424242.json").read_text())["eval_seed"] == 424242


def test_fresh_maps_of_some_settings_refuse_what_they_cannot_keep(tmp_path):
    """--settings names settings of the table, and keeps the rest of a record of as many maps."""
    from rl_mapping.run.claims import fresh_maps

    with pytest.raises(SystemExit, match=r"\['moon'\]: not in the settings table"):
        fresh_maps("settings", 7, maps=3, out_dir=tmp_path, only=("moon",))
    (tmp_path / "fresh_maps_7.json").write_text(json.dumps({"maps": 300, "settings": {}}))
    with pytest.raises(SystemExit, match="it needs --maps 300"):
        fresh_maps("settings", 7, maps=3, out_dir=tmp_path, only=("maze",))
    with pytest.raises(SystemExit, match=r"it has no \['range', 'drones2', 'drones4'\]"):
        fresh_maps("settings", 7, maps=300, out_dir=tmp_path, only=("maze",))


@pytest.mark.slow
def test_fresh_maps_of_one_setting_keep_the_others_as_made(tmp_path):
    """Only the named setting re-runs; the others are the record's, with its git and date."""
    from rl_mapping.run.claims import fresh_maps

    kept = {"rows": [], "verdict": "as it was"}
    earlier = {
        "maps": 2,
        "git": "abc",
        "date": "then",
        "settings": {"range": kept, "drones2": kept, "drones4": kept},
    }
    (tmp_path / "fresh_maps_7.json").write_text(json.dumps(earlier))
    record = fresh_maps("settings", 7, maps=2, planners=1, out_dir=tmp_path, only=("maze",))
    assert list(record["settings"]) == ["maze", "range", "drones2", "drones4"]
    assert record["settings"]["range"] == {"made": {"git": "abc", "date": "then"}, **kept}
    assert "2 maps of seed 7" in record["settings"]["maze"]["verdict"]
    assert "made" not in record["settings"]["maze"]


def test_a_multiagent_cell_read_from_another_table_is_never_its_best_planner(tmp_path):
    """The round-two cells come from the rl and settings tables (they carry `table`): their
    claims are those tables' own; here they are neither learned nor a planner."""
    import json

    from rl_mapping.run.claims import multiagent_claims

    def cell(mean, **extra):
        return {"mean": mean, "std": 1.0, "ci95": [mean - 1, mean + 1], **extra}

    record = {
        "meta": {"agents": [2]},
        "rows": {
            "ppo_round_two": [cell(500.0, table="results/settings/table.json")],
            "mlp": [cell(300.0)],
            "sweep_carry_on": [cell(400.0)],
        },
    }
    (tmp_path / "multiagent.json").write_text(json.dumps(record))
    (line,) = multiagent_claims(tmp_path)
    assert "falls below" in line and "400.00" in line and "500.00" not in line
