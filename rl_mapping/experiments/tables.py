"""Table 1's rows and page: the paper's printed figures, the labels, a learned row built from
its seeds' runs, and the markdown `make reproduce-table` writes (results/table.md); and the
columns of the learned-against-planners tables. Any runs as one page: rl_mapping.run.report."""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from rl_mapping.pages import Column, fmt, markdown_table, remade_note
from rl_mapping.policies.evaluation import pooled
from rl_mapping.policies.registry import ORACLES
from rl_mapping.run.recipes import LABELS, label_of, table
from rl_mapping.run.runs import time_to
from rl_mapping.runinfo import short_revision

# The paper's Table 1 (SPEC.md): (mean, std) by approach, conf/table/paper.yaml.
PAPER: dict[str, tuple[float, float]] = {
    k: (float(m), float(sd)) for k, (m, sd) in table("paper")["printed"].items()
}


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


def seconds_per_map(row: dict) -> float | None:
    """A row's evaluation seconds a test map (a learned row's: over its seeds' evaluations,
    each seed counted)."""
    if row.get("seconds") is None or not row.get("maps"):
        return None
    return row["seconds"] / (row["maps"] * row.get("seeds", 1))


def _seed_spread(r: dict, ctx: dict) -> str:
    if not r.get("seed_means"):
        return "–"
    return f"{np.mean(r['seed_means']):.2f} ({r['seed_range'][0]:.1f}–{r['seed_range'][1]:.1f})"


# The learned-against-planners tables' columns (rl, settings, beyond), by the name a table's
# spec may list them under (`columns:` in conf/table/<name>.yaml; all of them by default).
LEARNED_COLUMNS = {
    "approach": Column(
        "Approach",
        lambda r, ctx: r["label"] + (" **(selected on validation)**" if r.get("selected") else ""),
        "---",
    ),
    "signal": Column("signal", lambda r, ctx: r["signal"], "---"),
    "test": Column("test: mean ± std", lambda r, ctx: f"{r['mean']:.2f} ± {r['std']:.2f}"),
    "ci95": Column("95% CI", lambda r, ctx: f"{r['ci95'][0]:.1f}–{r['ci95'][1]:.1f}"),
    "p10": Column("10th pct", lambda r, ctx: f"{r['p10']:.1f}"),
    "seeds": Column("across seeds (min–max)", _seed_spread),
    "validation": Column("validation mean", lambda r, ctx: fmt(r.get("validation_mean"))),
    "coverage": Column("coverage", lambda r, ctx: fmt(r.get("coverage"), 3)),
    "seconds": Column("s a map", lambda r, ctx: fmt(seconds_per_map(r), 3)),
    "train_seconds": Column("training s", lambda r, ctx: training_seconds(r)),
}
FIRST = ("approach", "signal")  # every such table's first two: a row that cannot run says why


def rows_markdown(rows: list[dict], columns: Sequence[str] | None = None) -> list[str]:
    """A learned-against-planners table's rows in `columns` (names of LEARNED_COLUMNS, the
    first two `FIRST`; None: all), a planner that cannot run saying why in its own line."""
    names = list(columns or LEARNED_COLUMNS)
    unknown = [n for n in names if n not in LEARNED_COLUMNS]
    if unknown or tuple(names[:2]) != FIRST:
        raise ValueError(
            f"columns {names} are not allowed: {list(FIRST)} first, then any of "
            f"{list(LEARNED_COLUMNS)[2:]}"
        )

    def cannot_run(r: dict) -> str | None:
        if "cannot_run" not in r:
            return None
        word = "not run here" if r.get("left_out") else "cannot run"  # by choice, or refused
        return f"| {r['label']} | {r['signal']} | {word}: {r['cannot_run']} |" + "|" * (
            len(names) - 4
        )

    return markdown_table([LEARNED_COLUMNS[n] for n in names], rows, line=cannot_run)


