"""Any runs as one page: `python -m rl_mapping.run.report DIR...` finds every eval.json under
the dirs (a Hydra multirun's, a table's cache), groups the runs that differ only in their
seed, and prints one row a group, best first (`--out FILE` also writes the page, `--json FILE`
the rows). A tool beside `make bench`: no table of the project is made here.
"""

from __future__ import annotations

import argparse
import json
from collections import defaultdict
from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np

from rl_mapping.config import EnvConfig
from rl_mapping.pages import Column, fmt, markdown_table
from rl_mapping.policies.evaluation import summarize
from rl_mapping.run.recipes import LABELS
from rl_mapping.runinfo import write_json

# Keys that do not change what a run measures (seeds are what a group spreads over).
IGNORED = {
    ("seed",),
    ("device",),
    ("train", "resume"),
    ("train", "progress"),
    ("eval", "seed"),
    ("eval", "batch_size"),
    ("eval", "device"),
    ("eval", "progress"),
}
COLUMNS = (
    Column("Approach", lambda r, ctx: r["approach"], "---"),
    Column("mean ± std", lambda r, ctx: f"{r['mean']:.2f} ± {r['std']:.2f}"),
    Column("95% CI", lambda r, ctx: f"{r['ci95'][0]:.1f}–{r['ci95'][1]:.1f}"),
    Column("maps", lambda r, ctx: str(r["maps"])),
    Column(
        "across seeds",
        lambda r, ctx: f"{r['seed_mean']:.2f} ± {r['seed_std']:.2f} ({r['seeds']} seeds)",
    ),
    Column("last 100 training eps", lambda r, ctx: fmt(r.get("last100_mean"))),
    Column("Budget", lambda r, ctx: r["budget"], "---"),
)


def collect(dirs: list[str]) -> list[dict[str, Any]]:
    """Every eval.json under `dirs`, each with its run_dir."""
    results = []
    for folder in dirs:
        for path in sorted(Path(folder).rglob("eval.json")):
            result = json.loads(path.read_text())
            result["run_dir"] = str(path.parent)
            results.append(result)
    return results


def without_ignored(config: dict) -> dict:
    config = json.loads(json.dumps(config))
    for path in IGNORED:
        node = config
        for key in path[:-1]:
            node = node.get(key, {})
        node.pop(path[-1], None)
    return config


def group_key(result: dict[str, Any]) -> str:
    """Runs that differ only in their training seed (and how they were evaluated) group
    together. A checkpoint evaluation groups by the config it was trained with."""
    config = result.get("config", {})
    if "trained_config" in result:
        trained = without_ignored(result["trained_config"])
        return json.dumps([result["policy"], trained, config.get("env")], sort_keys=True)
    config = without_ignored(config)
    config.get("policy", {}).pop("path", None)
    return json.dumps([result["policy"], config], sort_keys=True)


def training_seed(result: dict[str, Any]) -> int | None:
    """The seed the agent was trained with (None for a policy that is not trained)."""
    if "trained_config" in result:
        return result["trained_config"].get("seed")
    if "episodes_trained" in result:
        return result.get("config", {}).get("seed")
    return None


def run_label(result: dict[str, Any]) -> str:
    """The policy, with the env keys in which its evaluation differs from the paper's."""
    env = result.get("config", {}).get("env", {})
    paper = asdict(EnvConfig())
    changed = [f"{k}={v}" for k, v in env.items() if k in paper and paper[k] != v]
    name = LABELS.get(result["policy"], result["policy"])
    return name + (f" ({', '.join(changed)})" if changed else "")


def run_budget(result: dict[str, Any]) -> str:
    trained = result.get("episodes_trained")
    if trained is None and "trained_config" in result:
        trained = result["trained_config"].get("train", {}).get("episodes")
    return f"{trained} episodes" if trained else "no training"


def run_rows(results: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """One row a group of runs (`group_key`), best mean first: the returns pooled, one mean a
    training seed (re-evaluations of one trained agent are not new seeds)."""
    groups: dict[str, list[dict]] = defaultdict(list)
    for result in results:
        groups[group_key(result)].append(result)
    out = []
    for members in groups.values():
        returns = np.concatenate([np.asarray(m["returns"]) for m in members])
        by_seed: dict[Any, list[float]] = defaultdict(list)
        for i, m in enumerate(members):
            seed = training_seed(m)
            by_seed[seed if seed is not None else f"run{i}"].append(m["mean"])
        means = [float(np.mean(v)) for v in by_seed.values()]
        last100 = [m["last100_mean"] for m in members if "last100_mean" in m]
        trained = training_seed(members[0]) is not None
        out.append(
            {
                "approach": run_label(members[0]),
                **summarize(returns),
                "maps": members[0]["episodes"],
                "seeds": len(by_seed) if trained else 1,
                "evaluations": len(members),
                "seed_mean": float(np.mean(means)),
                "seed_std": float(np.std(means)),
                "last100_mean": float(np.mean(last100)) if last100 else None,
                "budget": run_budget(members[0]),
                "run_dirs": [m["run_dir"] for m in members],
            }
        )
    return sorted(out, key=lambda r: -r["mean"])


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("dirs", nargs="+")
    parser.add_argument("--out", help="also write the markdown page here")
    parser.add_argument("--json", help="also write the rows here")
    args = parser.parse_args(argv)
    results = collect(args.dirs)
    if not results:
        raise SystemExit(f"no eval.json under {args.dirs}")
    rows = run_rows(results)
    header = f"{len(results)} runs from {', '.join(args.dirs)}, one row a group of seeds."
    page = "\n".join([header, "", *markdown_table(COLUMNS, rows)]) + "\n"
    print(page)
    if args.out:
        Path(args.out).write_text(page)
    if args.json:
        write_json(args.json, {"meta": {"header": header}, "rows": rows})


if __name__ == "__main__":
    main()
