"""A setting's headline rows of the settings table re-made from given runs of its headline
recipe (conf/table/settings.yaml's first), by the table's own functions (study.recipe_rows,
learned.rollout, ...); every other row, and the setting's planners and older recipes, kept from
the committed table (their evaluations do not change: TRAIN=0 re-makes them the same).
A run is a run dir, or `committed` for the seed's committed records and shipped weights (its
records then gain the test-map returns they lack, eval_test*.json; none is overwritten).

    python -m research.remake_setting SETTING WHY RUN_SEED0 RUN_SEED1 RUN_SEED2 [--out DIR]
        [--jobs 2] [--planners | --planner KEY ...]

`--jobs N` evaluates the rows' test maps N processes at a time (one thread each) before the
rows are made from them (the team sweep's evaluations take 10-13 minutes each here), and the
planner rows it re-makes too.
`--planners` re-makes the setting's planner rows too, each at its tuned point (after `make
tune` chose a new one: round seven's range sweep, `policy.skip_nats`); `--planner KEY`
(repeatable) re-makes that row alone, the others kept (a planner new to the table: round
nine's handover). A setting new to the table (conf/table/settings.yaml; drones4, round eleven)
has all its rows made, its planners' too, and takes its place in the spec's order.

2026-12-24, written to re-make the maze rows when ppo_maze_prior_k3's seeds 1 and 2 were
trained again to time them (results/settings/README.md, round five), at 035cbed:
    python -m research.remake_setting maze "seeds 1 and 2 trained again, …" committed \
        outputs/train/egocentric/seed1/<run> outputs/train/egocentric/seed2/<run>
With `committed` for every seed it re-makes the committed rows from their own records
(research/tests/test_remake_setting.py).
"""

import argparse
import json
import multiprocessing
import shutil
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import torch

from rl_mapping.compose import validate
from rl_mapping.config import TrainApp
from rl_mapping.experiments import learned
from rl_mapping.experiments.study import (
    acting_choices,
    planner_row,
    recipe_rows,
    test_result,
    validation_result,
)
from rl_mapping.pages import publish, remade_records
from rl_mapping.run.cache import config_hash, run_key
from rl_mapping.run.recipes import recipe
from rl_mapping.run.shipping import SHIPPED, keep_run_records, ship
from rl_mapping.runinfo import REPO, provenance, read_json

NAME, DEVICE, MAPS = "settings", "cpu", 1000
RESULTS = REPO / "results" / NAME


def committed_run(head, seed: int, scratch: Path) -> dict:
    """A seed's run from what is committed: its records and its shipped weights."""
    folder = scratch / head.recipe / f"seed{seed}"
    if folder.exists():
        shutil.rmtree(folder)
    shutil.copytree(head.committed / "runs" / f"seed{seed}", folder)
    shutil.copytree(SHIPPED / head.recipe / f"seed{seed}" / "checkpoints", folder / "checkpoints")
    return {**json.loads((folder / "eval.json").read_text()), "run_dir": str(folder)}


def evaluate_tests(head, runs: list[dict], app: TrainApp, jobs: int, maps: int = MAPS) -> None:
    """The evaluations `recipe_rows` reads, `jobs` processes at a time, cached in each run's
    dir: first the validation maps of each way of acting it chooses among (greedy and the
    study's temperatures; π is each run's own), then the test maps of π, greedy and the
    temperature validation chose, each seed."""
    seed, context = app.train.eval_seed, multiprocessing.get_context("spawn")
    ways = (0.0, *head.temperatures)
    valid = [(head, run, app.env, seed, DEVICE, t, maps) for t in ways for run in runs]
    with ProcessPoolExecutor(jobs, context, torch.set_num_threads, (1,)) as pool:
        for result in pool.map(validation_result, *zip(*valid, strict=True)):
            print(f"validation maps: {result['mean']:.2f}", flush=True)
    _, shown = acting_choices(head, runs, app, DEVICE, maps)  # reads the cache just made
    work = [(head, run, app.env, DEVICE, t, maps) for t in shown for run in runs]
    with ProcessPoolExecutor(jobs, context, torch.set_num_threads, (1,)) as pool:
        for result in pool.map(test_result, *zip(*work, strict=True)):
            print(f"test maps: {result['mean']:.2f} over {result['episodes']}", flush=True)


