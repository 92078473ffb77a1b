"""Recipes and tables as config: `conf/experiment/<name>.yaml`, read by train.py
(`python train.py +experiment=<name>`) and by the table commands through `recipe` below, so a
recipe's values live in one file; `conf/table/<name>.yaml`, a table's spec (its recipes,
settings, variants, grids), through `table`."""

from __future__ import annotations

import functools

from omegaconf import OmegaConf

from rl_mapping.compose import register_schemas, validate
from rl_mapping.config import ConfigError, TrainApp
from rl_mapping.runinfo import REPO

CONF = REPO / "conf"


@functools.cache
def table(name: str) -> dict:
    """conf/table/<name>.yaml as a dict (read once a process)."""
    path = CONF / "table" / f"{name}.yaml"
    if not path.is_file():
        tables = sorted(p.stem for p in (CONF / "table").glob("*.yaml"))
        raise ConfigError(f"table={name!r} is not allowed: choose one of {tables}")
    data = OmegaConf.to_container(OmegaConf.load(path))
    assert isinstance(data, dict)
    return data


def learned_tables() -> list[str]:
    """The specs in conf/table/ that are learned-against-planners tables: settings, each with
    its recipes (rl_mapping.experiments.learned runs them; each is a PROFILE of
    `make reproduce-table`, so a new such table is one YAML file)."""
    found = []
    for path in sorted((CONF / "table").glob("*.yaml")):
        settings = table(path.stem).get("settings")
        if isinstance(settings, dict) and all("recipes" in e for e in settings.values()):
            found.append(path.stem)
    return found


def names() -> list[str]:
    """The recipes in conf/experiment/."""
    return sorted(p.stem for p in (CONF / "experiment").glob("*.yaml"))


def recipe(name: str, *overrides: str) -> TrainApp:
    """The TrainApp that `python train.py +experiment=<name> <overrides…>` runs."""
    if name not in names():
        raise ConfigError(f"experiment={name!r} is not allowed: choose one of {names()}")
    return validate(composed(name, overrides), TrainApp)


@functools.lru_cache(maxsize=256)
def _compose(name: str, overrides: tuple[str, ...]) -> str:
    from hydra import compose, initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra

    register_schemas()
    GlobalHydra.instance().clear()
    with initialize_config_dir(config_dir=str(CONF), version_base="1.3"):
        cfg = compose(config_name="config", overrides=[f"+experiment={name}", *overrides])
    return OmegaConf.to_yaml({k: v for k, v in cfg.items() if k != "hydra"})


def composed(name: str, overrides: tuple[str, ...] = ()) -> dict:
    """Hydra's composition of the recipe (a fresh dict each call; Hydra runs once per
    recipe and overrides: it takes ~0.5 s, and the tables and tests ask many times)."""
    container = OmegaConf.to_container(OmegaConf.create(_compose(name, tuple(overrides))))
    assert isinstance(container, dict)
    return container


LABELS: dict[str, str] = table("labels")["labels"]  # conf/table/labels.yaml: the rows' labels


def label_of(row: dict) -> str:
    """A row's label: its own (a planner's, with the options its tuning chose), else the
    approach's."""
    return row.get("label") or LABELS.get(row["approach"], row["approach"])