def by_arch_minutes(meta: dict) -> str:
    """ ": MLP 402 min, CNN-MLP 551 min" from the header's per-architecture training times."""
    by_arch = meta.get("train_minutes_by_arch") or {}
    parts = [f"{LABELS.get(a, a)} {m:.0f} min" for a, m in by_arch.items() if m > 0]
    return ": " + ", ".join(parts) if parts else ""


def paper_figure(row: dict) -> tuple[float, float] | None:
    """The paper's (mean, std) of a row's approach, beside a run of the paper's env only."""
    return PAPER.get(row["approach"]) if row.get("paper_env", True) else None


def unless_not_run(cell: Callable[[dict, dict], str]) -> Callable[[dict, dict], str]:
    return lambda r, ctx: "" if r.get("not_run") else cell(r, ctx)


def _paper_diff(r: dict, ctx: dict) -> str:
    paper = paper_figure(r)
    return f"{r['mean'] - paper[0]:+.2f}" if paper else "–"


def _paper(r: dict, ctx: dict) -> str:
    paper = paper_figure(r)
    return f"{paper[0]:.2f} ± {paper[1]:.2f}" if paper else "–"


def _across_seeds(r: dict, ctx: dict) -> str:
    return (
        f"{r['seed_mean']:.2f} ± {r['seed_std']:.2f} ({r['seeds']} seeds)" if "seeds" in r else ""
    )


TABLE1_COLUMNS = {  # Table 1's page
    "approach": Column("Approach", lambda r, ctx: label_of(r), "---"),
    "mean": Column(
        "Ours: mean ± std",
        lambda r, ctx: "not run" if r.get("not_run") else f"{r['mean']:.2f} ± {r['std']:.2f}",
    ),
    "ci95": Column(
        "95% CI", unless_not_run(lambda r, ctx: f"{r['ci95'][0]:.1f}–{r['ci95'][1]:.1f}")
    ),
    "maps": Column("maps", unless_not_run(lambda r, ctx: str(r["maps"]))),
    "seeds": Column("across seeds", unless_not_run(_across_seeds)),
    "last100": Column(
        "last 100 training eps", unless_not_run(lambda r, ctx: fmt(r.get("last100_mean")))
    ),
    "paper": Column("Paper", _paper),
    "diff": Column("Ours − paper", unless_not_run(_paper_diff)),
    "budget": Column(
        "Budget", lambda r, ctx: r["note"] if r.get("not_run") else r.get("budget", ""), "---"
    ),
}
TABLE1_DETAIL = (  # its second table
    Column("Approach", lambda r, ctx: label_of(r), "---"),
    Column("coverage (cells read)", lambda r, ctx: f"{r['coverage']:.3f}"),
    Column("map accuracy (most likely = true)", lambda r, ctx: f"{r['map_accuracy']:.3f}"),
    Column("below the oracle", lambda r, ctx: fmt(below(ctx["oracle"], r))),
    Column("below the bound", lambda r, ctx: fmt(below(ctx["bound"], r))),
    Column("evaluation s", lambda r, ctx: f"{r['seconds']:.1f}"),
    Column("training s", lambda r, ctx: training_seconds(r)),
)


def training_seconds(row: dict) -> str:
    return f"{row['train_seconds']:.0f}" if row.get("train_seconds") else "–"


def below(level: float | None, row: dict) -> float | None:
    return None if level is None else level - row["mean"]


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
    columns = [c for name, c in TABLE1_COLUMNS.items() if multi or name != "seeds"]
    head = [header + remade_note(meta), "", *markdown_table(columns, rows)]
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
        head += ["", *markdown_table(TABLE1_DETAIL, detail, {"oracle": oracle, "bound": bound})]
    if bound is not None:
        head += [
            "",
            f"Ceiling: no policy can expect more than **{bound:.2f}** nats "
            "(`python -m rl_mapping.policies.bound`: at most T cells landed on, ln 2 each, and 8 "
            "readings a step spread with diminishing returns); the oracle sweep knows the "
            "true map (sensing stays noisy).",
        ]
    return head
