"""The planners a table runs: every hand-made policy at its defaults (`PLANNERS`, by row key),
and a key tuned for a setting at the point its grid chose on validation maps
(results/tuning/<setting>.json, written by `make tune`: rl_mapping.run.tuning, whose
spec is conf/table/tuning.yaml); and the env they run in (`world`: a learned recipe's env
without its observation channels, so every recipe of a setting shares its planners' runs)."""

from __future__ import annotations

import functools
from dataclasses import replace
from pathlib import Path
from typing import Any

from rl_mapping.config import ConfigError, EnvConfig
from rl_mapping.eval_config import PolicyConfig
from rl_mapping.run.recipes import table
from rl_mapping.runinfo import REPO, read_json

SPEC = REPO / "conf" / "table" / "tuning.yaml"
RECORDS = REPO / "results" / "tuning"
# Every table's hand-made policies, by row key, at their defaults: the one list of planners
# (a key tuned for a setting runs there at its chosen point, `planners_for`).
PLANNERS = {
    "oracle_sweep": PolicyConfig(name="oracle_sweep"),
    "sweep_carry_on": PolicyConfig(name="sweep", carry_on=True),
    "sweep": PolicyConfig(name="sweep"),
    "horizon4": PolicyConfig(name="horizon", horizon=4, pull="richest", truncate=True),
    "horizon": PolicyConfig(name="horizon"),
    "handover": PolicyConfig(name="handover", carry_on=True, pull="richest"),
    "frontier": PolicyConfig(name="frontier"),
    "frontier_classic": PolicyConfig(name="frontier_classic"),
    "myopic": PolicyConfig(name="myopic"),
    "infogain": PolicyConfig(name="infogain"),
    "random": PolicyConfig(name="random"),
}


@functools.cache
def spec() -> dict[str, Any]:
    """conf/table/tuning.yaml as a dict."""
    return {str(k): v for k, v in table("tuning").items()}


def setting_env(setting: str) -> EnvConfig:
    """The env of `setting` in the spec (unknown setting: one line naming the allowed)."""
    settings = spec()["settings"]
    if setting not in settings:
        raise ConfigError(
            f"setting {setting!r} is not in {SPEC.name}: choose one of {sorted(settings)}"
        )
    return EnvConfig(**settings[setting]["env"])


def tuned(setting: str, key: str, records: Path = RECORDS) -> PolicyConfig:
    """The policy config `key` of `setting` runs in the tables: its base and the options its
    grid chose on validation maps (results/tuning/<setting>.json)."""
    path = records / f"{setting}.json"
    planner = read_json(path).get("planners", {}).get(key)
    if planner is None:
        raise ConfigError(f"{path} has no tuned {key!r}: `make tune` runs its grid")
    return PolicyConfig(**{**planner["base"], **planner["chosen"]["options"]})


def planners_for(
    setting: str, keys: tuple[str, ...] | None = None, records: Path = RECORDS
) -> dict[str, PolicyConfig]:
    """The planner rows `keys` (default all of PLANNERS) as `setting`'s tables run them: a
    key tuned for the setting at its chosen point (its record must exist: `make tune`),
    the others at their defaults."""
    grids = spec()["settings"][setting]["planners"]
    return {
        key: tuned(setting, key, records) if key in grids else PLANNERS[key]
        for key in (keys or tuple(PLANNERS))
    }


def not_run(setting: str) -> dict[str, str]:
    """The planner keys `setting`'s tables leave out, each with why (conf/table/tuning.yaml
    `not_run`; none for a setting the spec does not name)."""
    the = spec()["settings"].get(setting, {})
    return {str(k): " ".join(str(v).split()) for k, v in (the.get("not_run") or {}).items()}


def world(env: EnvConfig) -> EnvConfig:
    """`env` without the learned agent's extra observation channels and form: the planners'
    env (they read the belief, not observations), so their cached evaluations are shared
    across recipes."""
    default = EnvConfig()
    return replace(
        env,
        time_channel=False,
        bump_channel=False,
        visited_channel=False,
        coord_channels=False,
        observation=default.observation,
        levels=default.levels,
    )


def best_planner(rows: list[dict]) -> dict:
    """The best hand-made row that ran without the true map."""
    return max(
        (
            r
            for r in rows
            if r["signal"] == "hand-made" and "oracle" not in r["approach"] and "mean" in r
        ),
        key=lambda r: r["mean"],
    )
