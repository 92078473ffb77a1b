"""`make reproduce-table PROFILE=beyond`: a learned agent against every hand-made policy.

The table is its spec, conf/table/beyond.yaml: the recipe (DART imitation of the carry-on
sweep), its students acting as one (`nets.Ensemble`), the searches two rows add to them
(`learners.acting.Searched`, chosen on the validation maps) and the levers, each row its agents
and how they act, all on Table 1's 1000 test maps beside the same cached planner runs. Writes
results/beyond/table.json and .md, summary.md (README's paragraph), learning_curves.png,
rollout.gif and each row's records in results/beyond/runs/<row>/. TRAIN=1 trains the recipe's
students (5 × SEEDS; cached runs reused) into the spec's ensembles (SHIP=1 exports them); every
other row, and every row with TRAIN=0, is its shipped agents evaluated anew or its records.
"""

from __future__ import annotations

import json
import shutil
import time
from dataclasses import replace
from functools import cache
from pathlib import Path
from typing import Any

import numpy as np

from rl_mapping.config import EnvConfig
from rl_mapping.env.render import episode_frames, save_gif
from rl_mapping.eval_config import PolicyConfig, search_overrides, search_settings
from rl_mapping.experiments.study import (
    PAPER_MARKS,
    PLANNERS,
    RESULTS,
    TEST_SEED,
    Study,
    planner_row,
)
from rl_mapping.experiments.tables import rows_markdown
from rl_mapping.figures import plot_beyond_curves
from rl_mapping.learners.acting import Searched, agent_policy
from rl_mapping.learners.loading import ENSEMBLE_FILE, load_agent, write_ensemble
from rl_mapping.pages import publish, remade_note, table_meta
from rl_mapping.policies.bound import upper_bound
from rl_mapping.policies.evaluation import evaluate, pooled
from rl_mapping.run.cache import app_run
from rl_mapping.run.cli import evaluate_command
from rl_mapping.run.lineage import inherited_seconds
from rl_mapping.run.planners import best_planner
from rl_mapping.run.recipes import recipe, table
from rl_mapping.run.runs import time_to
from rl_mapping.run.shipping import SHIPPED, keep_run_records, ship, shipped_run
from rl_mapping.runinfo import write_json

SPEC = table("beyond")
ROWS: dict[str, dict] = SPEC["rows"]
RECIPE = recipe(SPEC["recipe"])
ENSEMBLE: int = SPEC["ensemble"]
ENSEMBLES: dict[str, int] = SPEC["ensembles"]  # models/<name>/: the recipe's students as one
COMMITTED = RESULTS / "beyond"  # the rows' records, kept with the table
# The validation maps of the re-check: every recipe here was chosen on the test maps (eval.seed
# 0) before the validation protocol, so `selected_on` is 0 and these maps say what moves.
VALIDATION_SEED = 1
# Each search row's search (its agents' folder as the path evaluate.py loads).
SEARCHES = {
    name: PolicyConfig(
        name="checkpoint", path=f"models/{row['agents']}", **SPEC["searches"][row["search"]]
    )
    for name, row in ROWS.items()
    if "search" in row
}
TIMED_ROW, PLAIN_ROW = "dart_ensemble_timed_search", "dart_ensemble_search"
ALONE = "dart_ensemble"  # the ensembles both search rows search with
STUDY = Study(
    recipe=SPEC["recipe"],
    label=ROWS[ALONE]["label"],
    committed=COMMITTED,
    planners={name: PLANNERS[name] for name in SPEC["planners"]},
    marks=PAPER_MARKS,
)


def records_of(name: str) -> str:
    """Row `name`'s records folder under results/beyond/runs/ (its name unless the spec says)."""
    return ROWS[name].get("records", name)


@cache
def env_of(name: str) -> EnvConfig:
    """The env row `name`'s agents act in: that of the recipe they were trained by."""
    return recipe(ROWS[name].get("recipe", SPEC["recipe"])).env


def recorded_runs(folder: Path) -> list[dict]:
    """A lever's runs as committed in `folder/seed<s>/` (eval.json, its held-out curve from
    train_returns.json): what a row without shipped weights shows."""
    runs = []
    for seed_dir in sorted(folder.glob("seed*")):
        run = json.loads((seed_dir / "eval.json").read_text())
        curve = seed_dir / "train_returns.json"
        if "evals" not in run and curve.is_file():
            run["evals"] = json.loads(curve.read_text())["evals"]
        runs.append({**run, "run_dir": str(seed_dir), "recorded": True})
    if not runs:
        raise SystemExit(f"no records in {folder}: run `make reproduce-table PROFILE=beyond`")
    return runs


