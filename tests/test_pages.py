"""pages.py: the one renderer (columns, markdown tables) and every table's tail."""

import json
from pathlib import Path

import pytest

from rl_mapping.pages import Column, fmt, markdown_table, publish, remade_note, table_meta

RESULTS = Path(__file__).resolve().parent.parent / "results"


def test_a_markdown_table_worked_by_hand():
    columns = [
        Column("Approach", lambda r, ctx: r["name"], "---"),
        Column("mean", lambda r, ctx: f"{r['mean'] - ctx['shift']:.1f}"),
    ]
    rows = [{"name": "a", "mean": 2.25}, {"name": "b", "mean": 1.0, "own": "| b | – |"}]
    lines = markdown_table(columns, rows, {"shift": 1.0}, line=lambda r: r.get("own"))
    assert lines == ["| Approach | mean |", "|---|---:|", "| a | 1.2 |", "| b | – |"]
    assert fmt(None) == fmt(float("nan")) == "–" and fmt(1 / 3, 3) == "0.333"


def test_publish_writes_the_rows_and_the_page_and_meta_says_where_and_when(tmp_path, capsys):
    import time

    meta = table_meta("cpu", time.perf_counter() - 5.0, profile="x", maps=3)
    assert list(meta)[:2] == ["profile", "maps"] and {"git", "device", "date"} <= set(meta)
    assert 5.0 <= meta["wall_seconds"] < 60.0  # counted from the start it was given
    publish(tmp_path, {"meta": meta, "rows": []}, "page\n", "t")
    assert json.loads((tmp_path / "t.json").read_text())["meta"]["profile"] == "x"
    assert (tmp_path / "t.md").read_text() == "page\n" and capsys.readouterr().out == "page\n\n"


# Every committed page that the current code renders from its JSON (results/quick/ and
# multiagent_range come from earlier code, whose row names meant other planners: not re-made).
PAGES = {
    "table.md": ("rl_mapping.experiments.tables", "table.json"),
    "maze_table.md": ("rl_mapping.experiments.tables", "maze_table.json"),
    "rl/table.md": ("rl_mapping.experiments.learned", "rl/table.json"),
    "settings/table.md": ("rl_mapping.experiments.learned", "settings/table.json"),
    "multiagent.md": ("rl_mapping.experiments.multiagent", "multiagent.json"),
    "ablations.md": ("rl_mapping.experiments.ablations", "ablations.json"),
}


@pytest.mark.parametrize("page", sorted(PAGES))
def test_every_committed_page_is_its_table_rendered(page):
    """No figure on a committed page is typed by hand, and the renderer has not drifted from
    the pages it made (results/beyond's: tests/run/test_shipping.py)."""
    import importlib

    module, record = PAGES[page]
    table = json.loads((RESULTS / record).read_text())
    assert importlib.import_module(module).table_markdown(table) == (RESULTS / page).read_text()


def test_a_remade_note_names_each_re_make_in_turn():
    one = {"rows": "the maze rows", "why": "timed alone", "git": "0123456789abcdef", "date": "d"}
    two = {**one, "rows": "the sweep_carry_on planner row", "why": "re-tuned"}
    assert remade_note({}) == ""
    assert (
        remade_note({"remade": one})
        == " Re-made since: the maze rows (timed alone; git 0123456789ab, d)."
    )
    assert remade_note({"remade": [one, two]}).endswith(
        "d); the sweep_carry_on planner row (re-tuned; git 0123456789ab, d)."
    )
