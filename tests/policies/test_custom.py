"""rl_mapping/policies/custom.py: your own policy from a file, and bad targets in one line."""

import pytest

from rl_mapping.config import ConfigError, EnvConfig
from rl_mapping.eval_config import PolicyConfig
from rl_mapping.policies.custom import load_policy
from rl_mapping.policies.evaluation import evaluate
from rl_mapping.policies.registry import make_policy
from tests.helpers import ROOT

EXAMPLE = f"{ROOT}/docs/examples/my_policy.py"


def test_the_documented_example_is_the_first_rule_frontier_map_for_map():
    mine = evaluate(load_policy(f"{EXAMPLE}:Nearest"), EnvConfig(), 6, seed=1, progress=False)
    classic = evaluate(make_policy("frontier_classic"), EnvConfig(), 6, seed=1, progress=False)
    assert mine["returns"] == classic["returns"]


@pytest.mark.parametrize(
    "target, message",
    [
        ("nowhere.py:X", "no such file"),
        (f"{EXAMPLE}:Missing", "has no 'Missing'"),
        ("no_such_module_here:X", "importing it failed"),
        ("justaname", "expected <file.py or module>:<name>"),
        ("math:pi", "is not callable"),
    ],
)
def test_a_bad_target_is_one_line_naming_it(target, message):
    with pytest.raises(ConfigError, match=message):
        load_policy(target)


def test_your_policy_reads_only_its_target():
    with pytest.raises(ConfigError, match="policy.target"):
        PolicyConfig(name="python")
    with pytest.raises(ConfigError, match="policy.mistakes"):
        PolicyConfig(name="python", target="x.py:Y", mistakes=0.1)
