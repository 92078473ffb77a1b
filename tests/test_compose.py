"""compose.py and the Hydra configs: a bad key, value, type or group option fails in one line
naming the key and what is allowed."""

import pytest
from hydra import compose, initialize_config_dir
from hydra.errors import HydraException

from rl_mapping.compose import validate
from rl_mapping.config import ConfigError, TrainApp
from rl_mapping.eval_config import EvalApp
from rl_mapping.run.cli import check_overrides
from tests.helpers import ROOT

BAD_TRAIN = [
    ("env.size=1", "env.size"),
    ("env.size=abc", "env.size"),
    ("env.prior=1.5", "env.prior"),
    ("env.prior=-0.1", "env.prior"),
    ("env.sensor_accuracy=0.5", "env.sensor_accuracy"),
    ("env.sensor_accuracy=1.2", "env.sensor_accuracy"),
    ("env.episode_length=0", "env.episode_length"),
    ("env.num_actions=5", "env.num_actions"),
    ("env.map=city", "env.map"),
    ("env.sensor=lidar", "env.sensor"),
    ("train.lr=0", "train.lr"),
    ("train.lr=-1e-4", "train.lr"),
    ("train.num_envs=0", "train.num_envs"),
    ("train.episodes=0", "train.episodes"),
    ("train.episodes=many", "train.episodes"),
    ("train.n_steps=0", "train.n_steps"),
    ("train.gamma=1.5", "train.gamma"),
    ("train.max_grad_norm=0", "train.max_grad_norm"),
    ("train.lr_decay=0", "train.lr_decay"),
    ("train.entropy_coef=-1", "train.entropy_coef"),
    ("+train.typo=1", "train.typo"),
    ("+env.nsize=1", "env.nsize"),
    ("seed=-1", "seed"),
    ("device=tpu", "device"),
    ("arch.hidden=0", "arch.hidden"),
]


BAD_EVAL = [
    ("eval.episodes=0", "eval.episodes"),
    ("eval.batch_size=0", "eval.batch_size"),
    ("eval.seed=-3", "eval.seed"),
    ("eval.device=tpu", "eval.device"),
    ("policy.name=greedy", "policy.name"),
    ("policy.temperature=0", "policy.temperature"),
    ("policy.temperature=0.5", "policy.temperature"),  # myopic has no logits to cool
    ("policy.search_weight=-1", "policy.search_weight"),
    ("policy.search_weight=2", "policy.search_weight"),  # nor logits to search on
    ("+eval.maps=3", "eval.maps"),
]


def composed(config_name, override):
    with initialize_config_dir(str(ROOT / "conf"), version_base="1.3"):
        return compose(config_name, overrides=[override])


WRONG_TYPE = {"env.size=abc", "train.episodes=many"}


@pytest.mark.parametrize(("override", "key"), BAD_TRAIN)
def test_bad_train_config_fails_naming_the_key(override, key):
    from hydra.errors import ConfigCompositionException

    if override in WRONG_TYPE:
        with pytest.raises(ConfigCompositionException) as composing:
            composed("config", override)
        assert f"full_key: {key}" in str(composing.value.__cause__)
        return
    with pytest.raises(ConfigError) as err:
        validate(composed("config", override), TrainApp)
    assert str(err.value).startswith(key) and "\n" not in str(err.value)


@pytest.mark.parametrize(("override", "key"), BAD_EVAL)
def test_bad_eval_config_fails_naming_the_key(override, key):
    with pytest.raises(ConfigError) as err:
        validate(composed("evaluate", override), EvalApp)
    assert str(err.value).startswith(key)


@pytest.mark.parametrize(
    ("config_name", "override"), [("config", "arch=transformer"), ("evaluate", "policy=oracle")]
)
def test_unknown_group_choice_lists_the_options(config_name, override):
    with pytest.raises(HydraException, match="Available options"):
        composed(config_name, override)


@pytest.mark.parametrize(
    ("argv", "key"),
    [
        (["train.episods=10"], "did you mean 'episodes'"),
        (["arch=resnett"], "did you mean 'resnet'"),
        (["+experiment=nope"], "experiment='nope'"),
        (["-m", "seed=0,1", "arch=mlp,cnnx"], "arch='cnnx'"),
        (["env.size.x=3"], None),  # below a plain field: Hydra's own checks
    ],
)
def test_misspelt_keys_and_group_options_are_named_in_one_line(argv, key):
    if key is None:
        check_overrides(argv, TrainApp)
        return
    with pytest.raises(ConfigError, match=key.replace("(", r"\(").replace("+", r"\+")):
        check_overrides(argv, TrainApp)


def test_validate_names_the_key_of_a_wrong_type():
    with pytest.raises(ConfigError, match="train.episodes"):
        validate({"train": {"episodes": "many"}}, TrainApp)


def test_an_override_with_a_comma_survives_the_shell_and_hydra():
    import shlex

    from hydra.core.override_parser.overrides_parser import OverridesParser

    from rl_mapping.compose import override

    assert override("env.time_channel", True) == "env.time_channel=true"
    pasted = override("env.levels", "15x1,15x3,7x7")
    assert pasted == "\"env.levels='15x1,15x3,7x7'\""
    (parsed,) = OverridesParser.create().parse_overrides(shlex.split(pasted))
    assert parsed.key_or_group == "env.levels" and parsed.value() == "15x1,15x3,7x7"