def remade_planners(
    head,
    app: TrainApp,
    maps: int = MAPS,
    root: Path | None = None,
    only: tuple[str, ...] = (),
    kept: tuple[dict, ...] = (),
    jobs: int = 1,
) -> list:
    """The setting's planner rows made anew by the table's own `planner_row` on `maps` test
    maps, each at the point its validation grid chose (results/tuning/<setting>.json), the
    evaluations cached in `root` (default: where the table's and the tuning's are); with
    `only`, those keys' rows alone, the others taken from `kept` (the committed rows; one
    they lack is made too), all in the table's order; `jobs` processes at a time (one thread
    each: a four-drone planner takes ~0.5 s a map)."""
    unknown = sorted(set(only) - set(head.planners))
    if unknown:
        raise SystemExit(f"--planner {unknown}: the table's planners are {list(head.planners)}")
    validation = min(maps, learned.table(NAME).get("planner_validation_maps", maps))
    seed, root = app.train.eval_seed, root or REPO / "outputs" / "reproduce"
    committed = {r["approach"]: r for r in kept}
    made = [key for key in head.planners if not (only and key not in only and key in committed)]
    work = [
        (head, k, head.planners[k], app.env, DEVICE, root, seed, maps, validation) for k in made
    ]
    if jobs > 1:
        context = multiprocessing.get_context("spawn")
        with ProcessPoolExecutor(jobs, context, torch.set_num_threads, (1,)) as pool:
            rows = dict(zip(made, pool.map(planner_row, *zip(*work, strict=True)), strict=True))
    else:
        rows = {args[1]: planner_row(*args) for args in work}
    return [rows.get(key) or committed[key] for key in head.planners]


def placed(rows: list[dict], setting: str, made: list[dict], order: list[str]) -> list[dict]:
    """The table's `rows` with `setting`'s replaced by `made`, where its own stood, or, for a
    setting new to the table, before the first row of a setting after it in `order` (the
    spec's), else at the end."""
    later = set(order[order.index(setting) + 1 :])
    first = next(
        (i for i, r in enumerate(rows) if r["setting"] == setting or r["setting"] in later),
        len(rows),
    )
    others = [r for r in rows if r["setting"] != setting]
    return others[:first] + made + others[first:]


