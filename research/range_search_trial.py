"""The range sensor's learned agents with the fan's search (round eight): each shipped range
agent (models/ppo_range_v2/seed<s>, PPO from reward alone) acting on its logits + β × the tuned
receding-horizon search's score of each first action (`Searched`: the beyond table's hybrid),
paired map by map with the search alone and with the best sweep on the validation maps
(eval.seed 1). The rule set before it ran: a hybrid has to beat the best planner there by more
than its standard error before another seed is trained or a test map is read.

    python -m research.range_search_trial             # 100 maps, β 4, 8, 16
2026-12-24, written when policy=horizon learned the fan (results/settings/README.md, round
eight).
"""

from __future__ import annotations

import argparse
from dataclasses import asdict

from research.skip_trial import paired
from rl_mapping.learners.acting import Searched
from rl_mapping.learners.loading import load_agent
from rl_mapping.policies.evaluation import evaluate
from rl_mapping.policies.registry import make_policy
from rl_mapping.run.planners import planners_for
from rl_mapping.run.recipes import recipe
from rl_mapping.runinfo import REPO, provenance, write_json

RECIPE, SEEDS = "ppo_range_v2", (0, 1, 2)
PLANNERS = ("horizon", "sweep_carry_on")  # the fan's search, the setting's best sweep
OUT = REPO / "results" / "settings" / "range" / "search_trial.json"


def hybrid(seed: int, weight: float, env, search) -> Searched:
    """Shipped agent `seed` searching with `search`'s options (a PolicyConfig) at β = `weight`."""
    net, _, _ = load_agent(str(REPO / "models" / RECIPE / f"seed{seed}"), env, "cpu")
    return Searched(
        net,
        weight,
        search.horizon,
        search.distance_cost,
        pull=search.pull,
        truncate=search.truncate,
    )


def trial(maps: int, weights: list[float], seeds=SEEDS, seed: int = 1) -> dict:
    """Every planner of PLANNERS and every (agent, β) on `maps` maps of eval seed `seed`."""
    env = recipe(RECIPE).env  # the agents' env; the planners read the belief only
    configs = planners_for("range", PLANNERS)
    planners = {}
    for key, policy in configs.items():
        got = evaluate(make_policy(policy.name, policy), env, maps, seed, progress=True, desc=key)
        planners[key] = {"options": asdict(policy), "mean": got["mean"], "returns": got["returns"]}
        print(f"{key}: {got['mean']:.2f}", flush=True)
    search, sweep = planners["horizon"]["returns"], planners["sweep_carry_on"]["returns"]
    hybrids = []
    for agent in seeds:
        for weight in weights:
            searcher = hybrid(agent, weight, env, configs["horizon"])
            got = evaluate(searcher, env, maps, seed, progress=True, desc=f"seed{agent} β{weight}")
            point = {
                "agent_seed": agent,
                "search_weight": weight,
                "mean": got["mean"],
                "minus_search": paired(got["returns"], search),
                "minus_sweep": paired(got["returns"], sweep),
            }
            hybrids.append(point)
            print(
                f"seed {agent} β {weight}: {got['mean']:.2f} ("
                f"{point['minus_search']['mean']:+.2f} ± {point['minus_search']['sem']:.2f} "
                f"against the search, {point['minus_sweep']['mean']:+.2f} against the sweep)",
                flush=True,
            )
    gap = paired(search, sweep)
    print(f"search minus sweep: {gap['mean']:+.2f} ± {gap['sem']:.2f}")
    return {
        "validation_seed": seed,
        "maps": maps,
        "recipe": RECIPE,
        "planners": {k: {"options": v["options"], "mean": v["mean"]} for k, v in planners.items()},
        "search_minus_sweep": gap,
        "hybrids": hybrids,
        **provenance(),
    }


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--maps", type=int, default=100)
    parser.add_argument("--weights", type=float, nargs="+", default=[4.0, 8.0, 16.0])
    args = parser.parse_args(argv)
    write_json(OUT, trial(args.maps, args.weights))
    print(f"wrote {OUT}")


if __name__ == "__main__":
    main()