def ensemble_run(folder: Path, seed: int, device: str, shipped: bool) -> dict:
    """Seed `seed` of an ensemble row: the agents `folder`/ensemble.json names acting as one,
    on the 1000 test maps, with their training (each member's seconds with those of the
    weights it started from). Its evaluation is kept in `folder`/eval.json while it names the
    same members; a shipped one is evaluated anew (what TRAIN=0 checks)."""
    file = folder / ENSEMBLE_FILE
    if not file.is_file():
        raise SystemExit(f"no ensemble in {folder}: TRAIN=1 SHIP=1 ships it")
    dirs = [(folder / m).resolve() for m in json.loads(file.read_text())["members"]]
    members = [{**json.loads((d / "eval.json").read_text()), "run_dir": str(d)} for d in dirs]
    seeds = [m["config"]["seed"] for m in members]
    record = folder / "eval.json"
    cached = json.loads(record.read_text()) if record.is_file() and not shipped else None
    if cached is None or cached.get("members") != seeds:
        net, _, _ = load_agent(str(folder), RECIPE.env, device)
        desc = f"ensemble {seed} of students {seeds}"
        policy = agent_policy(net)
        cached = evaluate(policy, RECIPE.env, 1000, device=device, progress=True, desc=desc)
        cached["members"] = seeds
        if not shipped:
            write_json(record, cached)
    return {
        **cached,
        "train_seconds": float(sum(m["train_seconds"] + inherited_seconds(m) for m in members)),
        "episodes_trained": sum(m["episodes_trained"] for m in members),
        "config": {"seed": seed, "members": seeds},
        "run_dir": str(folder),
        "shipped": shipped,
    }


def trained_students(args, device: str, root: Path) -> list[dict]:
    """TRAIN=1: the recipe's ENSEMBLE × SEEDS students (finished runs reused from `root`), and
    each of the spec's ensembles of them written as root/<ensemble>-seed<e>/."""
    students = [
        app_run(replace(RECIPE, seed=s, device=device), root, f"{SPEC['recipe']}-seed{s}")
        for s in range(ENSEMBLE * args.seeds)
    ]
    for size in ENSEMBLES.values():
        for e in range(args.seeds):
            members = [Path(m["run_dir"]) for m in students[e * size : (e + 1) * size]]
            write_ensemble(root / f"{SPEC['recipe']}-ensemble{size}-seed{e}", members)
    return students


def agents_of(name: str, args, device: str, root: Path, students: list[dict]) -> list[dict]:
    """Row `name`'s agents, one a seed: the recipe's students or ensembles trained here
    (TRAIN=1), else its shipped agents evaluated anew, else its committed records."""
    row = ROWS[name]
    if "agents" not in row:
        return recorded_runs(COMMITTED / "runs" / records_of(name))
    agents, seeds = row["agents"], range(args.seeds)
    if args.train and agents == SPEC["recipe"]:
        return students[: args.seeds]
    if args.train and agents in ENSEMBLES:  # as trained_students wrote them
        folder = f"{SPEC['recipe']}-ensemble{ENSEMBLES[agents]}-seed"
        return [ensemble_run(root / f"{folder}{e}", e, device, shipped=False) for e in seeds]
    folders = [SHIPPED / agents / f"seed{s}" for s in seeds]
    missing = [str(f) for f in folders if not f.is_dir()]
    if missing:
        raise SystemExit(f"no shipped agent in {missing}: train them (TRAIN=1 SHIP=1)")
    if (folders[0] / ENSEMBLE_FILE).is_file():
        return [
            ensemble_run(f, s, device, shipped=True) for s, f in zip(seeds, folders, strict=True)
        ]
    return [
        {**shipped_run(f, agents, device, 1000, env_of(name)), "shipped": True} for f in folders
    ]


