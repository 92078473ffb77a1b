"""The runs behind PROFILE=beyond's learned rows (rl_mapping/experiments/beyond.py builds the
table): the recipes, trained here (finished runs reused from the cache) or the shipped agents
evaluated anew, the students' ensembles, and the lever records committed with the table.
"""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path
from typing import Any

from rl_mapping.config import EnvConfig
from rl_mapping.eval_config import PolicyConfig
from rl_mapping.experiments.study import TEST_SEED
from rl_mapping.learners.acting import Searched, agent_policy
from rl_mapping.learners.loading import ENSEMBLE_FILE, load_agent, write_ensemble
from rl_mapping.policies.evaluation import evaluate
from rl_mapping.run.cache import app_run, batch_runs
from rl_mapping.run.recipes import recipe, table
from rl_mapping.run.shipping import SHIPPED, ship, shipped_run
from rl_mapping.runinfo import REPO, write_json

# The committed records of the lever rows without shipped weights (what TRAIN=0 reads).
COMMITTED = REPO / "results" / "beyond"
# DART (Laskey et al. 2017) imitation of the carry-on sweep, the recipe: conf/experiment/dart.yaml.
DART = recipe("dart")
# DAgger(horizon), the recipe until DART's: conf/experiment/dagger_horizon.yaml.
HORIZON = recipe("dagger_horizon")
# A lever: the same with the paper's two observation channels only.
TWO_CHANNELS = replace(HORIZON, env=EnvConfig())
RECIPE = DART
# The winning row: students of the recipe acting as one (nets.Ensemble, the mean of their
# logits); seed e of the row is the students of seeds eK … eK + K − 1, K = ENSEMBLE. A lever
# row: the first students in ensembles of SMALL_ENSEMBLE.
ENSEMBLE = 5
SMALL_ENSEMBLE = 3
# models/<folder>/seed<e>/ensemble.json: the shipped ensembles of each size
ENSEMBLE_FOLDERS = {ENSEMBLE: "dart_ensemble", SMALL_ENSEMBLE: "dart_ensemble3"}
# The first row (ours): each ensemble acting on its logits + search_weight × the horizon
# planner's score of each first move, `horizon` moves ahead (learners.acting.Searched); no
# training of its own. The weight and horizon were chosen on the validation maps
# (results/beyond/trials.md); `path` is each ensemble's folder.
SEARCH = PolicyConfig(
    name="checkpoint", path="models/dart_ensemble", search_weight=2.0, horizon=4, distance_cost=0.3
)
# The same ensembles with the search re-timed (ours): β from 1 at the first step to 4 at the
# last (the search greedy late, not early), the terminal pull towards the richest unread window
# rather than the nearest unread cell, and the last three steps planning only the moves left.
# Chosen on the validation maps (results/beyond/trials.md, "When the search gains").
TIMED = replace(SEARCH, search_weight=1.0, search_weight_final=4.0, pull="richest", truncate=True)
# Expert iteration (ours): each student fine-tuned by DART towards its own ensemble searching
# (SEARCH as the teacher, from the student's own weights): conf/experiment/dart_search.yaml.
# Its students and their ensembles ship in models/<EXPERT_FOLDERS>/seed<s>/.
EXPERT = recipe("dart_search")
EXPERT_FOLDERS = ("dart_search", "dart_search_ensemble")
# A lever: PPO fine-tuning of each DAgger(horizon) seed from its weights (algo.init, set
# per seed in `fine_tuned`): conf/experiment/dagger_ppo.yaml.
FINE_TUNE = recipe("dagger_ppo")

# The learned rows, in the table's order (label, records folder, signal, shipped weights, the
# search a search row acts with): conf/table/beyond.yaml.
SPEC = table("beyond")
ROWS: dict[str, dict] = SPEC["rows"]
SEARCHES = {
    name: {"timed": TIMED, "plain": SEARCH}[row["search"]]
    for name, row in ROWS.items()
    if "search" in row
}
# The validation maps of the re-check: every recipe here was chosen on the test maps (eval.seed
# 0) before the validation protocol, so `selected_on` is 0 and these maps say what moves.
VALIDATION_SEED = 1


