"""research/range_sweep_steps.py: every step is a turn, a move or a failed move, and the
shares and entropies it reports are within their bounds."""

import math

import pytest

from research.range_sweep_steps import spent


def test_the_steps_add_up_and_the_figures_are_in_range():
    got = spent(4)
    steps = got["steps_turning"] + got["steps_moving"] + got["steps_failed"]
    assert steps == pytest.approx(300)
    assert 0 <= got["failed_into_unread_cells"] <= got["steps_failed"]
    assert 0 <= got["lane_cells_passed"] <= 1 and 0 <= got["still_on_lanes_at_end"] <= 1
    assert got["left_in_free_cells"] + got["left_in_buildings"] == pytest.approx(got["left_at_end"])
    assert got["left_in_untouched_cells"] == pytest.approx(got["cells_untouched"] * math.log(2))
    gains = [got[f"gained_by_step_{t}"] for t in (100, 150, 200, 300)]
    assert gains == sorted(gains) and gains[-1] <= 625 * math.log(2)
    shares = [got[f"on_first_pass_at_step_{t}"] for t in (100, 150, 200, 300)]
    assert shares == sorted(shares, reverse=True) and 0 <= shares[-1] <= shares[0] <= 1
