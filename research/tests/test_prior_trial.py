"""research/prior_trial.py: the paired gap by hand, its recipes exist and name their setting,
and every committed pilot record holds each way of acting and its kept run records."""

import json

import pytest

from research import prior_trial
from rl_mapping.run.recipes import recipe
from rl_mapping.runinfo import REPO


def test_the_paired_gap_by_hand():
    # maps: +1, −1, +3 → mean 1, sample std 2, sem 2/√3; two maps better
    gap = prior_trial.paired([11.0, 9.0, 13.0], [10.0, 10.0, 10.0])
    assert gap["mean"] == pytest.approx(1.0)
    assert gap["sem"] == pytest.approx(2.0 / 3**0.5)
    assert gap["better_maps"] == 2


@pytest.mark.parametrize("name", sorted(prior_trial.SETTING_OF))
def test_each_recipe_has_a_prior_and_its_records_hold_every_way_of_acting(name):
    assert recipe(name, "seed=0").algo.prior is not None
    file = REPO / "results" / "settings" / prior_trial.SETTING_OF[name] / "prior_trial.json"
    pilots = json.loads(file.read_text())["pilots"] if file.is_file() else []
    for pilot in (p for p in pilots if p["recipe"] == name):
        assert set(pilot["acting"]) == set(prior_trial.ACTING)
        assert (REPO / pilot["records"] / "train_returns.json").is_file()
