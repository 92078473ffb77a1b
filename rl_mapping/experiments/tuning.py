"""`make tune`: every setting's planners tuned on its validation maps, like a learner's levers.

The spec is data (conf/table/tuning.yaml): per setting its env, and per planner a `base`
policy config and a `grid` of options. Each grid point runs on the setting's validation maps
(eval.seed `validation_seed`, never the test maps) through the tables' evaluation cache; the
point with the best mean is chosen. `results/tuning/<setting>.json` keeps every point (mean,
std, coverage, seconds a map) and the choice; `tuned(setting, key)` is what the tables run.
"""

from __future__ import annotations

import argparse
import functools
import itertools
from dataclasses import asdict
from pathlib import Path
from typing import Any

from rl_mapping.config import ConfigError, EnvConfig
from rl_mapping.eval_config import PolicyConfig
from rl_mapping.experiments.recipes import table
from rl_mapping.runinfo import REPO, provenance, read_json, write_json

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


def grid_points(grid: dict[str, list]) -> list[dict[str, Any]]:
    """Every combination of a grid's options, in the spec's order (the last key fastest):
    {"a": [1, 2], "b": [3]} → [{"a": 1, "b": 3}, {"a": 2, "b": 3}]."""
    keys = list(grid)
    return [dict(zip(keys, values, strict=True)) for values in itertools.product(*grid.values())]


def best_point(points: list[dict[str, Any]]) -> dict[str, Any]:
    """The point with the highest validation mean; ties to the first in grid order."""
    return max(points, key=lambda p: (p["mean"], -points.index(p)))


def tune_setting(setting: str, device: str, root: Path, maps: int | None = None) -> dict:
    """Run every grid point of `setting`'s planners on its validation maps (cached under
    `root`, shared with the tables) → the record written to results/tuning/<setting>.json."""
    from rl_mapping.experiments.cache import baseline_run

    the = spec()["settings"][setting]
    env, seed, maps = setting_env(setting), spec()["validation_seed"], maps or spec()["maps"]
    planners = {}
    for key, planner in the["planners"].items():
        points = []
        for options in grid_points(planner["grid"]):
            policy = PolicyConfig(**{**planner["base"], **options})
            result = baseline_run(
                policy.name, device, root, maps, env=env, policy=policy, seed=seed
            )
            points.append(
                {
                    "options": options,
                    "mean": result["mean"],
                    "std": result["std"],
                    "sem": result["sem"],
                    "coverage": result["coverage"],
                    "seconds_per_map": result["seconds"] / maps,
                }
            )
            print(f"{setting} {key} {options}: {result['mean']:.2f}", flush=True)
        planners[key] = {"base": planner["base"], "points": points, "chosen": best_point(points)}
    return {
        "setting": setting,
        "env": {k: v for k, v in asdict(env).items() if asdict(EnvConfig())[k] != v},
        "validation_seed": seed,
        "maps": maps,
        **provenance(device),
        "planners": planners,
    }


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


def markdown(records: Path = RECORDS) -> str:
    """results/tuning/README.md: every setting's grids, each point's validation figures, the
    chosen point in bold."""
    lines = [
        "# Planner tuning log",
        "",
        f"Generated by `make tune` from `conf/table/tuning.yaml`. Every point ran on the "
        f"setting's validation maps (eval.seed {spec()['validation_seed']}); the test maps "
        "(eval.seed 0) were not read. The tables run each planner at its chosen (bold) point.",
    ]
    for setting in spec()["settings"]:
        path = records / f"{setting}.json"
        if not path.is_file():
            lines += ["", f"## {setting}", "", "not tuned yet (`make tune`)"]
            continue
        record = read_json(path)
        lines += [
            "",
            f"## {setting} (env: {record['env'] or 'the paper'}; {record['maps']} maps; "
            f"{record['device']}, git {record['git'][:12]}, {record['date']})",
        ]
        for key, planner in record["planners"].items():
            base = ", ".join(f"{k}={v}" for k, v in planner["base"].items())
            lines += [
                "",
                f"**{key}** ({base})",
                "",
                "| options | mean ± std | ± sem | coverage | s a map |",
                "|---|---:|---:|---:|---:|",
            ]
            for p in planner["points"]:
                opts = ", ".join(f"{k}={v}" for k, v in p["options"].items())
                if p["options"] == planner["chosen"]["options"]:
                    opts = f"**{opts}**"
                lines.append(
                    f"| {opts} | {p['mean']:.2f} ± {p['std']:.2f} | {p['sem']:.2f} | "
                    f"{p['coverage']:.3f} | {p['seconds_per_map']:.3f} |"
                )
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description="tune the planners on validation maps")
    parser.add_argument("--setting", action="append", help="a setting of the spec (default all)")
    parser.add_argument("--root", default="outputs/reproduce", help="the evaluation cache")
    parser.add_argument("--maps", type=int, default=None)
    parser.add_argument("--render", action="store_true", help="only rewrite README.md")
    args = parser.parse_args(argv)
    if not args.render:
        for setting in args.setting or list(spec()["settings"]):
            setting_env(setting)  # refuse an unknown name before any work
            write_json(
                RECORDS / f"{setting}.json",
                tune_setting(setting, "cpu", Path(args.root), args.maps),
            )
    (RECORDS / "README.md").write_text(markdown())


if __name__ == "__main__":
    import torch

    from rl_mapping.run.runs import exit_codes

    torch.set_num_threads(1)  # one process a core: `make tune` runs two
    with exit_codes():
        main()
