"""A trial for `train.average_last` (results/rl/README.md item 6): each seed's newest saves
averaged weight by weight, or as a logit ensemble, against its final weights, on the
validation maps. Its records are results/rl/levers/[<lever>/]averaging.json, which the rl
table's levers.md shows (rl_mapping.experiments.learned.averaging_line).

    python -m research.averaging_trial                 # the first recipe's runs (ppo_reward)
    python -m research.averaging_trial --lever envs32  # a lever's runs (conf/table/rl.yaml)

Moved here from rl_mapping/experiments/reward.py (2026-12-21, 4af2f52), where it last ran.
A seed's run is found in (or trained into) the rl table's cache, as TRAIN=1 would.
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

from rl_mapping import checkpoint
from rl_mapping.experiments.learned import AVERAGING
from rl_mapping.learners.acting import agent_policy
from rl_mapping.learners.loading import load_agent, write_ensemble
from rl_mapping.policies.evaluation import evaluate
from rl_mapping.run.cache import app_run
from rl_mapping.run.recipes import recipe, table
from rl_mapping.runinfo import REPO, write_json

# name: (saves, as an ensemble); the newest saves of a run, final.pt first
OPTIONS = {
    "final weights": (1, False),
    "last 2": (2, False),
    "last 4": (4, False),
    "last 4, logit ensemble": (4, True),
}


def compare(seeds: int = 3, root: str = "outputs/reproduce", maps: int = 1000, lever=None):
    """Each option of each seed's run of the levers' recipe (with `lever`'s overrides) on
    `maps` validation maps → {"maps", "validation_seed", "seed_means": {option: [S]}}."""
    spec = table("rl")
    name, extra = spec["levers_of"], tuple(spec["levers"][lever]) if lever else ()
    app = recipe(name)
    means: dict[str, list[float]] = {option: [] for option in OPTIONS}
    with tempfile.TemporaryDirectory() as tmp:
        for seed in range(seeds):
            run_name = f"{name}-{lever}-seed{seed}" if lever else f"{name}-seed{seed}"
            run = app_run(recipe(name, f"seed={seed}", *extra), Path(root) / "rl", run_name)
            saves = checkpoint.candidates(run["run_dir"])
            for option, (last, ensemble) in OPTIONS.items():
                files, folder = saves[:last][::-1], Path(tmp) / f"{seed}-{option}"
                if ensemble:
                    write_ensemble(folder, files)
                elif last > 1:
                    checkpoint.average(files, folder / checkpoint.CHECKPOINT_DIR / "final.pt")
                path = files[0] if last == 1 else folder
                net, _, _ = load_agent(str(path), app.env, "cpu")
                result = evaluate(agent_policy(net), app.env, maps, app.train.eval_seed)
                means[option].append(result["mean"])
                print(f"seed {seed}, {option}: {result['mean']:.2f}")
    record = {"maps": maps, "validation_seed": app.train.eval_seed, "seed_means": means}
    write_json(REPO / "results" / "rl" / "levers" / (lever or "") / AVERAGING, record)
    return record


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--lever", default=None, choices=sorted(table("rl")["levers"]))
    parser.add_argument("--root", default="outputs/reproduce")
    cli = parser.parse_args()
    compare(root=cli.root, lever=cli.lever)
