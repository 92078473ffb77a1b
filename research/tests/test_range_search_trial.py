"""research/range_search_trial.py: a hybrid searches with the tuned search's options, and a
trial's gaps are its means' differences."""

import pytest

from research.range_search_trial import hybrid, trial
from rl_mapping.run.planners import planners_for
from rl_mapping.run.recipes import recipe


def test_a_hybrid_searches_as_the_tuned_search_does():
    search = planners_for("range", ("horizon",))["horizon"]
    got = hybrid(0, 8.0, recipe("ppo_range_v2").env, search)
    assert got.weight == 8.0 and got.planner.horizon == search.horizon
    assert (got.planner.pull, got.planner.distance_cost) == (search.pull, search.distance_cost)


def test_a_trial_keeps_each_hybrids_gap_to_the_search_and_the_sweep():
    got = trial(maps=2, weights=[4.0], seeds=(0,))
    point, planners = got["hybrids"][0], got["planners"]
    assert point["mean"] - planners["horizon"]["mean"] == pytest.approx(
        point["minus_search"]["mean"]
    )
    assert point["mean"] - planners["sweep_carry_on"]["mean"] == pytest.approx(
        point["minus_sweep"]["mean"]
    )
