"""research/range_search_trial.py: a hybrid searches with the tuned search's options in its
agent's own env, and a trial's gaps are its means' differences."""

import pytest

from research.range_search_trial import SHIPPED, agent_env, hybrid, trial
from rl_mapping.run.planners import planners_for


def test_a_hybrid_searches_as_the_tuned_search_does_in_its_agents_env():
    search = planners_for("range", ("horizon",))["horizon"]
    got = hybrid(SHIPPED[0], 8.0, search, final=16.0)
    assert (got.weight, got.weight_final, got.planner.horizon) == (8.0, 16.0, search.horizon)
    assert (got.planner.pull, got.planner.distance_cost) == (search.pull, search.distance_cost)
    env = agent_env(SHIPPED[0])
    assert env.sensor == "range" and env.observation == "multiscale"


def test_a_trial_keeps_each_hybrids_gap_to_the_search_and_the_sweep():
    got = trial(maps=2, weights=[4.0], agents=SHIPPED[:1])
    point, planners = got["hybrids"][0], got["planners"]
    assert got["agents"] == [SHIPPED[0]] and point["agent"] == SHIPPED[0]
    assert point["mean"] - planners["horizon"]["mean"] == pytest.approx(
        point["minus_search"]["mean"]
    )
    assert point["mean"] - planners["sweep_carry_on"]["mean"] == pytest.approx(
        point["minus_sweep"]["mean"]
    )
    assert point["mean"] - planners["handover"]["mean"] == pytest.approx(
        point["minus_handover"]["mean"]
    )
