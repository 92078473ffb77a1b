"""The range sensor's learned agents with the fan's search (round eight): each agent (by default
the shipped range agents, models/ppo_range_v2/seed<s>, PPO from reward alone; `--agents`: run
dirs of your own, e.g. dart_range students) acting on its logits + β × the tuned receding-horizon
search's score of each first action (`Searched`: the beyond table's hybrid; `--final`: β on a
line from each weight at the first step to this at the last, as its timed search), paired map by
map with the search alone, the best sweep and (round nine) the handover, the setting's best
planner since, on the validation maps (eval.seed 1). The rule set before it ran: a hybrid has
to beat the best planner there by more than its standard error before another seed is trained
or a test map is read.

    python -m research.range_search_trial             # 100 maps, β 4, 8, 16
    python -m research.range_search_trial --agents outputs/train/…/<run> --weights 1 2 \\
        --final 4 --out results/settings/range/dart_range/search_trial.json
2026-12-24, written when policy=horizon learned the fan (results/settings/README.md, round
eight).
"""

from __future__ import annotations

import argparse
from dataclasses import asdict
from pathlib import Path

from research.skip_trial import paired
from rl_mapping.compose import validate
from rl_mapping.config import EnvConfig, TrainApp
from rl_mapping.learners.acting import Searched
from rl_mapping.learners.loading import load_agent
from rl_mapping.policies.evaluation import evaluate
from rl_mapping.policies.registry import make_policy
from rl_mapping.run.planners import planners_for, setting_env
from rl_mapping.runinfo import REPO, provenance, read_json, write_json

SHIPPED = tuple(f"models/ppo_range_v2/seed{s}" for s in (0, 1, 2))  # PPO from reward alone
# the fan's search, the setting's best sweep, and (round nine) the sweep handing over to it
PLANNERS = ("horizon", "sweep_carry_on", "handover")
OUT = REPO / "results" / "settings" / "range" / "search_trial.json"


def agent_env(agent: str) -> EnvConfig:
    """The env the net at `agent` (a run dir or a shipped agent's folder) was trained in."""
    return validate(read_json(REPO / agent / "eval.json")["config"], TrainApp).env


def hybrid(agent: str, weight: float, search, final: float | None = None) -> Searched:
    """The net at `agent` searching with `search`'s options (a PolicyConfig) at β = `weight`
    (on a line to `final` at the last step, if given)."""
    net, _, _ = load_agent(str(REPO / agent), agent_env(agent), "cpu")
    return Searched(
        net,
        weight,
        search.horizon,
        search.distance_cost,
        weight_final=final,
        pull=search.pull,
        truncate=search.truncate,
    )


def trial(
    maps: int,
    weights: list[float],
    agents: tuple[str, ...] = SHIPPED,
    final: float | None = None,
    seed: int = 1,
) -> dict:
    """Every planner of PLANNERS and every (agent, β) on `maps` maps of eval seed `seed`."""
    configs = planners_for("range", PLANNERS)
    planners, env = {}, setting_env("range")  # the planners read the belief only
    for key, policy in configs.items():
        got = evaluate(make_policy(policy.name, policy), env, maps, seed, progress=True, desc=key)
        planners[key] = {"options": asdict(policy), "mean": got["mean"], "returns": got["returns"]}
        print(f"{key}: {got['mean']:.2f}", flush=True)
    search, sweep = planners["horizon"]["returns"], planners["sweep_carry_on"]["returns"]
    handover = planners["handover"]["returns"]
    hybrids = []
    for agent in agents:
        for weight in weights:
            searcher = hybrid(agent, weight, configs["horizon"], final)
            got = evaluate(searcher, agent_env(agent), maps, seed, progress=True, desc=agent)
            point = {
                "agent": agent,
                "search_weight": weight,
                "search_weight_final": final,
                "mean": got["mean"],
                "minus_search": paired(got["returns"], search),
                "minus_sweep": paired(got["returns"], sweep),
                "minus_handover": paired(got["returns"], handover),
            }
            hybrids.append(point)
            print(
                f"{agent} β {weight}: {got['mean']:.2f} ("
                f"{point['minus_search']['mean']:+.2f} ± {point['minus_search']['sem']:.2f} "
                f"against the search, {point['minus_sweep']['mean']:+.2f} against the sweep, "
                f"{point['minus_handover']['mean']:+.2f} against the handover)",
                flush=True,
            )
    gap = paired(search, sweep)
    print(f"search minus sweep: {gap['mean']:+.2f} ± {gap['sem']:.2f}")
    return {
        "validation_seed": seed,
        "maps": maps,
        "agents": list(agents),
        "planners": {k: {"options": v["options"], "mean": v["mean"]} for k, v in planners.items()},
        "search_minus_sweep": gap,
        "hybrids": hybrids,
        **provenance(),
    }


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--maps", type=int, default=100)
    parser.add_argument("--weights", type=float, nargs="+", default=[4.0, 8.0, 16.0])
    parser.add_argument("--final", type=float, default=None, help="β at the last step")
    parser.add_argument(
        "--agents", nargs="+", default=list(SHIPPED), help="run dirs, repo-relative"
    )
    parser.add_argument("--out", default=str(OUT))
    args = parser.parse_args(argv)
    write_json(Path(args.out), trial(args.maps, args.weights, tuple(args.agents), args.final))
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
