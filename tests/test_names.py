"""names.py: each registry's keys are the names config.py checks against, and a new entry
without its name is refused at import."""

import pytest


def test_the_registries_are_the_names_config_checks_against():
    from rl_mapping import names as config
    from rl_mapping.env.maps import PRIORS
    from rl_mapping.env.sensors import SENSORS, TURNING
    from rl_mapping.learners.nets import ARCHS
    from rl_mapping.policies.registry import POLICIES

    assert tuple(PRIORS) == config.PRIOR_NAMES and tuple(SENSORS) == config.SENSOR_NAMES
    assert tuple(ARCHS) == config.ARCH_NAMES and tuple(POLICIES) == config.POLICY_NAMES
    assert TURNING == set(config.TURNING_SENSORS) <= set(SENSORS)
    with pytest.raises(RuntimeError, match="add the new entry's name there too"):
        config.check_registry("maps.PRIORS", {**PRIORS, "cave": None}, config.PRIOR_NAMES)
