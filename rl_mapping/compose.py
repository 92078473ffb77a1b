"""Hydra's composed config → the typed, range-checked dataclasses of rl_mapping/config.py.

`register_schemas` stores the dataclasses as Hydra schemas; `validate` merges a composed config
into its schema, naming the full key of an unknown key, a wrong type or a value out of range.
"""

from __future__ import annotations

import dataclasses
import typing
from typing import TypeVar

from omegaconf import DictConfig, OmegaConf
from omegaconf.errors import OmegaConfBaseException

from rl_mapping.config import ALGOS, ConfigError, TrainApp
from rl_mapping.eval_config import EvalApp


def register_schemas() -> None:
    """One home per default: the dataclasses above. Hydra composes conf/*.yaml on top of these
    schemas (`train_schema`, `eval_schema`, first in each defaults list), so a yaml file sets
    only what differs from its dataclass and every key can be overridden from the command
    line. Called by train.py and evaluate.py before Hydra composes."""
    from hydra.core.config_store import ConfigStore

    # `${floordiv:${seed},5}`: the ensemble a student belongs to (conf/experiment/dart_search.yaml)
    OmegaConf.register_new_resolver("floordiv", lambda a, b: int(a) // int(b), replace=True)
    store = ConfigStore.instance()
    store.store(name="train_schema", node=TrainApp)
    store.store(name="eval_schema", node=EvalApp)
    for name, kind in ALGOS.items():  # conf/algo/<name>.yaml: `defaults: [<name>_schema]`
        store.store(group="algo", name=f"{name}_schema", node=kind)


T = TypeVar("T")


def validate(cfg: DictConfig | dict, schema: type[T]) -> T:
    """Merge a composed config into its schema and build the typed, range-checked object.

    Raises ConfigError with one line naming the key for unknown keys, wrong types and values
    out of range.
    """
    check_keys(cfg, schema)
    try:
        merged = OmegaConf.merge(OmegaConf.structured(schema), cfg)
        return OmegaConf.to_object(merged)  # type: ignore[return-value]
    except OmegaConfBaseException as err:
        key = getattr(err, "full_key", None) or "config"
        cause = err.__cause__
        if isinstance(cause, ConfigError):
            raise cause from None
        msg = str(err).splitlines()[0]
        raise ConfigError(f"{key}: {msg}") from None


def check_keys(cfg: DictConfig | dict, schema: type, prefix: str = "") -> None:
    """Every key of `cfg` must be a field of `schema` (recursively): a key added with Hydra's
    `+` (e.g. `+train.typo=1`) is refused here, naming it and the keys allowed."""
    if not isinstance(cfg, DictConfig | dict) or not dataclasses.is_dataclass(schema):
        return
    fields = {f.name: f for f in dataclasses.fields(schema)}
    hints = typing.get_type_hints(schema)
    for key in map(str, cfg.keys()):
        if key == "hydra":
            continue
        if key not in fields:
            raise ConfigError(
                f"{prefix}{key}: not a key of {schema.__name__}; choose from {sorted(fields)}"
            )
        kind = hints.get(key)
        if isinstance(kind, type) and dataclasses.is_dataclass(kind):
            check_keys(cfg[key], kind, f"{prefix}{key}.")


def override(key: str, value) -> str:
    """The command-line override that sets `key` to `value`, ready to paste into a shell:
    booleans lower-case; a value with a comma (e.g. env.levels) quoted for Hydra inside shell
    quotes, `"env.levels='15x1,7x7'"` (bare, Hydra would read a list or a sweep)."""
    text = str(value).lower() if isinstance(value, bool) else str(value)
    return f"\"{key}='{text}'\"" if "," in text else f"{key}={text}"
