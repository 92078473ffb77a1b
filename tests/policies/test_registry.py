"""registry.py: every policy's options have one default each, and an unknown name is refused."""

import pytest

from rl_mapping.eval_config import PolicyConfig
from rl_mapping.policies.horizon import Horizon
from rl_mapping.policies.registry import make_policy


def test_policy_defaults_have_one_value_each():
    """make_policy(name) without a config builds what PolicyConfig's defaults build."""
    from rl_mapping.policies.planners import Frontier

    cfg = PolicyConfig()
    assert (Frontier().utility, Frontier().distance_cost) == (cfg.utility, cfg.distance_cost)
    assert (Horizon().horizon, Horizon().distance_cost) == (cfg.horizon, cfg.distance_cost)
    with pytest.raises(ValueError, match="not registered"):
        make_policy("nope")
