"""A trial for the planner prior (`algo.prior`, issue #53): does PPO from reward, acting on
logits + κ · onehot(the setting's best planner's move), learn where to leave that planner?
Each pilot's agent (one seed) and its planner alone on the same validation maps, paired map
by map, for each way of acting (π, greedy, T); the records go to
results/settings/<setting>/prior_trial.json and the pilot's run records beside it
(<recipe>/pilot/seed<s>/, with κ in the folder's name when it is not the recipe's).

    python -m research.prior_trial ppo_range_prior            # κ = 5 (the recipe's)
    python -m research.prior_trial ppo_range_prior --kappa 3  # a pilot at κ = 3
    python -m research.prior_trial ppo_maze_prior --kappa 3 --episodes 3072

A pilot's run is found in (or trained into) the table's cache, as TRAIN=1 would (a `python
train.py +experiment=<recipe> seed=S algo.prior_weight=K` run of the same config is adopted).
2026-12-21, written for the pilots of that day (results/settings/README.md, round three).
"""

from __future__ import annotations

import argparse
import shutil
from pathlib import Path

import numpy as np

from rl_mapping.learners.acting import agent_policy, prior_planner
from rl_mapping.learners.loading import load_agent
from rl_mapping.policies.evaluation import evaluate
from rl_mapping.run.cache import app_run
from rl_mapping.run.recipes import recipe
from rl_mapping.runinfo import REPO, provenance, read_json, write_json

SETTING_OF = {
    "ppo_range_prior": "range",
    "ppo_maze_prior": "maze",
    "ppo_drones2_prior": "drones2",
    "ppo_drones2_endgame": "drones2",
    "ppo_range_endgame": "range",
    "ppo_drones4_prior": "drones4",
}
ACTING = {"pi": (False, 1.0), "greedy": (True, 1.0), "T0.6": (False, 0.6), "T0.3": (False, 0.3)}
KEPT = ("eval.json", "train_returns.json")


def paired(agent: list[float], planner: list[float]) -> dict:
    """The agent minus the planner map by map `[M]` → mean, its standard error, wins."""
    diff = np.asarray(agent) - np.asarray(planner)
    sem = float(diff.std(ddof=1) / np.sqrt(len(diff))) if len(diff) > 1 else float("nan")
    return {"mean": float(diff.mean()), "sem": sem, "better_maps": int((diff > 1e-6).sum())}


def trial(name: str, kappa: float | None, episodes: int | None, seed: int, maps: int, root: Path):
    """One pilot: its run (cached or trained), then its planner and each way of acting on
    `maps` validation maps (the recipe's train.eval_seed) → the record."""
    overrides = [f"seed={seed}"]
    overrides += [f"algo.prior_weight={kappa}"] if kappa is not None else []
    overrides += [f"train.episodes={episodes}"] if episodes else []
    app = recipe(name, *overrides)
    run = app_run(app, root, f"{name}-pilot")
    net, _, _ = load_agent(run["run_dir"], app.env, "cpu")
    env, validation = app.env, app.train.eval_seed
    planner = evaluate(prior_planner(app.algo), env, maps, validation)
    rows = {}
    for how, (greedy, temperature) in ACTING.items():
        result = evaluate(agent_policy(net, greedy, temperature), env, maps, validation)
        rows[how] = {"mean": result["mean"], "coverage": result["coverage"]}
        rows[how]["minus_planner"] = paired(result["returns"], planner["returns"])
        print(f"{name} κ={app.algo.prior_weight} {how}: {result['mean']:.2f} "
              f"({rows[how]['minus_planner']['mean']:+.2f} against the planner)")  # fmt: skip
    folder = "pilot" + (f"_k{kappa:g}" if kappa is not None else "")
    if episodes and episodes != recipe(name).train.episodes:  # a longer pilot keeps its own
        folder += f"_e{episodes}"
    keep = REPO / "results" / "settings" / SETTING_OF[name] / name / folder / f"seed{seed}"
    keep.mkdir(parents=True, exist_ok=True)
    for file in KEPT:
        shutil.copy(Path(run["run_dir"]) / file, keep / file)
    return {
        "recipe": name,
        "seed": seed,
        "prior": app.algo.prior,
        "prior_options": dict(app.algo.prior_options),
        "prior_weight": app.algo.prior_weight,
        "prior_weight_lanes": app.algo.prior_weight_lanes,
        "prior_held_on": app.algo.prior_held_on,
        "episodes": run["episodes_trained"],
        "train_seconds": run["train_seconds"],
        "validation_seed": validation,
        "maps": maps,
        "planner": planner["mean"],
        "acting": rows,
        "records": str(keep.relative_to(REPO)),
    }


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("recipe", choices=sorted(SETTING_OF))
    parser.add_argument("--kappa", type=float, help="algo.prior_weight (default: the recipe's)")
    parser.add_argument("--episodes", type=int, help="train.episodes (default: the recipe's)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--maps", type=int, default=200)
    parser.add_argument("--root", default="outputs/reproduce/settings")
    args = parser.parse_args(argv)
    record = trial(args.recipe, args.kappa, args.episodes, args.seed, args.maps, Path(args.root))
    file = REPO / "results" / "settings" / SETTING_OF[args.recipe] / "prior_trial.json"
    kept = read_json(file)["pilots"] if file.is_file() else []

    def which(pilot: dict) -> tuple:  # a pilot re-run replaces its own record
        return pilot["recipe"], pilot["seed"], pilot["prior_weight"], pilot["episodes"]

    pilots = [k for k in kept if which(k) != which(record)] + [record]
    write_json(file, {"pilots": pilots, **provenance()})
    print(f"wrote {file.relative_to(REPO)}")


if __name__ == "__main__":
    main()
