"""The search row's trials (results/beyond/trials.md): the grid its setting was chosen from,
and its paired gap to the carry-on sweep.

    python -m research.search_trial grid --maps 200 --ensemble 0 4:2:1:0.1 4:2:1:0.3 …
        H:β:T:dc settings of policy.horizon, policy.search_weight, policy.temperature and
        policy.distance_cost, on the first validation maps (eval.seed 1) of
        models/dart_ensemble/seed<e> (--folder dart_search_ensemble: the expert-iteration
        row's); β = 0 is the ensemble alone (e.g. 3:0:1:0.1)
    python -m research.search_trial paired [--row dart_search_ensemble]
        a row's records (default the search row's, results/beyond/runs/dart_ensemble_search/)
        against the carry-on sweep, map for map, on the test, validation and eval.seed 12345 maps
    python -m research.search_trial outside [--row dart_search_ensemble]
        a row's shipped ensembles acting alone on eval.seed 12345 (its eval_seed12345.json)
    python -m research.search_trial record --row dart_ensemble_timed_search --ensemble E SEED …
        a search row's records of ensemble E on the maps of each eval seed (1: validation,
        0: test, 12345: a set no choice used), as `make reproduce-table PROFILE=beyond` makes
        and reuses them (beyond.row_result)
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path
from typing import Any

import numpy as np
import torch

from rl_mapping.config import EnvConfig
from rl_mapping.eval_config import PolicyConfig
from rl_mapping.experiments import beyond
from rl_mapping.experiments.beyond import COMMITTED, RECIPE, ROWS, VALIDATION_SEED, records_of
from rl_mapping.learners.acting import Searched, agent_policy
from rl_mapping.learners.loading import load_agent
from rl_mapping.policies.evaluation import evaluate
from rl_mapping.policies.registry import make_policy
from rl_mapping.runinfo import write_json

WEIGHTS = {name: row["agents"] for name, row in ROWS.items() if "agents" in row}
OUTSIDE_SEED = 12345
MAP_SETS = {
    0: "eval.json",
    VALIDATION_SEED: "eval_validation.json",
    OUTSIDE_SEED: f"eval_seed{OUTSIDE_SEED}.json",
}


def grid(maps: int, ensemble: int, settings: list[str], folder: str = "dart_ensemble") -> None:
    for setting in settings:
        if len(setting.split(":")) != 4:
            raise ValueError(f"setting {setting!r}: expected H:β:T:dc, e.g. 4:2:1:0.3")
    net, _, _ = load_agent(f"models/{folder}/seed{ensemble}", RECIPE.env, "cpu")
    for setting in settings:
        H, beta, T, dc = setting.split(":")
        if float(beta) == 0:  # the ensemble alone (no planner: ~4× faster)
            policy: Any = agent_policy(net, temperature=float(T))
        else:
            policy = Searched(net, float(beta), int(H), float(dc), temperature=float(T))
        start = time.perf_counter()
        r = evaluate(policy, RECIPE.env, maps, VALIDATION_SEED, batch_size=maps)
        p10 = np.percentile(r["returns"], 10)
        print(
            f"ensemble {ensemble} H={H} β={beta} T={T} distance cost {dc}: {r['mean']:.2f} "
            f"± {r['std']:.2f}, 10th pct {p10:.1f} ({time.perf_counter() - start:.0f} s)",
            flush=True,
        )


def outside(row: str) -> None:
    """The shipped ensembles of `row` acting alone on the 1000 maps of eval.seed 12345, a map
    set no choice used: kept beside the row's records as eval_seed12345.json."""
    for e in range(3):
        net, _, _ = load_agent(f"models/{WEIGHTS[row]}/seed{e}", RECIPE.env, "cpu")
        result = evaluate(agent_policy(net), RECIPE.env, 1000, OUTSIDE_SEED)
        write_json(
            COMMITTED / "runs" / records_of(row) / f"seed{e}" / MAP_SETS[OUTSIDE_SEED], result
        )
        print(f"{row} seed {e} on eval.seed {OUTSIDE_SEED}: {result['mean']:.2f}", flush=True)


def record(row: str, ensemble: int, seeds: list[int]) -> None:
    folder = f"models/dart_ensemble/seed{ensemble}"
    members = json.loads((Path(folder) / "eval.json").read_text())["members"]
    run = {"config": {"seed": ensemble, "members": members}, "run_dir": folder}
    for seed in seeds:
        start = time.perf_counter()
        result = beyond.row_result(row, run, seed, "cpu")
        assert result is not None  # an ensemble's: always evaluated or read
        print(
            f"{row} ensemble {ensemble} on eval.seed {seed}: {result['mean']:.2f} "
            f"({time.perf_counter() - start:.0f} s)",
            flush=True,
        )


def paired(row: str = "dart_ensemble_search") -> None:
    sweep = PolicyConfig(name="sweep", carry_on=True)
    for seed, name in MAP_SETS.items():
        base = np.array(evaluate(make_policy("sweep", sweep), EnvConfig(), 1000, seed)["returns"])
        folder = COMMITTED / "runs" / records_of(row)
        rows = [
            np.array(json.loads(f.read_text())["returns"])
            for f in sorted(folder.glob(f"seed*/{name}"))
        ]
        if not rows:
            print(f"eval.seed {seed}: no {name} records in {folder}", flush=True)
            continue
        gaps = np.concatenate([r - base for r in rows])
        half = 1.96 * gaps.std(ddof=1) / np.sqrt(len(gaps))
        ahead = np.mean(np.concatenate([r > base for r in rows]))
        p10, base_p10 = np.percentile(np.concatenate(rows), 10), np.percentile(base, 10)
        gap = gaps.mean()
        print(
            f"eval.seed {seed}: {row} {np.mean([r.mean() for r in rows]):.2f} "
            f"({len(rows)} seeds), carry-on sweep {base.mean():.2f}; paired gap {gap:+.2f} "
            f"(95% CI {gap - half:+.2f} to {gap + half:+.2f}); ahead on {ahead:.1%} of "
            f"map-seeds; 10th pct {p10:.1f} / {base_p10:.1f}",
            flush=True,
        )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    g = sub.add_parser("grid")
    g.add_argument("--maps", type=int, default=200)
    g.add_argument("--ensemble", type=int, default=0)
    g.add_argument("--folder", default="dart_ensemble", help="models/<folder>/seed<ensemble>")
    g.add_argument("settings", nargs="+", help="H:β:T:dc")
    rows = sorted(k for k in ROWS if k.startswith("dart_"))
    p = sub.add_parser("paired")
    p.add_argument("--row", default="dart_ensemble_search", choices=rows)
    r = sub.add_parser("record")
    r.add_argument("--row", default="dart_ensemble_timed_search", choices=sorted(beyond.SEARCHES))
    r.add_argument("--ensemble", type=int, default=0)
    r.add_argument("seeds", type=int, nargs="+", help="eval seeds")
    o = sub.add_parser("outside")
    o.add_argument("--row", default="dart_search_ensemble", choices=sorted(WEIGHTS))
    args = parser.parse_args()
    torch.set_num_threads(1)  # as the records were made
    with torch.no_grad():
        if args.command == "grid":
            grid(args.maps, args.ensemble, args.settings, args.folder)
        elif args.command == "record":
            record(args.row, args.ensemble, args.seeds)
        elif args.command == "outside":
            outside(args.row)
        else:
            paired(args.row)


if __name__ == "__main__":
    main()
