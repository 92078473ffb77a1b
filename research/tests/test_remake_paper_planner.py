"""research/remake_paper_planner.py: a row replaced in its place, a new planner added in its
place, an unknown one refused, and the re-make named beside any earlier one."""

import shutil

import pytest

from research.remake_paper_planner import noted, replaced


def test_a_row_is_replaced_in_its_place_a_new_planner_added_and_a_stranger_refused():
    rows = [{"approach": "a", "mean": 1}, {"approach": "b", "mean": 2}]
    assert replaced(rows, "a", {"approach": "a", "mean": 3})[0]["mean"] == 3
    assert [r["approach"] for r in replaced(rows, "b", {"approach": "b"})] == ["a", "b"]
    with pytest.raises(SystemExit, match="'c'"):
        replaced(rows, "c", {"approach": "c"})
    # a planner new to the table: before the first row of a planner after it in PLANNERS
    table = [{"approach": k} for k in ("cnn", "sweep", "horizon", "frontier", "random")]
    got = replaced(table, "handover", {"approach": "handover"})
    order = ["cnn", "sweep", "horizon", "handover", "frontier", "random"]
    assert [r["approach"] for r in got] == order


def test_a_re_make_is_named_beside_the_earlier_ones():
    first = {"rows": "r", "why": "w", "git": "g", "date": "d"}
    meta = noted({"remade": first}, "sweep_carry_on", "re-tuned")
    assert (
        meta["remade"][0] == first and meta["remade"][1]["rows"] == "the sweep_carry_on planner row"
    )
    assert noted({}, "x", "y")["remade"][0]["why"] == "y"


def test_the_beyond_curves_are_redrawn_from_the_committed_records(tmp_path):
    from research.remake_paper_planner import RESULTS, beyond_curves
    from rl_mapping.experiments import beyond

    folder = beyond.records_of(beyond.SPEC["recipe"])
    shutil.copyfile(RESULTS / "beyond" / "table.json", tmp_path / "table.json")
    shutil.copytree(RESULTS / "beyond" / "runs" / folder, tmp_path / "runs" / folder)
    path = beyond_curves(tmp_path)
    assert path == tmp_path / "learning_curves.png" and path.read_bytes()[:4] == b"\x89PNG"
