"""research/handover_trial.py: every policy's gap to the sweep is its mean's difference, the
better of sweep and search is never below either, and the late handover waits for every lane."""

import pytest

from research.handover_trial import AfterLanes, h3_handover, trial
from rl_mapping.run.planners import RECORDS
from rl_mapping.runinfo import read_json


def test_a_trials_gaps_are_its_means_differences():
    got = trial(maps=2)
    means, gaps = got["means"], got["minus_sweep"]
    assert set(means) == {
        "sweep_carry_on",
        "horizon",
        "handover",
        "handover_after_lanes",
        "better_of_sweep_and_search",
    }
    for key, mean in means.items():
        assert mean - means["sweep_carry_on"] == pytest.approx(gaps[key]["mean"])
    assert means["better_of_sweep_and_search"] >= max(means["sweep_carry_on"], means["horizon"])
    assert got["options"]["handover"]["name"] == "handover"


def test_the_late_handover_reads_the_sweeps_lanes_phase():
    assert AfterLanes.phase == "in_lanes"


def test_the_trials_handover_is_the_best_point_of_its_h3_grid():
    """Round ten's H = 4 points (tuned after the trial) are not the trial's handover."""
    handover = h3_handover()
    points = read_json(RECORDS / "range.json")["planners"]["handover"]["points"]
    h3 = [p for p in points if "horizon" not in p["options"]]
    assert handover.horizon == 3 and not handover.truncate
    best = max(h3, key=lambda p: p["mean"])["options"]
    assert (handover.lane_spacing, handover.distance_cost) == (
        best["lane_spacing"],
        best["distance_cost"],
    )