def row_result(name: str, run: dict, seed: int, device: str, greedy: bool = False) -> dict | None:
    """`run` acting as row `name` does (sampling from π, or its search; `greedy`: argmax) on
    the 1000 maps of eval seed `seed`. π's test maps are the run's own evaluation. The others
    are kept in the row's records (results/beyond/runs/<row>/seed<s>/: eval.json the test maps,
    eval_validation.json, eval_seed<seed>.json any other; a search's reused while it names the
    same students and search: ~10 min a seed here), greedy in a trained run's dir (a shipped
    agent's anew). None: a lever without shipped weights that has no such record."""
    search = search_settings(SEARCHES[name]) if name in SEARCHES else None
    if seed == TEST_SEED and not greedy and search is None:
        return run
    keep = not (greedy and run.get("shipped"))  # a shipped agent's greedy row: anew each time
    if greedy:
        path = Path(run["run_dir"]) / "eval_greedy.json"
    else:
        names = {TEST_SEED: "eval.json", VALIDATION_SEED: "eval_validation.json"}
        path = COMMITTED / "runs" / records_of(name) / f"seed{run['config']['seed']}"
        path = path / names.get(seed, f"eval_seed{seed}.json")
    members = run["config"].get("members")
    if path.is_file() and keep:
        cached = json.loads(path.read_text())
        if search is None or (cached.get("search"), cached.get("members")) == (search, members):
            return cached
    if run.get("recorded"):
        return None
    net, _, _ = load_agent(run["run_dir"], env_of(name), device)
    policy = Searched.from_config(net, SEARCHES[name]) if search else agent_policy(net, greedy)
    desc = f"{name} seed {run['config']['seed']} (eval.seed {seed}{', greedy' if greedy else ''})"
    result = evaluate(policy, env_of(name), 1000, seed, device=device, progress=True, desc=desc)
    if keep:
        write_json(path, {**result, "search": search, "members": members} if search else result)
    return result


def learned_row(name: str, runs: list[dict], device: str, greedy: bool = False) -> dict:
    """Row `name` (sampling from π, searching if a search row; `greedy`: its greedy twin) on
    the test maps pooled over its seeds, beside each seed's validation mean (the re-check,
    where its weights or a record exist; none for greedy), its training and time to score."""
    row = ROWS[name]
    found = [row_result(name, r, TEST_SEED, device, greedy) for r in runs]
    tests = [t for t in found if t is not None]
    if len(tests) < len(runs):
        raise SystemExit(f"row {name}: a seed has no test record (a lever without weights)")
    validation = [] if greedy else [row_result(name, r, VALIDATION_SEED, device) for r in runs]
    valid = [v["mean"] for v in validation if v] if all(validation) else []
    command = None
    if "agents" in row:
        folder = f"models/{row['agents']}/seed0"
        command = evaluate_command(folder, env_of(name), temperature=0.0 if greedy else 1.0)
        command += f" {search_overrides(SEARCHES[name])}" if name in SEARCHES else ""
    selected = {"selected_on": TEST_SEED}  # chosen on the test maps, before the protocol
    if row.get("selected_on", TEST_SEED) != TEST_SEED:
        selected = {"selected_on": row["selected_on"], "students_selected_on": TEST_SEED}
    curves = name not in SEARCHES and all(r.get("evals") for r in runs)
    return {
        "approach": f"{name}_greedy" if greedy else name,
        "label": row["label"] + (" — greedy" if greedy else ""),
        "setting": "paper",
        "signal": row["signal"],
        **selected,
        "eval_seed": TEST_SEED,
        **pooled(tests),
        "validation_mean": float(np.mean(valid)) if valid else None,
        "validation_seed_means": valid or None,
        "train_seconds": float(sum(r["train_seconds"] for r in runs)),
        "episodes_trained": runs[0]["episodes_trained"],
        "budget": f"{runs[0]['episodes_trained']} episodes × {len(runs)} seeds",
        "evaluate": command,
        "run_dirs": [r["run_dir"] for r in runs],
        "time_to": {
            mark: [time_to(r["evals"], level) for r in runs] for mark, level in PAPER_MARKS.items()
        }
        if curves
        else None,
    }


def keep_records(rows_runs: dict[str, list[dict]], out: Path) -> None:
    """Each row's run records (eval.json, its greedy twin's and its curve) in
    `out`/runs/<records>/seed<s>/, and the validation re-checks beside them when `out` is not
    the committed folder (the table travels with them)."""
    for name, runs in rows_runs.items():
        if name not in SEARCHES and not runs[0].get("recorded"):
            keep_run_records(runs, out / "runs" / records_of(name))
    if out.resolve() == COMMITTED.resolve():
        return
    for folder in map(records_of, ROWS):
        for record in sorted((COMMITTED / "runs" / folder).glob("seed*/*.json")):
            target = out / "runs" / folder / record.parent.name / record.name
            if not target.is_file():
                target.parent.mkdir(parents=True, exist_ok=True)
                shutil.copyfile(record, target)


