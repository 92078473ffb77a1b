"""Aggregate runs and sweeps: `python -m rl_mapping.report DIR...` finds every eval.json under
the dirs, groups runs that differ only in their seed, and prints the table in the format of
`make reproduce-table` (`--out FILE` also writes it, `--json FILE` the rows)."""

from __future__ import annotations

import argparse
import json
from collections import defaultdict
from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np

from rl_mapping.config import EnvConfig
from rl_mapping.evaluation import summarize
from rl_mapping.reproduce import table_markdown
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


def collect(dirs: list[str]) -> list[dict[str, Any]]:
    results = []
    for folder in dirs:
        for path in sorted(Path(folder).rglob("eval.json")):
            result = json.loads(path.read_text())
            result["run_dir"] = str(path.parent)
            results.append(result)
    return results


def group_key(result: dict[str, Any]) -> str:
    config = json.loads(json.dumps(result.get("config", {})))
    for path in IGNORED:
        node = config
        for key in path[:-1]:
            node = node.get(key, {})
        node.pop(path[-1], None)
    return json.dumps([result["policy"], config], sort_keys=True)


def rows(results: list[dict[str, Any]]) -> list[dict[str, Any]]:
    groups: dict[str, list[dict]] = defaultdict(list)
    for result in results:
        groups[group_key(result)].append(result)
    out = []
    for members in groups.values():
        returns = np.concatenate([np.asarray(m["returns"]) for m in members])
        means = [m["mean"] for m in members]
        trained = members[0].get("episodes_trained")
        last100 = [m["last100_mean"] for m in members if "last100_mean" in m]
        out.append(
            {
                "approach": members[0]["policy"],
                **summarize(returns),
                "maps": members[0]["episodes"],
                "seeds": len(members),
                "seed_mean": float(np.mean(means)),
                "seed_std": float(np.std(means)),
                "last100_mean": float(np.mean(last100)) if last100 else None,
                "budget": f"{trained} episodes" if trained else "no training",
                "run_dirs": [m["run_dir"] for m in members],
                "paper_env": members[0].get("config", {}).get("env") == asdict(EnvConfig()),
            }
        )
    return sorted(out, key=lambda r: -r["mean"])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("dirs", nargs="+")
    parser.add_argument("--out", help="also write the markdown table here")
    parser.add_argument("--json", help="also write the rows here")
    args = parser.parse_args()
    results = collect(args.dirs)
    if not results:
        raise SystemExit(f"no eval.json under {args.dirs}")
    table = {
        "meta": {"header": f"{len(results)} runs from {', '.join(args.dirs)}."},
        "rows": rows(results),
    }
    text = table_markdown(table)
    print(text)
    if args.out:
        Path(args.out).write_text(text)
    if args.json:
        write_json(args.json, table)


if __name__ == "__main__":
    main()
