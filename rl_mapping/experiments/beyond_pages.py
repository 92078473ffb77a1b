"""The beyond table's pages: results/beyond/table.md and README's paragraph (summary.md), from
results/beyond/table.json alone, and what each search buys the ensembles it searches with."""

from __future__ import annotations

from typing import Any

import numpy as np

from rl_mapping.experiments.beyond_runs import SEARCH, TIMED
from rl_mapping.experiments.study import PAPER_MARKS, TEST_SEED, best_planner, rows_markdown

ALONE = "dart_ensemble"  # the ensembles that both search rows search with
TIMED_ROW, PLAIN_ROW = "dart_ensemble_timed_search", "dart_ensemble_search"


def search_gain(rows: list[dict], name: str = PLAIN_ROW) -> dict[str, Any]:
    """What search row `name` buys the ensemble it searches with: per seed, its mean minus
    the ensemble's on the same maps (test and validation), and their mean and spread."""
    by = {r["approach"]: r for r in rows}
    searched, alone = by[name], by[ALONE]
    gains: dict[str, Any] = {}
    for which, key in (("test", "seed_means"), ("validation", "validation_seed_means")):
        seeds = np.subtract(searched[key], alone[key])
        gains[which] = {
            "seeds": seeds.tolist(),
            "mean": float(seeds.mean()),
            "std": float(seeds.std()),
        }
    return gains


def gain_line(name: str, gain: dict[str, Any]) -> str:
    return (
        f"What the {'timed ' if name == TIMED_ROW else ''}search buys the five students acting "
        "as one (its row minus theirs, same maps, per seed): "
        + "; ".join(
            f"{which} {g['mean']:+.2f} ± {g['std']:.2f} "
            f"({' / '.join(f'{x:+.2f}' for x in g['seeds'])})"
            for which, g in gain.items()
        )
        + "."
    )


def table_markdown(table: dict) -> str:
    meta, rows = table["meta"], table["rows"]
    lines = [
        f"Every approach on the same {meta['maps']} test maps (Table 1's, eval.seed "
        f"{TEST_SEED}) and {meta['maps']} validation maps (eval.seed "
        f"{meta['validation_seed']}), device {meta['device']}, git {meta['git'][:12]}, "
        f"{meta['date']}. Every learned row: {meta['seeds']} training seeds, sampling from π "
        "(greedy beside some). **Selected on the test maps:** these recipes (DART, 5 students, "
        "noise 0.1, the channels) were chosen on eval.seed 0 before the validation protocol; "
        "the validation column is the re-check. The first two rows add a search to the third's "
        "agents (`policy.search_weight`, `policy.horizon`; the first also re-times it: "
        "`policy.search_weight_final`, `policy.pull=richest`, `policy.truncate`), every "
        "setting chosen on the validation maps (results/beyond/trials.md); their training is "
        f"the third row's, {meta['train_seconds'] / 60:.1f} min in all "
        f"({'trained here' if meta.get('trained', True) else 'recorded when trained'}). "
        "The fourth row fine-tunes the third's students towards the second row's search and "
        "acts without it (expert iteration, conf/experiment/dart_search.yaml: its settings "
        "chosen on the validation maps; its training includes the students').",
        "",
        *rows_markdown(rows),
    ]
    learned = rows[0]
    timed = next(r for r in rows if r.get("time_to"))
    hand = best_planner(rows)
    gap = f"{learned['mean'] - hand['mean']:+.2f} from it on the test maps"
    if learned.get("validation_mean") is not None:
        gap += f", {learned['validation_mean'] - hand['validation_mean']:+.2f} on validation"
    lines += [
        "",
        f"Ceiling: {meta['bound']:.2f} nats (`python -m rl_mapping.policies.bound`). "
        f"Best hand-made policy without the true map: {hand['label']} {hand['mean']:.2f} "
        f"(validation {hand['validation_mean']:.2f}); the best learned agent is {gap}.",
        "",
    ]
    for name, gain in meta.get("search_gain", {}).items():
        lines += [gain_line(name, gain), ""]
    lines += [
        f"Time to score of {timed['label']} (training wall-clock until the 200-map held-out "
        "curve first reaches it, per seed): "
        + "; ".join(
            f"{name} ({PAPER_MARKS[name]:.1f}): "
            + ", ".join("never" if t is None else f"{t:.0f} s" for t in times)
            for name, times in timed["time_to"].items()
        )
        + ".",
    ]
    return "\n".join(lines) + "\n"


def summary_markdown(table: dict) -> str:
    """README's paragraph on the beyond table (a generated block: no number typed by hand)."""
    rows = table["rows"]
    by = {r["approach"]: r for r in rows}
    timed, plain, alone = by[TIMED_ROW], by[PLAIN_ROW], by[ALONE]
    expert, hand = by["dart_search_ensemble"], best_planner(rows)
    gain = table["meta"]["search_gain"]
    test_gap = timed["mean"] - hand["mean"]
    valid_gap = timed["validation_mean"] - hand["validation_mean"]
    return (
        f"Beyond both: five DART students of the carry-on sweep, acting as one, score "
        f"{alone['mean']:.1f} on Table 1's maps ({alone['validation_mean']:.1f} on validation "
        f"maps). A horizon-{SEARCH.horizon} search on their logits (`policy.search_weight="
        f"{SEARCH.search_weight:g}`, chosen on validation) adds "
        f"{gain[PLAIN_ROW]['test']['mean']:+.1f}: {plain['mean']:.1f} and "
        f"{plain['validation_mean']:.1f}, against the sweep's {hand['mean']:.1f} and "
        f"{hand['validation_mean']:.1f}. That search front-loads: it runs ahead of the sweep "
        "mid-episode and spends its lead in the last 50 steps, flying over ground it has read "
        f"(results/beyond/trials.md). Re-timed (its weight from {TIMED.search_weight:g} "
        f"at the first step to {TIMED.search_weight_final:g} at the last, its pull "
        "towards the richest unread window, the last steps planning only the moves left; chosen "
        f"on validation), the same students score {timed['mean']:.1f} and "
        f"{timed['validation_mean']:.1f} (seeds "
        f"{', '.join(f'{m:.1f}' for m in timed['seed_means'])}), {test_gap:+.1f} and "
        f"{valid_gap:+.1f} from the sweep. Fine-tuned towards the plain search (expert "
        "iteration, `+experiment=dart_search`), the five score "
        f"{expert['mean']:.1f} and {expert['validation_mean']:.1f} with no search at all "
        "(`make reproduce-table PROFILE=beyond`; [docs/findings.md](docs/findings.md)).\n\n"
        f"Reproduce a seed of the first row from its shipped weights: `{timed['evaluate']}` "
        "(add eval.seed=… for maps of your own).\n"
    )