def records_of(name: str) -> str:
    """Row `name`'s records folder under results/beyond/runs/ (its name unless the spec says)."""
    return ROWS[name].get("records", name)


def fine_tuned(runs: list[dict], device: str, root: Path) -> list[dict]:
    """FINE_TUNE from each recipe run's weights, the seeds in one batch (cached)."""
    apps = [
        replace(
            FINE_TUNE,
            seed=run["config"]["seed"],
            device=device,
            algo=replace(FINE_TUNE.algo, init=run["run_dir"]),
        )
        for run in runs
    ]
    tuned = batch_runs(apps, root, "ppo")
    for run, start in zip(tuned, runs, strict=True):
        run["train_seconds"] = run["train_seconds"] + start["train_seconds"]  # imitation too
    return tuned


def expert_app(student: dict, teacher: Path, device: str):
    """EXPERT for one student: from its weights, towards `teacher` (its ensemble) searching."""
    algo = replace(EXPERT.algo, init=student["run_dir"], teacher_path=str(teacher))
    return replace(EXPERT, seed=student["config"]["seed"], device=device, algo=algo)


def expert_students(students: list[dict], teachers: list[Path], args, device: str, root: Path):
    """Each student fine-tuned by EXPERT towards its ensemble (student s: ensemble s // K),
    trained here (cached) or, with TRAIN=0, the shipped ones' records; their training time
    includes the imitation they started from."""
    if args.train:
        runs = [
            app_run(expert_app(run, teachers[s // ENSEMBLE], device), root, f"dart-search-seed{s}")
            for s, run in enumerate(students)
        ]
    else:
        runs = member_records(len(students), EXPERT_FOLDERS[0])
    return [
        {**run, "train_seconds": run["train_seconds"] + base["train_seconds"]}
        for run, base in zip(runs, students, strict=True)
    ]


def expert_folders(args, root: Path) -> list[Path]:
    """Where each ensemble of EXPERT's students is: written here, or shipped (TRAIN=0)."""
    seeds = range(args.seeds)
    if args.train:
        return [root / f"dart-search-ensemble-seed{e}" for e in seeds]
    return [SHIPPED / EXPERT_FOLDERS[1] / f"seed{e}" for e in seeds]


def recorded_runs(folder: Path) -> list[dict]:
    """A lever's runs as committed in `folder/seed<s>/` (eval.json, its held-out curve from
    train_returns.json): what TRAIN=0 shows for the rows without shipped weights."""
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


def shipped_agents(name: str, env: EnvConfig, device: str, seeds: int) -> list[dict]:
    """The shipped agents models/<name>/seed<s>/ (s < `seeds`) evaluated anew on the 1000 maps."""
    folders = [SHIPPED / name / f"seed{s}" for s in range(seeds)]
    missing = [str(f) for f in folders if not f.is_dir()]
    if missing:
        raise SystemExit(f"no shipped agent in {missing}: train them (TRAIN=1 SHIP=1)")
    return [{**shipped_run(f, name, device, 1000, env), "shipped": True} for f in folders]


def ensemble_runs(
    students: list[dict],
    folders: list[Path],
    device: str,
    shipped: bool = False,
    size: int = ENSEMBLE,
) -> list[dict]:
    """Students eK … eK + K − 1 as ensemble e (K = `size`) in `folders[e]`, on the 1000
    held-out maps. Trained here: the folder's ensemble.json is written from the students' run
    dirs and its eval.json reused while it names the same students. `shipped` (TRAIN=0): the
    folder's own ensemble.json must name these students; it is evaluated anew."""
    runs = []
    for e, folder in enumerate(folders):
        members = students[e * size : (e + 1) * size]
        seeds = [m["config"]["seed"] for m in members]
        dirs = [Path(m["run_dir"]).resolve() for m in members]
        file, record = folder / ENSEMBLE_FILE, folder / "eval.json"
        if not shipped:
            write_ensemble(folder, dirs)
        elif (
            not file.is_file()
            or [(folder / m).resolve() for m in json.loads(file.read_text())["members"]] != dirs
        ):
            raise SystemExit(f"{file} does not name the students {dirs}: TRAIN=1 SHIP=1 ships it")
        cached = json.loads(record.read_text()) if record.is_file() and not shipped else None
        if cached is None or cached.get("members") != seeds:
            net, _, _ = load_agent(str(folder), RECIPE.env, device)
            desc = f"ensemble {e} of students {seeds}"
            cached = evaluate(
                agent_policy(net), RECIPE.env, 1000, device=device, progress=True, desc=desc
            )
            cached["members"] = seeds
            if not shipped:
                write_json(record, cached)
        runs.append(
            {
                **cached,
                "train_seconds": float(sum(m["train_seconds"] for m in members)),
                "episodes_trained": sum(m["episodes_trained"] for m in members),
                "config": {"seed": e, "members": seeds},
                "run_dir": str(folder),
                "shipped": shipped,
            }
        )
    return runs


def member_records(seeds: int, folder: str = "dart") -> list[dict]:
    """The shipped students' own records (models/<folder>/seed<s>/eval.json), for TRAIN=0's
    ensembles: their weights are read by the ensembles, their figures by the rows."""
    records = []
    for s in range(seeds):
        file = SHIPPED / folder / f"seed{s}" / "eval.json"
        if not file.is_file():
            raise SystemExit(f"no shipped student {file.parent}: train them (TRAIN=1 SHIP=1)")
        records.append(
            {**json.loads(file.read_text()), "run_dir": str(file.parent), "shipped": True}
        )
    return records


def ship_students(students: list[dict], name: str, ensembles: dict[str, list[dict]]) -> None:
    """Export students to models/<name>/seed<s>/ and each ensemble of them (an ensemble.json
    naming those, and its evaluation) to models/<folder>/seed<e>/: what TRAIN=0 evaluates."""
    import shutil

    ship(students, name)
    for target, together in ensembles.items():
        for run in together:
            folder = SHIPPED / target / f"seed{run['config']['seed']}"
            members = [SHIPPED / name / f"seed{s}" for s in run["config"]["members"]]
            write_ensemble(folder, members)
            shutil.copyfile(Path(run["run_dir"]) / "eval.json", folder / "eval.json")


def ship_recipe(students: list[dict], ensembles: dict[int, list[dict]]) -> None:
    """The recipe's students (models/dart/) and their ensembles of each size."""
    ship_students(students, "dart", {ENSEMBLE_FOLDERS[k]: e for k, e in ensembles.items()})


def profile_runs(args, device: str, root: Path, out: Path):
    """The runs behind the learned rows: trained (or reused from the cache in `root`) with
    `args.train`, else the shipped agents evaluated anew and the committed lever records in
    `out`/runs/. → (students, the first `args.seeds` students, each ensemble size's folders,
    DAgger(horizon), its two-channel and its PPO runs)."""
    seeds = range(args.seeds)
    if args.train:
        recipe, horizon = replace(RECIPE, device=device), replace(HORIZON, device=device)
        students = [
            app_run(replace(recipe, seed=s), root, f"dart-seed{s}")
            for s in range(ENSEMBLE * args.seeds)
        ]
        runs = students[: args.seeds]
        folders = {k: [root / f"dart-ensemble{k}-seed{e}" for e in seeds] for k in ENSEMBLE_FOLDERS}
        dagger = [app_run(replace(horizon, seed=s), root, f"dagger-seed{s}") for s in seeds]
        lever = replace(TWO_CHANNELS, device=device)
        two = [app_run(replace(lever, seed=s), root, f"dagger-seed{s}") for s in seeds]
        tuned = fine_tuned(dagger, device, root)
    else:
        runs = shipped_agents("dart", RECIPE.env, device, args.seeds)
        students = member_records(ENSEMBLE * args.seeds)
        folders = {
            k: [SHIPPED / f / f"seed{e}" for e in seeds] for k, f in ENSEMBLE_FOLDERS.items()
        }
        dagger = shipped_agents("dagger", HORIZON.env, device, args.seeds)
        two = recorded_runs(COMMITTED / "runs" / "two_channels")
        tuned = recorded_runs(COMMITTED / "runs" / "ppo")
    return students, runs, folders, dagger, two, tuned


def validation_result(name: str, run: dict, env: EnvConfig, device: str) -> dict | None:
    """`run` sampling from π on the 1000 validation maps (VALIDATION_SEED), cached in the
    table's records (results/beyond/runs/<row>/seed<s>/eval_validation.json), which TRAIN=0
    reads; None for a lever whose weights were not shipped and that has no record."""
    path = COMMITTED / "runs" / records_of(name) / f"seed{run['config']['seed']}"
    path = path / "eval_validation.json"
    if path.is_file():
        return json.loads(path.read_text())
    if run.get("recorded"):
        return None
    net, _, _ = load_agent(run["run_dir"], env, device)
    desc = f"{name} seed {run['config']['seed']} (validation maps)"
    result = evaluate(agent_policy(net), env, 1000, VALIDATION_SEED, device=device, desc=desc)
    write_json(path, result)
    return result


def search_policy(net, search: PolicyConfig = SEARCH) -> Searched:
    """An ensemble acting as a search row does (SEARCH: the plain one)."""
    return Searched.from_config(net, search)


# A search's settings in evaluate.py's order; the timing options (after the first three) name
# a search only where it sets them, so the plain row's records keep their name.
SEARCH_KEYS = (
    "search_weight",
    "search_weight_final",
    "horizon",
    "distance_cost",
    "pull",
    "truncate",
)


def search_settings(search: PolicyConfig) -> dict[str, Any]:
    """The settings that name a search in its records (and its evaluate.py overrides)."""
    default = PolicyConfig()
    return {
        k: getattr(search, k)
        for k in SEARCH_KEYS
        if k in ("search_weight", "horizon", "distance_cost")
        or getattr(search, k) != getattr(default, k)
    }


def search_overrides(search: PolicyConfig) -> str:
    """evaluate.py's overrides of `search`, e.g. policy.search_weight=2 policy.horizon=4 …"""

    def text(value: Any) -> str:
        if isinstance(value, bool):
            return str(value).lower()
        return f"{value:g}" if isinstance(value, float) else str(value)

    return " ".join(f"policy.{k}={text(v)}" for k, v in search_settings(search).items())


def search_result(run: dict, seed: int, device: str, name: str = "dart_ensemble_search") -> dict:
    """Ensemble `run` acting as search row `name` on the 1000 maps of eval seed `seed`, kept
    in results/beyond/runs/<row>/seed<e>/ (eval.json: the test maps; eval_validation.json;
    eval_seed<seed>.json: any other) and reused while it names the same students and search:
    an evaluation takes ~10 min a seed here, and tests/test_shipped.py replays its first maps."""
    folder = COMMITTED / "runs" / records_of(name) / f"seed{run['config']['seed']}"
    names = {TEST_SEED: "eval.json", VALIDATION_SEED: "eval_validation.json"}
    path = folder / names.get(seed, f"eval_seed{seed}.json")
    search = search_settings(SEARCHES[name])
    members = run["config"]["members"]
    if path.is_file():
        cached = json.loads(path.read_text())
        if cached.get("search") == search and cached.get("members") == members:
            return cached
    net, _, _ = load_agent(run["run_dir"], RECIPE.env, device)
    which = {TEST_SEED: "test", VALIDATION_SEED: "validation"}.get(seed, f"eval.seed {seed}")
    desc = f"ensemble {run['config']['seed']} + {name} ({which} maps)"
    policy = search_policy(net, SEARCHES[name])
    result = evaluate(policy, RECIPE.env, 1000, seed, device=device, progress=True, desc=desc)
    write_json(path, {**result, "search": search, "members": members})
    return result
