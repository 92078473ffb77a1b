"""`policy.skip_nats` (round seven's range sweep: lane cells with little left in view skipped)
tried on the other settings whose best planner is a sweep: the paper's carry-on sweep and the
two-drone team sweep, each at the options its table runs (results/tuning/<setting>.json where
it is tuned, else its defaults), paired map by map with skip 0 on the setting's validation maps
(eval.seed 1). The record goes to results/tuning/skip_trial.json; a gain here would go into
that setting's grid (conf/table/tuning.yaml) as it went into range's.

    python -m research.skip_trial                  # 200 maps, skip 0.5, 1, 2, 3
2026-12-24, written after round seven (results/settings/README.md).
"""

from __future__ import annotations

import argparse
from dataclasses import replace

import numpy as np

from rl_mapping.eval_config import PolicyConfig
from rl_mapping.policies.evaluation import evaluate
from rl_mapping.policies.registry import make_policy
from rl_mapping.run.planners import RECORDS, planners_for, setting_env
from rl_mapping.runinfo import provenance, write_json

SWEEPS = {"paper": "sweep_carry_on", "drones2": "sweep"}  # each setting's best planner


def table_policy(setting: str, key: str) -> PolicyConfig:
    """The options the setting's table runs its sweep at: tuned where its grid is, else the
    defaults (`planners_for`)."""
    return planners_for(setting, (key,))[key]


def paired(ours: list[float], theirs: list[float]) -> dict:
    """`ours` minus `theirs` map by map → mean, its standard error, maps better and worse."""
    gap = np.asarray(ours) - np.asarray(theirs)
    sem = float(gap.std(ddof=1) / np.sqrt(len(gap)))
    better, worse = int((gap > 1e-6).sum()), int((gap < -1e-6).sum())
    return {"mean": float(gap.mean()), "sem": sem, "better": better, "worse": worse}


def trial(setting: str, skips: list[float], maps: int, seed: int = 1) -> dict:
    """The setting's sweep at skip 0 and at each of `skips` on `maps` validation maps."""
    key, env = SWEEPS[setting], setting_env(setting)
    policy = table_policy(setting, key)

    def run(skip: float) -> dict:
        options = replace(policy, skip_nats=skip)
        return evaluate(make_policy(options.name, options), env, maps, seed, progress=False)

    base = run(0.0)
    points = []
    for skip in skips:
        got = run(skip)
        gap = paired(got["returns"], base["returns"])
        points.append({"skip_nats": skip, "mean": got["mean"], "minus_skip_0": gap})
        print(
            f"{setting} {key} skip {skip}: {got['mean']:.2f} ({gap['mean']:+.2f} ± "
            f"{gap['sem']:.2f} against skip 0, {base['mean']:.2f})",
            flush=True,
        )
    options = {"lane_spacing": policy.lane_spacing, "carry_on": policy.carry_on}
    return {"planner": key, "options": options, "skip_0": base["mean"], "points": points}


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--maps", type=int, default=200)
    parser.add_argument("--skips", type=float, nargs="+", default=[0.5, 1.0, 2.0, 3.0])
    parser.add_argument("--settings", nargs="+", default=list(SWEEPS), choices=list(SWEEPS))
    args = parser.parse_args(argv)
    record = {s: trial(s, args.skips, args.maps) for s in args.settings}
    out = RECORDS / "skip_trial.json"
    write_json(out, {"validation_seed": 1, "maps": args.maps, "settings": record, **provenance()})
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
