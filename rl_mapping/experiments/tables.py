"""Table 1's rows and page: the paper's printed figures, the labels, a learned row built from
its seeds' runs, and the markdown `make reproduce-table` writes (results/table.md).

Any runs as that page: `python -m rl_mapping.experiments.tables DIR...` finds every eval.json
under the dirs, groups runs that differ only in their seed, and prints the table
(`--out FILE` also writes it, `--json FILE` the rows)."""

from __future__ import annotations

import argparse
import json
from collections import defaultdict
from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np

from rl_mapping.config import EnvConfig
from rl_mapping.policies.evaluation import pooled, summarize
from rl_mapping.policies.registry import ORACLES
from rl_mapping.run.recipes import table
from rl_mapping.run.runs import time_to
from rl_mapping.runinfo import short_revision, write_json

# The paper's Table 1 (SPEC.md).
PAPER = {
    "resnet": (254.87, 47.26),
    "cnn": (201.20, 47.25),
    "mlp": (184.61, 75.75),
    "myopic": (251.07, 29.2),
    "random": (92.19, 23.84),
}
LABELS: dict[str, str] = table("labels")["labels"]  # conf/table/labels.yaml


def label_of(row: dict) -> str:
    """A row's label: its own (a planner's, with the options its tuning chose), else the
    approach's."""
    return row.get("label") or LABELS.get(row["approach"], row["approach"])


# Held-out returns Table 1's agents are timed to (its myopic and first-rule frontier rows).
MARKS = {"myopic": 251.0, "frontier_classic": 274.0}
MARK_NAMES = {"myopic": "myopic", "frontier_classic": "the first-rule frontier"}


def curve_line(row: dict) -> str | None:
    """One sentence on a learned row's held-out curve during training: the time to reach
    each mark per seed, and each seed's best point. None without a curve."""
    if not row.get("time_to"):
        return None
    marks = "; ".join(
        f"{MARK_NAMES[name]} ({MARKS[name]:.0f}): "
        + ", ".join("never" if t is None else f"{t / 60:.0f} min" for t in times)
        for name, times in row["time_to"].items()
    )
    best = ", ".join(f"{b:.1f}" for b in row["best_eval"])
    return (
        f"{LABELS.get(row['approach'], row['approach'])}'s held-out curve during training "
        f"(per seed): time to reach {marks}; best point {best}."
    )


def arch_row(arch: str, runs: list[dict], trained_here: bool) -> dict:
    """A learned row of Table 1 from its seeds' runs: pooled returns, the spread of the seed
    means, and the training setting (envs, rollout length, updates)."""
    stats = pooled(runs)
    window = notebook_window(runs)
    train = runs[0].get("config", {}).get("train", {})
    setting = {
        "num_envs": train.get("num_envs", 16),
        "n_steps": train.get("n_steps", 20),
        "updates": runs[0].get("updates", 0),
    }
    return {
        "approach": arch,
        **stats,
        "last100_mean": float(np.mean([r["last100_mean"] for r in runs])),
        "notebook_window_mean": window,
        "episodes_trained": runs[0]["episodes_trained"],
        **setting,
        "budget": f"{runs[0]['episodes_trained']} episodes, {setting['num_envs']} env(s), "
        f"{setting['updates']:,} updates"
        + (" (ours: lock-step)" if setting["num_envs"] > 1 else " (the paper's)")
        + ("" if trained_here else ", shipped checkpoint")
        + (f"; training episodes 12,400–12,500: {window:.2f}" if window is not None else ""),
        "run_dirs": [r["run_dir"] for r in runs],
        "train_seconds": train_seconds(runs),
        **curve(runs),
    }


def curve(runs: list[dict]) -> dict:
    """Time to each of MARKS and the best held-out point of every seed, when they have
    held-out evaluations from training (`train.eval_every`)."""
    if not all(r.get("evals") for r in runs):
        return {}
    return {
        "time_to": {
            name: [time_to(r["evals"], mark) for r in runs] for name, mark in MARKS.items()
        },
        "best_eval": [max(e["return"] for e in r["evals"]) for r in runs],
    }


def train_seconds(runs: list[dict]) -> float:
    """Training wall-clock behind `runs`: a run trained in a batch of S learners carries the
    batch's wall time, so each counts for 1/S of it (seeds trained together are not summed)."""
    return float(sum(r.get("train_seconds", 0.0) / r.get("learners_in_batch", 1) for r in runs))


def notebook_window(runs: list[dict]) -> float | None:
    """The seeds' mean of the notebook's window (learner.NOTEBOOK_WINDOW), if every run has it."""
    means = [r.get("notebook_window_mean") for r in runs]
    if not means or any(m is None for m in means):
        return None
    return float(np.mean([float(m) for m in means if m is not None]))


def fmt(x: float | None, digits: int = 2) -> str:
    return "–" if x is None or x != x else f"{x:.{digits}f}"


def by_arch_minutes(meta: dict) -> str:
    """ ": MLP 402 min, CNN-MLP 551 min" from the header's per-architecture training times."""
    by_arch = meta.get("train_minutes_by_arch") or {}
    parts = [f"{LABELS.get(a, a)} {m:.0f} min" for a, m in by_arch.items() if m > 0]
    return ": " + ", ".join(parts) if parts else ""


