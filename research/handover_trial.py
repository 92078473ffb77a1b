"""Why the range table's handover planner (round nine): the carry-on sweep and the fan's search
as the range table runs them, each map's better of the two, and the sweep handing over to the
search at the end of its first pass of lanes (`policy=handover`, at its H = 3 point: round
ten's H = 4 came after) or only at the end of all its lanes (`in_lanes`), on the same
validation maps (eval.seed 1), paired map by map with the sweep.

    python -m research.handover_trial     # 200 maps: results/settings/range/handover_trial.json
2026-12-24, written when the search and the sweep tied on the range maps (round eight) and
the handover was tried (results/settings/README.md, round nine).
"""

from __future__ import annotations

import argparse
from dataclasses import asdict

from research.skip_trial import paired
from rl_mapping.eval_config import HANDOVER_OPTIONS, PolicyConfig
from rl_mapping.policies.evaluation import evaluate
from rl_mapping.policies.handover import Handover
from rl_mapping.policies.registry import make_policy, options
from rl_mapping.run.planners import RECORDS, planners_for, setting_env
from rl_mapping.run.tuning import best_point
from rl_mapping.runinfo import REPO, provenance, read_json, write_json

OUT = REPO / "results" / "settings" / "range" / "handover_trial.json"


class AfterLanes(Handover):
    """The handover after every lane (the way back on the lanes between too), not the first
    pass alone."""

    phase = "in_lanes"


def h3_handover() -> PolicyConfig:
    """The handover at the best point of its H = 3 grid (results/tuning/range.json): round
    nine's choice, which this trial and research/handover_switch.py study (round ten's H = 4
    points, tuned since, are not in it)."""
    record = read_json(RECORDS / "range.json")["planners"]["handover"]
    best = best_point([p for p in record["points"] if "horizon" not in p["options"]])
    return PolicyConfig(**{**record["base"], **best["options"]})


def trial(maps: int, seed: int = 1) -> dict:
    """The sweep and the search at their tuned points (results/tuning/range.json), the handover
    at its H = 3 one (`h3_handover`), and the handover after all the lanes at that point, on
    `maps` maps of eval seed `seed`."""
    tuned = {**planners_for("range", ("sweep_carry_on", "horizon")), "handover": h3_handover()}
    policies = {key: make_policy(cfg.name, cfg) for key, cfg in tuned.items()}
    policies["handover_after_lanes"] = AfterLanes(**options(tuned["handover"], *HANDOVER_OPTIONS))
    env, returns, means = setting_env("range"), {}, {}
    for key, policy in policies.items():
        got = evaluate(policy, env, maps, seed, progress=True, desc=key)
        returns[key], means[key] = got["returns"], got["mean"]
        print(f"{key}: {got['mean']:.2f}", flush=True)
    better = [max(a, b) for a, b in zip(returns["sweep_carry_on"], returns["horizon"], strict=True)]
    minus_sweep = {k: paired(v, returns["sweep_carry_on"]) for k, v in returns.items()}
    minus_sweep["better_of_sweep_and_search"] = paired(better, returns["sweep_carry_on"])
    return {
        "validation_seed": seed,
        "maps": maps,
        "options": {key: asdict(cfg) for key, cfg in tuned.items()},
        "means": {**means, "better_of_sweep_and_search": sum(better) / maps},
        "minus_sweep": minus_sweep,
        **provenance(),
    }


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--maps", type=int, default=200)
    args = parser.parse_args(argv)
    write_json(OUT, trial(args.maps))
    print(f"wrote {OUT}")


if __name__ == "__main__":
    main()
