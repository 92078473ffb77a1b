"""When should the range handover hand over? The handover at its H = 3 point (round nine's
choice: handover_trial.h3_handover) against itself handing over at other times, and with the
H = 4 search (which round ten's grid then tuned), on the same validation maps (eval.seed 1),
paired map by map: does a learned switch (a meta-policy over the two planners) have anything
to win, and does a deeper search?

    python -m research.handover_switch     # 100 maps: results/settings/range/handover_switch.json

Each map's best over the switch times is an optimistic bound on a per-map switch: its max
also picks each map's luckiest sensor noise. 2026-12-25, written for issue #53's range row
(results/settings/README.md, round ten).
"""

from __future__ import annotations

import argparse
from collections.abc import Callable
from dataclasses import asdict, replace

import numpy as np
import torch

from research.handover_trial import h3_handover
from research.skip_trial import paired
from rl_mapping.eval_config import HANDOVER_OPTIONS
from rl_mapping.policies.evaluation import evaluate
from rl_mapping.policies.handover import Handover
from rl_mapping.policies.registry import make_policy, options
from rl_mapping.run.planners import setting_env
from rl_mapping.runinfo import REPO, provenance, write_json

OUT = REPO / "results" / "settings" / "range" / "handover_switch.json"
NEVER = 10**6
# (name, not before step, by step at the latest): the handover's own rule is (0, NEVER)
SWITCHES = (
    [("at_first_pass_end", 0, NEVER)]
    + [(f"by_step_{t}", 0, t) for t in (0, 60, 100, 140, 180)]
    + [(f"not_before_{t}", t, NEVER) for t in (180, 220, 260)]
)


class Switched(Handover):
    """The handover at the end of the sweep's first pass, but not before step `not_before`,
    and at step `by_step` at the latest (whichever the episode reaches first)."""

    def __init__(self, not_before: int = 0, by_step: int = NEVER, **kwargs):
        super().__init__(**kwargs)
        self.not_before, self.by_step = not_before, by_step

    def hands_over(self, env) -> torch.Tensor:
        t = env.state.t
        return (super().hands_over(env) & (t >= self.not_before)) | (t >= self.by_step)


def trial(maps: int, seed: int = 1, deeper: bool = True) -> dict:
    """Every switch of `SWITCHES`, and (`deeper`) the handover with the truncated H = 4 search,
    on `maps` maps of eval seed `seed`, each paired with the handover's own rule."""
    tuned = h3_handover()
    kwargs = options(tuned, *HANDOVER_OPTIONS)
    env, returns, means, seconds = setting_env("range"), {}, {}, {}
    policies: dict[str, Callable] = {name: Switched(lo, hi, **kwargs) for name, lo, hi in SWITCHES}
    if deeper:
        h4 = replace(tuned, horizon=4, truncate=True)
        policies["search_h4_truncated"] = make_policy(h4.name, h4)
    for key, policy in policies.items():
        got = evaluate(policy, env, maps, seed, progress=True, desc=key)
        returns[key], means[key] = got["returns"], got["mean"]
        seconds[key] = got["seconds"] / maps
        print(f"{key}: {got['mean']:.2f}", flush=True)
    own = returns["at_first_pass_end"]
    switches = np.array([returns[name] for name, _, _ in SWITCHES])
    best = switches.max(0).tolist()
    minus_own = {key: paired(got, own) for key, got in returns.items()}
    minus_own["best_switch_per_map"] = paired(best, own)
    return {
        "validation_seed": seed,
        "maps": maps,
        "options": asdict(tuned),
        "switches": {name: {"not_before": lo, "by_step": hi} for name, lo, hi in SWITCHES},
        "means": {**means, "best_switch_per_map": float(np.mean(best))},
        "seconds_per_map": seconds,
        "minus_own_rule": minus_own,
        **provenance(),
    }


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--maps", type=int, default=100)
    args = parser.parse_args(argv)
    write_json(OUT, trial(args.maps))
    print(f"wrote {OUT}")


if __name__ == "__main__":
    main()
