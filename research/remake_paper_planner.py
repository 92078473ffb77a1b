"""One planner row of the paper's tables re-made at its tuned point, every other row kept:
Table 1 (results/table.json, and its planners' per-map returns results/returns.json that
`make verify` reads), the reward table (results/rl/) and the beyond table
(results/beyond/, its summary.md). Each row is made by its table's own function (Table 1's
`reproduce.baseline_row`, the others' `study.planner_row`) from the planner's config as the
tables now run it (`planners_for("paper")`: results/tuning/paper.json), and each page by its
table's own markdown; the learned rows and their marks (the issue's, conf/table/rl.yaml) are
left as they were made. Of the figures only the beyond table's learning curves draw the planners'
levels: they are re-drawn from the committed students' curves (`beyond_curves`); Table 1's
curves draw myopic and random only, and both GIFs show learned agents. A planner the tables
did not have yet (in PLANNERS and their specs: round nine's handover) is added in its place.

    python -m research.remake_paper_planner sweep_carry_on "why"
2026-12-24, written when round seven's `policy.skip_nats` was tuned for the paper's carry-on
sweep (results/settings/README.md).
"""

from __future__ import annotations

import argparse
from dataclasses import asdict
from pathlib import Path

from rl_mapping.config import EnvConfig
from rl_mapping.experiments import beyond, learned
from rl_mapping.experiments.reproduce import baseline_row
from rl_mapping.experiments.study import planner_row
from rl_mapping.experiments.tables import table_markdown as table1_markdown
from rl_mapping.figures import plot_beyond_curves
from rl_mapping.pages import publish, remade_records
from rl_mapping.run.cache import baseline_run
from rl_mapping.run.planners import PLANNERS, planners_for
from rl_mapping.run.verify import RETURNS_FILE
from rl_mapping.runinfo import REPO, provenance, read_json, write_json

RESULTS, DEVICE, MAPS = REPO / "results", "cpu", 1000
ROOT = REPO / "outputs" / "reproduce"  # the tables' evaluation cache


def replaced(rows: list[dict], name: str, row: dict) -> list[dict]:
    """`rows` with the row of approach `name` replaced by `row`, in its place; a planner new to
    the table goes before the first planner row that follows it in PLANNERS' order."""
    if any(r["approach"] == name for r in rows):
        return [row if r["approach"] == name else r for r in rows]
    if name not in PLANNERS:
        raise SystemExit(f"no {name!r} row to re-make, and it is not a planner of {list(PLANNERS)}")
    later = list(PLANNERS)[list(PLANNERS).index(name) + 1 :]
    at = next((i for i, r in enumerate(rows) if r["approach"] in later), len(rows))
    return [*rows[:at], row, *rows[at:]]


def noted(meta: dict, name: str, why: str) -> dict:
    """The table's meta with the re-made row named (kept beside any earlier re-make)."""
    entry = {"rows": f"the {name} planner row", "why": why, **provenance(DEVICE)}
    return {**meta, "remade": [*remade_records(meta), entry]}


def table1(name: str, why: str, folder: Path) -> float:
    """Table 1: the row, the planners' per-map returns, the page."""
    policy = planners_for("paper", (name,))[name]
    record = read_json(folder / "table.json")
    maps = record["meta"]["maps"]
    result = baseline_run(policy.name, DEVICE, ROOT, maps, policy=policy)
    record["rows"] = replaced(record["rows"], name, baseline_row(name, result, policy))
    record["meta"] = noted(record["meta"], name, why)
    returns = read_json(folder / RETURNS_FILE)
    returns["returns"][name] = {
        "returns": result["returns"],
        "seconds": result["seconds"],
        "policy_config": asdict(policy),
    }
    write_json(folder / RETURNS_FILE, returns)
    publish(folder, record, table1_markdown(record))
    return result["mean"]


def studied(name: str, why: str, folder: Path, study, markdown) -> float:
    """The reward or beyond table: `study.planner_row` at the tuned point, the page."""
    policy = planners_for("paper", (name,))[name]
    record = read_json(folder / "table.json")
    meta = record["meta"]
    validation = meta.get("planner_validation_maps", meta["maps"])
    row = planner_row(
        study, name, policy, EnvConfig(), DEVICE, ROOT, meta["validation_seed"], MAPS, validation
    )
    record["rows"] = replaced(record["rows"], name, row)
    record["meta"] = noted(meta, name, why)
    publish(folder, record, markdown(record))
    return row["mean"]


def beyond_curves(folder: Path) -> Path:
    """The beyond table's learning curves re-drawn: its students' committed held-out curves
    beside the table's rows as they now are (the planners' levels). → the figure's path."""
    record = read_json(folder / "table.json")
    students = beyond.recorded_runs(folder / "runs" / beyond.records_of(beyond.SPEC["recipe"]))
    plot_beyond_curves(students, record["rows"], folder / "learning_curves.png")
    return folder / "learning_curves.png"


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("planner", help="a planner key of the paper's tables, e.g. sweep_carry_on")
    parser.add_argument("why", help="why the row was re-made (each page says it)")
    args = parser.parse_args(argv)
    name, why = args.planner, args.why
    print(f"results (Table 1): {table1(name, why, RESULTS):.2f}")
    head = learned.studies("rl")["paper"][0]
    got = studied(name, why, RESULTS / "rl", head, learned.table_markdown)
    print(f"results/rl: {got:.2f}")
    got = studied(name, why, RESULTS / "beyond", beyond.STUDY, beyond.table_markdown)
    record = read_json(RESULTS / "beyond" / "table.json")
    (RESULTS / "beyond" / "summary.md").write_text(beyond.summary_markdown(record))
    print(f"results/beyond: {got:.2f}; re-drawn {beyond_curves(RESULTS / 'beyond')}")


if __name__ == "__main__":
    main()