def table_markdown(table: dict, detail: bool = True) -> str:
    """The table's page; `detail=False`: without the second table (coverage, map accuracy,
    gaps, seconds), as the README shows it beside a link to the whole page."""
    rows, meta = table["rows"], table["meta"]
    header = meta.get("header") or (
        f"Profile **{meta['profile']}**, device {meta['device']}, this command's wall time "
        f"{meta['wall_seconds'] / 60:.1f} min (training, reused or not: "
        f"{meta.get('train_minutes', 0):.1f} min{by_arch_minutes(meta)}), "
        f"git {short_revision(meta['git'])}, "
        f"{meta['date']}. "
        f"Held-out maps: the same {meta.get('maps', 1000)} for every approach (unless the row "
        "says otherwise); "
        "learned agents sample from π."
    )
    multi = any(r.get("seeds", 1) > 1 for r in rows)
    head = [
        header,
        "",
        "| Approach | Ours: mean ± std | 95% CI | maps | "
        + ("across seeds | " if multi else "")
        + "last 100 training eps | Paper | Ours − paper | Budget |",
        "|---|---:|---:|---:|" + ("---:|" if multi else "") + "---:|---:|---:|---|",
    ]
    for r in rows:
        # The paper's figure only means something beside a run of the paper's env.
        paper = PAPER.get(r["approach"]) if r.get("paper_env", True) else None
        if r.get("not_run"):
            cells = [
                label_of(r),
                "not run",
                "",
                "",
                *([""] if multi else []),
                "",
                f"{paper[0]:.2f} ± {paper[1]:.2f}" if paper else "–",
                "",
                r["note"],
            ]
        else:
            diff = r["mean"] - paper[0] if paper else None
            seeds = (
                [f"{r['seed_mean']:.2f} ± {r['seed_std']:.2f} ({r['seeds']} seeds)"]
                if multi and "seeds" in r
                else ([""] if multi else [])
            )
            cells = [
                label_of(r),
                f"{r['mean']:.2f} ± {r['std']:.2f}",
                f"{r['ci95'][0]:.1f}–{r['ci95'][1]:.1f}",
                str(r["maps"]),
                *seeds,
                fmt(r.get("last100_mean")),
                f"{paper[0]:.2f} ± {paper[1]:.2f}" if paper else "–",
                f"{diff:+.2f}" if diff is not None else "–",
                r.get("budget", ""),
            ]
        head.append("| " + " | ".join(cells) + " |")
    verdict = table.get("verdict")
    if verdict:
        head += ["", verdict]
    curves = [line for line in map(curve_line, rows) if line]
    if curves:
        head += ["", " ".join(curves)]
    if detail:
        head += detail_markdown(rows, meta)
    else:
        head += ["", "Coverage, map accuracy, the gaps to the oracle and the ceiling, and each "
                 "row's seconds: [results/table.md](results/table.md)."]  # fmt: skip
    return "\n".join(head) + "\n"


def detail_markdown(rows: list[dict], meta: dict) -> list[str]:
    """The second table (coverage, map accuracy, the gaps to the oracle and the bound,
    evaluation and training seconds) and the ceiling's sentence."""
    bound = meta.get("bound")
    head: list[str] = []
    detail = [r for r in rows if "coverage" in r]
    oracle = next((r["mean"] for r in rows if r["approach"] in ORACLES), None)
    if detail:
        head += [
            "",
            "| Approach | coverage (cells read) | map accuracy (most likely = true) | "
            "below the oracle | below the bound | evaluation s | training s |",
            "|---|---:|---:|---:|---:|---:|---:|",
        ]
        for r in detail:
            train_s = r.get("train_seconds")
            head.append(
                f"| {label_of(r)} | {r['coverage']:.3f} | "
                f"{r['map_accuracy']:.3f} | "
                f"{fmt(oracle - r['mean'] if oracle is not None else None)} | "
                f"{fmt(bound - r['mean'] if bound is not None else None)} | "
                f"{r['seconds']:.1f} | {f'{train_s:.0f}' if train_s else '–'} |"
            )
    if bound is not None:
        head += [
            "",
            f"Ceiling: no policy can expect more than **{bound:.2f}** nats "
            "(`python -m rl_mapping.policies.bound`: at most T cells landed on, ln 2 each, and 8 "
            "readings a step spread with diminishing returns); the oracle sweep knows the "
            "true map (sensing stays noisy).",
        ]
    return head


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
    groups: dict[str, list[dict]] = defaultdict(list)
    for result in results:
        groups[group_key(result)].append(result)
    out = []
    for members in groups.values():
        returns = np.concatenate([np.asarray(m["returns"]) for m in members])
        # one mean per training seed: re-evaluations of one trained agent are not new seeds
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
        "rows": run_rows(results),
    }
    text = table_markdown(table)
    print(text)
    if args.out:
        Path(args.out).write_text(text)
    if args.json:
        write_json(args.json, table)


if __name__ == "__main__":
    main()
