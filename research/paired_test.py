"""Each setting's selected learned row against its best non-oracle planner, paired map by map
on the test maps (eval.seed 0): the CIs of the table compare two means; pairing asks, of the
same maps, how often and by how much the agent is ahead (results/settings/paired_test.json).

The agent's returns are its committed records (<setting>/<recipe>/runs/seed<s>/eval_test<how>
.json, written when its rows were made); the planner is the table row's own (its tuned
options), evaluated on the same maps here (cached under --root, as the table caches it). No
choice is made from it: the rows were chosen on validation maps before.

    python -m research.paired_test                      # maze, range, drones2, drones4
    python -m research.paired_test --settings drones2

2026-12-24, written when the drones2 end-game row tied its sweep by +0.007 (results/settings/
README.md, round six).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from research.prior_trial import paired
from rl_mapping.eval_config import PolicyConfig
from rl_mapping.experiments import learned
from rl_mapping.run.cache import baseline_run
from rl_mapping.run.planners import best_planner, world
from rl_mapping.run.recipes import recipe
from rl_mapping.runinfo import REPO, provenance, read_json, write_json

RESULTS = REPO / "results" / "settings"


def both_ways(ours: list[float], theirs: list[float]) -> dict:
    """`paired` (mean, its standard error, maps better) and the maps worse `[M]`."""
    worse = int((np.asarray(ours) - np.asarray(theirs) < -1e-6).sum())
    return {**paired(ours, theirs), "worse_maps": worse}


def records_of(study, row: dict) -> list[Path]:
    """The committed test-map records of `row` (the head recipe's, one a seed)."""
    how = row["approach"].removeprefix(study.recipe)  # "", "_greedy", "_t0.3"
    runs = sorted((study.committed / "runs").glob("seed*"))
    return [run / f"eval_test{how}.json" for run in runs]


def setting_pairs(setting: str, table: dict, root: Path) -> dict:
    """The selected row of `setting` minus its best planner on the test maps, per seed."""
    head = learned.studies("settings")[setting][0]
    rows = [r for r in table["rows"] if r["setting"] == setting]
    chosen = next(r for r in rows if r.get("selected") and r["approach"].startswith(head.recipe))
    planner = best_planner(rows)
    maps = chosen["maps"]
    env = world(recipe(head.recipe).env)
    policy = PolicyConfig(**planner["policy_config"])
    theirs = baseline_run(policy.name, "cpu", root, maps, env=env, policy=policy)
    assert abs(theirs["mean"] - planner["mean"]) < 1e-6, "not the table's planner row"
    seeds, returns = {}, []
    for file in records_of(head, chosen):
        ours = read_json(file)
        assert ours["episodes"] == maps, f"{file}: {ours['episodes']} maps, the row has {maps}"
        seeds[file.parent.name] = both_ways(ours["returns"], theirs["returns"])
        returns.append(ours["returns"])
    # the row pools its seeds: each map's mean over them, minus the planner's (one gap a map)
    pooled = both_ways(list(np.mean(returns, axis=0)), theirs["returns"])
    return {
        "row": chosen["approach"],
        "row_mean": chosen["mean"],
        "planner": planner["approach"],
        "planner_mean": planner["mean"],
        "maps": maps,
        "seeds": seeds,
        "pooled": pooled,
    }


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--settings", nargs="+", default=["maze", "range", "drones2", "drones4"])
    parser.add_argument(
        "--root",
        default="outputs/reproduce",
        help="the evaluation cache the table and the tuning share",
    )
    args = parser.parse_args(argv)
    table = read_json(RESULTS / "table.json")
    out = RESULTS / "paired_test.json"
    record = read_json(out) if out.is_file() else {"settings": {}}
    for setting in args.settings:
        record["settings"][setting] = setting_pairs(setting, table, Path(args.root))
        got = record["settings"][setting]
        print(
            f"{setting}: {got['row']} minus {got['planner']} on {got['maps']} test maps "
            "(maps better / worse): "
            + ", ".join(
                f"{s} {p['mean']:+.3f} ± {p['sem']:.3f} ({p['better_maps']} / {p['worse_maps']})"
                for s, p in {**got["seeds"], "pooled": got["pooled"]}.items()
            )
        )
    write_json(out, {**record, **provenance()})
    print(f"wrote {out.relative_to(REPO)}")


if __name__ == "__main__":
    main()
