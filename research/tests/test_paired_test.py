"""research/paired_test.py: maps better and worse by hand, each selected row's committed
test records found, and the committed record's figures its own (paired means the row's)."""

import json

import numpy as np
import pytest

from research import paired_test
from rl_mapping.experiments import learned
from rl_mapping.runinfo import read_json


def test_maps_better_and_worse_by_hand():
    # maps: +2, 0, −1 → mean 1/3; one map better, one worse, one the same
    gap = paired_test.both_ways([3.0, 1.0, 2.0], [1.0, 1.0, 3.0])
    assert gap["mean"] == pytest.approx(1 / 3)
    assert (gap["better_maps"], gap["worse_maps"]) == (1, 1)


def test_each_setting_s_selected_row_names_its_committed_test_records():
    table = read_json(paired_test.RESULTS / "table.json")
    for setting, (head, *_) in learned.studies("settings").items():
        rows = [r for r in table["rows"] if r["setting"] == setting]
        chosen = next(
            r for r in rows if r.get("selected") and r["approach"].startswith(head.recipe)
        )
        files = paired_test.records_of(head, chosen)
        assert len(files) == chosen["seeds"]
        means = [json.loads(f.read_text())["mean"] for f in files]
        assert means == pytest.approx(chosen["seed_means"], abs=1e-9)  # the row's own maps


def test_the_committed_record_pairs_the_rows_it_names():
    file = paired_test.RESULTS / "paired_test.json"
    if not file.is_file():
        pytest.skip("no paired record yet")
    table = read_json(paired_test.RESULTS / "table.json")
    for setting, got in read_json(file)["settings"].items():
        row = next(
            r for r in table["rows"] if r["setting"] == setting and r["approach"] == got["row"]
        )
        planner = next(
            r for r in table["rows"] if r["setting"] == setting and r["approach"] == got["planner"]
        )
        # the mean of the per-map gaps is the gap of the means (same maps, same count)
        gap = np.mean([s["mean"] for s in got["seeds"].values()])
        assert gap == pytest.approx(row["mean"] - planner["mean"], abs=1e-6)
        assert got["pooled"]["mean"] == pytest.approx(gap, abs=1e-6)
