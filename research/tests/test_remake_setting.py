"""research/remake_setting.py: with every seed's committed records it re-makes the committed
maze rows of the settings table, key for key (their evaluations read, nothing trained)."""

import json

import pytest

from research.remake_setting import RESULTS, remake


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
