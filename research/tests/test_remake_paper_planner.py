"""research/remake_paper_planner.py: a row replaced in its place, a missing one refused, and
the re-make named beside any earlier one."""

import pytest

from research.remake_paper_planner import noted, replaced


def test_a_row_is_replaced_in_its_place_and_a_missing_one_refused():
    rows = [{"approach": "a", "mean": 1}, {"approach": "b", "mean": 2}]
    assert replaced(rows, "a", {"approach": "a", "mean": 3})[0]["mean"] == 3
    assert [r["approach"] for r in replaced(rows, "b", {"approach": "b"})] == ["a", "b"]
    with pytest.raises(SystemExit, match="'c'"):
        replaced(rows, "c", {"approach": "c"})


def test_a_re_make_is_named_beside_the_earlier_ones():
    first = {"rows": "r", "why": "w", "git": "g", "date": "d"}
    meta = noted({"remade": first}, "sweep_carry_on", "re-tuned")
    assert (
        meta["remade"][0] == first and meta["remade"][1]["rows"] == "the sweep_carry_on planner row"
    )
    assert noted({}, "x", "y")["remade"][0]["why"] == "y"
