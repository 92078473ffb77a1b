"""`make ablations`: the paper's A2C, one factor changed at a time, three training seeds each.

Every variant trains the MLP for the same budget (`--episodes`, default 1000 episodes) and is
evaluated on the same 1000 held-out maps as Table 1, sampling from π. The base is our
16-env lock-step setting (the quick profile's); each variant changes one key of it. Seeds of
a variant train together (`onpolicy.train_many`); finished runs are reused
(rl_mapping.run.cache).
Writes results/ablations.json, .md and .png (held-out return per variant, each seed a dot).
Nothing here changes the paper profile: it stays the paper's.
"""

from __future__ import annotations

import argparse
import time
from dataclasses import asdict, replace
from pathlib import Path
from typing import Any

from rl_mapping.config import TrainApp
from rl_mapping.experiments.tables import train_seconds
from rl_mapping.figures import plot_ablations
from rl_mapping.hardware import resolve_device
from rl_mapping.pages import Column, markdown_table, publish, table_meta
from rl_mapping.policies.evaluation import pooled
from rl_mapping.run.cache import baseline_run, batch_runs
from rl_mapping.run.recipes import recipe, table

SPEC = table("ablations")  # conf/table/ablations.yaml: the base recipe and its variants
BASE = SPEC["base"]
# name → (what changes, for the table; the change: train.py overrides of the base)
VARIANTS: dict[str, tuple[str, list[str]]] = {
    name: (v["change"], list(v["overrides"])) for name, v in SPEC["variants"].items()
}


def variant_app(name: str, episodes: int, seed: int, device: str) -> TrainApp:
    """The base recipe for `episodes` episodes with the variant's overrides."""
    app = recipe(BASE, f"train.episodes={episodes}", f"seed={seed}", *VARIANTS[name][1])
    return replace(app, device=device)


def variant_row(name: str, runs: list[dict], base_mean: float | None) -> dict[str, Any]:
    stats = pooled(runs)
    return {
        "variant": name,
        "change": VARIANTS[name][0],
        **stats,
        "vs_base": None if base_mean is None else stats["seed_mean"] - base_mean,
        "updates": runs[0]["updates"],
        "train_seconds": train_seconds(runs),  # a batch's wall time counted once
        "run_dirs": [r["run_dir"] for r in runs],
    }


def finding(row: dict, base: dict) -> str:
    """helps / hurts when every seed of one lies beyond every seed of the other."""
    if row["variant"] == "base":
        return "base"
    if row["seed_range"][0] > base["seed_range"][1]:
        return "helps"
    if row["seed_range"][1] < base["seed_range"][0]:
        return "hurts"
    return "within the seed spread"


COLUMNS = (
    Column("Variant", lambda r, ctx: r["variant"], "---"),
    Column("change", lambda r, ctx: r["change"], "---"),
    Column("mean over seeds ± std", lambda r, ctx: f"{r['seed_mean']:.1f} ± {r['seed_std']:.1f}"),
    Column("seed means", lambda r, ctx: ", ".join(f"{m:.1f}" for m in r["seed_means"]), "---"),
    Column("Δ vs base", lambda r, ctx: "–" if r["variant"] == "base" else f"{r['vs_base']:+.1f}"),
    Column("updates", lambda r, ctx: f"{r['updates']:,}"),
    Column("finding", lambda r, ctx: finding(r, ctx["base"]), "---"),
)


def train_minutes(rows: list[dict]) -> float:
    """Training wall-clock of every variant's batch, in minutes."""
    return sum(r.get("train_seconds", 0.0) for r in rows) / 60


def table_markdown(table: dict) -> str:
    meta, rows = table["meta"], table["rows"]
    base = rows[0]
    lines = [
        f"The paper's A2C (MLP), one change at a time: {meta['episodes']} training episodes "
        f"each, {meta['seeds']} training seeds, the same {meta['maps']} held-out maps, sampling "
        f"from π. Device {meta['device']}, git {meta['git'][:12]}, {meta['date']}; "
        f"`make ablations`: training {train_minutes(rows):.0f} min in all (each variant's "
        "seeds in one batch, the staggered ones one after another; cached runs are reused).",
        "",
        *markdown_table(COLUMNS, rows, {"base": base}),
    ]
    best = max(rows, key=lambda r: r["seed_mean"])
    lines += [
        "",
        f"Myopic on the same maps: {meta['myopic']:.1f}. Best variant: {best['variant']} "
        f"({best['seed_mean']:.1f}). 'helps'/'hurts': every seed beyond every seed of the base; "
        "otherwise the difference is within the spread of the seeds.",
    ]
    return "\n".join(lines) + "\n"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--episodes", type=int, default=1000)
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--variants", default=",".join(VARIANTS), help="comma-separated")
    parser.add_argument("--device", default="auto")
    parser.add_argument("--root", default="outputs/reproduce")
    parser.add_argument("--out", default="results")
    args = parser.parse_args()
    names = args.variants.split(",")
    unknown = [n for n in names if n not in VARIANTS]
    if unknown or names[0] != "base":
        raise SystemExit(
            f"--variants={args.variants!r}: start with base; choose from {list(VARIANTS)}"
        )
    start, device = time.perf_counter(), resolve_device(args.device)
    rows: list[dict[str, Any]] = []
    for name in names:
        apps = [variant_app(name, args.episodes, s, device) for s in range(args.seeds)]
        runs = batch_runs(apps, Path(args.root) / "ablations", f"abl-{name}")
        rows.append(variant_row(name, runs, rows[0]["seed_mean"] if rows else None))
    maps = rows[0]["maps"]
    myopic = baseline_run("myopic", device, Path(args.root), maps)["mean"]
    base = asdict(variant_app("base", args.episodes, 0, device))
    meta = table_meta(
        device, start, episodes=args.episodes, seeds=args.seeds, maps=maps, base=base, myopic=myopic
    )
    out = Path(args.out)
    table = {"meta": meta, "rows": rows}
    plot_ablations(rows, myopic, out / "ablations.png")
    publish(out, table, table_markdown(table), "ablations")


if __name__ == "__main__":
    from rl_mapping.run.runs import exit_codes

    with exit_codes():  # a stop by signal: one line, exit 128 + signal, checkpoints kept
        main()