def remake(
    SETTING: str,
    why: str,
    given: list[str],
    OUT: Path = RESULTS,
    jobs: int = 1,
    planners_too: bool = False,
    only: tuple[str, ...] = (),
) -> dict:
    """The table with `SETTING`'s headline rows re-made from the runs `given` (seeds 0, 1, 2),
    written to `OUT` (its pages and figures; new runs also shipped and their records kept);
    with `planners_too`, its planner rows too (`remade_planners`: a planner's tuned point
    changed), or with `only` those planners' rows alone (a planner new to the table)."""
    head, *older = learned.studies(NAME)[SETTING]
    record = read_json(RESULTS / "table.json")
    kept = [r for r in record["rows"] if r["setting"] == SETTING]
    planners = [r for r in kept if r["signal"] == "hand-made"]
    if not kept:  # a setting new to the table (drones4): every planner row made too
        print(f"{SETTING} is new to the table: its planner rows are made too", flush=True)
        planners_too = True
    names = sorted((s.recipe for s in (head, *older)), key=len, reverse=True)

    def recipe_of(row: dict) -> str | None:  # the longest name it starts with: ppo_x_y, not ppo_x
        return next((n for n in names if row["approach"].startswith(n)), None)

    older_rows = [
        r for r in kept if r["signal"] != "hand-made" and recipe_of(r) in {s.recipe for s in older}
    ]
    runs = [
        committed_run(head, s, OUT / "remade_runs")
        if run_dir == "committed"
        else {**json.loads((Path(run_dir) / "eval.json").read_text()), "run_dir": run_dir}
        for s, run_dir in enumerate(given)
    ]
    new = [run for run, run_dir in zip(runs, given, strict=True) if run_dir != "committed"]
    assert [r["config"]["seed"] for r in runs] == [0, 1, 2]
    app = recipe(head.recipe, f"device={DEVICE}")
    if planners_too or only:
        planners = remade_planners(head, app, only=only, kept=tuple(planners), jobs=jobs)
    for run in runs:  # each the recipe's own run (the key the table's cache would give it)
        want = recipe(head.recipe, f"seed={run['config']['seed']}")
        assert config_hash(run_key(validate(run["config"], TrainApp))) == config_hash(run_key(want))
    head = learned.with_marks(head, planners)
    if jobs > 1:
        evaluate_tests(head, runs, app, jobs)
    rows = recipe_rows(head, runs, app, DEVICE, MAPS)
    keep_run_records(new, head.committed / "runs", learned.KEPT)
    committed = [run for run, run_dir in zip(runs, given, strict=True) if run_dir == "committed"]
    # a committed run's records gain the test returns they lacked; those they have stay as made
    keep_run_records(committed, head.committed / "runs", ("eval_test*.json",), overwrite=False)
    ship(new, head.recipe)
    runs_of = {head.recipe: runs}
    for study in older:
        runs_of[study.recipe] = learned.recipe_runs(study, 0, 3, DEVICE, Path("outputs"))
    learned.draw_setting(NAME, SETTING, head, runs_of, rows[0], planners, app.env, DEVICE, OUT)
    meta, spec = record["meta"], learned.table(NAME)
    new_setting = {  # as setting_table writes it
        "recipe": "",
        "validation_seed": app.train.eval_seed,
        "description": " ".join(spec["settings"][SETTING]["description"].split()),
    }
    known = {**meta["settings"], SETTING: meta["settings"].get(SETTING, new_setting)}
    meta["settings"] = {name: known[name] for name in spec["settings"] if name in known}
    setting_meta = meta["settings"][SETTING]
    setting_meta["recipe"] = f"python train.py +experiment={head.recipe}"  # as setting_table's
    setting_meta["marks"] = head.marks
    setting_meta["train_seconds"] = rows[0]["train_seconds"]
    setting_meta["time_to_line"] = learned.time_to_line(head, rows[0])
    meta["train_seconds"] = sum(s["train_seconds"] for s in meta["settings"].values())
    entry = {
        "setting": SETTING,
        "rows": f"the {SETTING} setting's {head.recipe} rows"
        + (" and its planners' rows" if planners_too else "")
        + (f" and its {', '.join(only)} rows" if only and not planners_too else ""),
        "why": why,
        **provenance(DEVICE),
    }
    # one a setting: a setting re-made again replaces its own record
    earlier = [e for e in remade_records(meta) if e.get("setting") != SETTING]
    meta["remade"] = [*earlier, entry]
    made = rows + older_rows + planners
    record["rows"] = placed(record["rows"], SETTING, made, list(spec["settings"]))
    publish(OUT, record, learned.table_markdown(record))
    shutil.rmtree(OUT / "remade_runs", ignore_errors=True)
    return record


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("setting")
    parser.add_argument("why", help="why the rows were re-made (the page says it)")
    parser.add_argument("runs", nargs=3, help="seeds 0, 1, 2: a run dir or `committed`")
    parser.add_argument("--out", default=str(RESULTS))
    parser.add_argument("--jobs", type=int, default=1, help="test evaluations at a time")
    parser.add_argument("--planners", action="store_true", help="re-make the planner rows too")
    parser.add_argument(
        "--planner", action="append", default=[], help="re-make this planner's row alone"
    )
    args = parser.parse_args()
    only = tuple(args.planner)
    remake(args.setting, args.why, args.runs, Path(args.out), args.jobs, args.planners, only)
