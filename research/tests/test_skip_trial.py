"""research/skip_trial.py: the pairing worked by hand, and each setting's sweep at the options
its table runs it at."""

import pytest

from research.skip_trial import SWEEPS, paired, table_policy


def test_the_pairing_by_hand():
    # maps: +1, −1, +3 → mean 1, sd 2, sem 2 / √3; two better, one worse
    got = paired([2.0, 0.0, 4.0], [1.0, 1.0, 1.0])
    assert got["mean"] == pytest.approx(1.0) and got["sem"] == pytest.approx(2 / 3**0.5)
    assert (got["better"], got["worse"]) == (2, 1)


def test_each_sweep_is_the_one_its_table_runs():
    assert table_policy("drones2", SWEEPS["drones2"]).lane_spacing == 2  # tuned
    paper = table_policy("paper", SWEEPS["paper"])  # its lanes the defaults, its skip tuned
    assert paper.carry_on and paper.lane_spacing is None and paper.skip_nats == 2.0


def test_a_trial_point_keeps_its_mean_and_its_gap_to_skip_0():
    from research.skip_trial import trial

    got = trial("paper", [1.0], maps=2)
    point = got["points"][0]
    assert point["mean"] - got["skip_0"] == pytest.approx(point["minus_skip_0"]["mean"])
