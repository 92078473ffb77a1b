"""rl_mapping/eval_config.py: a policy's options are its own, its bounds come from what the
code does, and a policy that cannot run in the env is refused at start."""

import pytest

from rl_mapping.config import ConfigError, EnvConfig
from rl_mapping.eval_config import MAX_SEARCH_WEIGHT, EvalApp, PolicyConfig, options_read


@pytest.mark.parametrize(
    "options, key",
    [
        (dict(name="sweep", pull="richest"), "policy.pull"),
        (dict(name="myopic", horizon=5), "policy.horizon"),
        (dict(name="checkpoint", path="x", utility="nearest"), "policy.utility"),
        (dict(name="checkpoint", path="x", pull="richest", truncate=True), "policy.pull"),
        (dict(name="checkpoint", path="x", horizon=5), "policy.horizon"),
        (dict(name="checkpoint", path="x", distance_cost=0.3), "policy.distance_cost"),
        (dict(name="frontier", lane_spacing=4), "policy.lane_spacing"),
        (dict(name="random", claim_radius=3), "policy.claim_radius"),
        (dict(name="frontier", skip_nats=2.0), "policy.skip_nats"),
    ],
)
def test_an_option_the_policy_never_reads_is_refused_naming_what_it_reads(options, key):
    with pytest.raises(ConfigError, match=rf"{key}=.* is not allowed: .* with policy="):
        PolicyConfig(**options)


def test_the_options_a_policy_reads_are_accepted():
    PolicyConfig(name="horizon", horizon=4, pull="richest", truncate=True, distance_cost=0.2)
    PolicyConfig(name="sweep", carry_on=True, lane_spacing=5, mistakes=0.1)
    PolicyConfig(name="oracle_sweep", carry_on=True, skip_nats=2.0)
    with pytest.raises(ConfigError, match=r"policy\.skip_nats=-1\.0 .*a finite number >= 0"):
        PolicyConfig(name="sweep", skip_nats=-1.0)
    PolicyConfig(name="frontier", distance_cost=0.05, claim_radius=4)
    searched = PolicyConfig(name="checkpoint", path="x", search_weight=2.0, pull="richest")
    assert "pull" in options_read(searched) and "pull" not in options_read(
        PolicyConfig(name="checkpoint", path="x")
    )


def test_a_search_weight_is_bounded_by_float32_not_by_a_guess():
    # β × SCORE_FLOOR (−50) must stay above −float32 max / 2: β ≤ 3.4e36
    assert MAX_SEARCH_WEIGHT == pytest.approx(3.4028234663852886e38 / 100)
    for key in ("search_weight", "search_weight_final"):
        options = {"search_weight": 1.0, key: 1e300}
        with pytest.raises(ConfigError, match=rf"policy\.{key}=1e\+300"):
            PolicyConfig(name="checkpoint", path="x", **options)
    PolicyConfig(name="checkpoint", path="x", search_weight=MAX_SEARCH_WEIGHT)


def test_a_policy_that_cannot_run_in_the_env_is_refused_at_start():
    with pytest.raises(ConfigError, match="policy='infogain'.*needs env.sensor=local"):
        EvalApp(env=EnvConfig(sensor="range", num_actions=6), policy=PolicyConfig("infogain"))
    with pytest.raises(ConfigError, match="policy='horizon'.*one drone"):
        EvalApp(env=EnvConfig(num_agents=2), policy=PolicyConfig("horizon"))
    with pytest.raises(ConfigError, match="policy='sweep'.*env.sensor=local"):
        EvalApp(
            env=EnvConfig(num_agents=2, sensor="range", num_actions=6), policy=PolicyConfig("sweep")
        )
    EvalApp(env=EnvConfig(num_agents=2), policy=PolicyConfig("sweep"))  # lanes split
    EvalApp(env=EnvConfig(sensor="range", num_actions=6), policy=PolicyConfig("sweep"))
