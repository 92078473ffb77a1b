"""research/handover_trial.py: every policy's gap to the sweep is its mean's difference, the
better of sweep and search is never below either, and the late handover waits for every lane."""

import pytest

from research.handover_trial import AfterLanes, trial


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