def ship_recipe(students: list[dict], rows_runs: dict[str, list[dict]]) -> None:
    """SHIP=1: the recipe's students to models/<recipe>/seed<s>/ and each of its ensembles (an
    ensemble.json naming those, and its evaluation) to models/<ensemble>/seed<e>/."""
    ship(students, SPEC["recipe"])
    for name in ENSEMBLES:
        for run in rows_runs[name]:
            folder = SHIPPED / name / f"seed{run['config']['seed']}"
            members = [SHIPPED / SPEC["recipe"] / f"seed{s}" for s in run["config"]["members"]]
            write_ensemble(folder, members)
            shutil.copyfile(Path(run["run_dir"]) / "eval.json", folder / "eval.json")


def main(args, device: str) -> None:
    """Every row of the spec (the recipe's students trained with `args.train`, cached runs
    reused; else the shipped agents), beside the planners; writes results/beyond/."""
    start = time.perf_counter()
    out, root = Path(args.out), Path(args.root) / "beyond"
    out.mkdir(parents=True, exist_ok=True)
    students = trained_students(args, device, root) if args.train else []
    by_agents: dict[str, list[dict]] = {}  # rows acting with the same agents share their runs
    rows_runs = {}
    for name, row in ROWS.items():
        key = row.get("agents") or f"records:{name}"
        if key not in by_agents:
            by_agents[key] = agents_of(name, args, device, root, students)
        rows_runs[name] = by_agents[key]
    rows = []
    for name, runs in rows_runs.items():
        rows.append(learned_row(name, runs, device))
        if ROWS[name].get("greedy"):
            rows.append(learned_row(name, runs, device, greedy=True))
    for name, policy in STUDY.planners.items():
        rows.append(
            planner_row(STUDY, name, policy, EnvConfig(), device, Path(args.root), VALIDATION_SEED)
        )
    keep_records({n: r for n, r in rows_runs.items() if "agents" in ROWS[n]}, out)
    if getattr(args, "ship", 0):
        ship_recipe(students, rows_runs)
    plot_beyond_curves(rows_runs[SPEC["recipe"]], rows, out / "learning_curves.png")
    best = max(rows_runs[ALONE], key=lambda r: r["mean"])
    net, _, _ = load_agent(best["run_dir"], RECIPE.env, device)
    searcher = Searched.from_config(net, SEARCHES[TIMED_ROW])  # the first row
    save_gif(episode_frames(searcher, device, env_cfg=RECIPE.env)[::2], out / "rollout.gif")
    meta = table_meta(
        device,
        start,
        profile="beyond",
        trained=bool(args.train),
        maps=1000,
        test_seed=TEST_SEED,
        validation_seed=VALIDATION_SEED,
        seeds=args.seeds,
        bound=upper_bound(EnvConfig()),
        train_seconds=rows[0]["train_seconds"],
        recipe=f"python train.py +experiment={SPEC['recipe']} (conf/experiment/"
        f"{SPEC['recipe']}.yaml)",
        search_gain={name: search_gain(rows, name) for name in SEARCHES},
    )
    record = {"meta": meta, "rows": rows}
    (out / "summary.md").write_text(summary_markdown(record))
    publish(out, record, table_markdown(record))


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
    trained = "trained here" if meta.get("trained", True) else "recorded when trained"
    train_minutes = meta["train_seconds"] / 60
    fields = {**meta, "git": meta["git"][:12], "train_minutes": train_minutes, "trained": trained}
    lines = [
        SPEC["header"].format(**fields) + remade_note(meta),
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
    paragraph = SPEC["summary"].format(
        alone=alone,
        plain=plain,
        timed=timed,
        expert=expert,
        hand=hand,
        plain_search=SEARCHES[PLAIN_ROW],
        timed_search=SEARCHES[TIMED_ROW],
        gain={"plain": table["meta"]["search_gain"][PLAIN_ROW]},
        seeds=", ".join(f"{m:.1f}" for m in timed["seed_means"]),
        test_gap=timed["mean"] - hand["mean"],
        valid_gap=timed["validation_mean"] - hand["validation_mean"],
    )
    return (
        f"{paragraph}\n\n"
        f"Reproduce a seed of the first row from its shipped weights: `{timed['evaluate']}` "
        "(add eval.seed=… for maps of your own).\n"
    )
