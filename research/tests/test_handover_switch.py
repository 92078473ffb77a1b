"""research/handover_switch.py: the handover's own rule scores what the plain handover does, a
switch by step 0 searches from the first step, and each gap is its means' difference."""

import pytest

from research.handover_switch import NEVER, SWITCHES, Switched, trial
from research.handover_trial import h3_handover
from rl_mapping.env.mapping_env import MappingEnv
from rl_mapping.eval_config import HANDOVER_OPTIONS
from rl_mapping.policies.evaluation import evaluate
from rl_mapping.policies.handover import Handover
from rl_mapping.policies.registry import options
from rl_mapping.run.planners import setting_env


def test_the_own_rule_is_the_handover_and_the_gaps_are_differences():
    got = trial(maps=2, deeper=False)
    means, gaps = got["means"], got["minus_own_rule"]
    assert set(means) == {name for name, _, _ in SWITCHES} | {"best_switch_per_map"}
    for key, mean in means.items():
        assert mean - means["at_first_pass_end"] == pytest.approx(gaps[key]["mean"])
    best = means.pop("best_switch_per_map")
    assert best >= max(means.values())
    kwargs = options(h3_handover(), *HANDOVER_OPTIONS)
    plain = evaluate(Handover(**kwargs), setting_env("range"), 2, 1)
    assert plain["mean"] == pytest.approx(means["at_first_pass_end"])


def test_a_switch_by_step_0_searches_from_the_first_step():
    batch = MappingEnv(setting_env("range"), num_envs=3)
    batch.reset(seed=1)
    early = Switched(0, 0)
    early.reset(batch)
    early(batch)
    assert bool(early.searching.all())
    late = Switched(0, NEVER)
    late.reset(batch)
    late(batch)
    assert not bool(late.searching.any())
