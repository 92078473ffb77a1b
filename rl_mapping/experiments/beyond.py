"""`make reproduce-table PROFILE=beyond`: a learned agent against every hand-made policy.

The recipe (ours, not the paper's): students trained by DART imitation of the carry-on sweep
(`algo=dagger algo.teacher=sweep algo.teacher_carry_on=true algo.teacher_noise=0.1`, the
teacher at the controls) with the egocentric multi-scale net (`arch=egocentric`), ENSEMBLE of
them acting as one (`nets.Ensemble`), `SEEDS` seeds of that (default 3, so 15 students). The
first row is those ensembles planning ahead: a horizon search added to their logits
(`beyond_runs.SEARCH`, `policy.search_weight`; chosen on the validation maps, no training of its
own; its evaluations kept in results/beyond/runs/dart_ensemble_search/). The recipe's
levers, each a row: the students fine-tuned towards that search (expert iteration,
`beyond_runs.EXPERT`, conf/experiment/dart_search.yaml) acting alone; three students as one;
one student alone; DAgger imitation of the receding-horizon planner (the recipe before); the
same with the paper's two channels only; and that followed by PPO fine-tuning. Every approach
is evaluated on the same 1000 held-out maps as Table 1; the planners' rows come from the same
cached baseline runs. Writes results/beyond/table.json and .md (Table 1's schema),
learning_curves.png (held-out return against training wall-clock and episodes), rollout.gif of
the best seed, and each run's records in results/beyond/runs/<row>/.

TRAIN=1 trains every learned row (finished runs reused from the cache; about 4 h here from
nothing). TRAIN=0 trains nothing: the shipped agents (models/dart, dart_ensemble*, dart_search*,
dagger) are evaluated anew on the 1000 maps, and the two lever rows without shipped weights are
read from their committed records (results/beyond/runs/two_channels, ppo). SHIP=1 (with
TRAIN=1) exports the recipe's, the fine-tuned students' and DAgger(horizon)'s weights to models/.
"""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any

import numpy as np

from rl_mapping.config import (
    EnvConfig,
)
from rl_mapping.env.render import episode_frames, save_gif
from rl_mapping.eval_config import PolicyConfig
from rl_mapping.experiments.beyond_pages import search_gain, summary_markdown, table_markdown
from rl_mapping.experiments.beyond_runs import (  # noqa: F401 (the recipes, read as beyond.<NAME> too)
    COMMITTED,
    DART,
    ENSEMBLE,
    ENSEMBLE_FOLDERS,
    EXPERT,
    EXPERT_FOLDERS,
    FINE_TUNE,
    HORIZON,
    RECIPE,
    SEARCH,
    SMALL_ENSEMBLE,
    TIMED,
    TWO_CHANNELS,
    ensemble_runs,
    expert_folders,
    expert_students,
    profile_runs,
    recorded_runs,
    ship_recipe,
    ship_students,
    shipped_agents,
)
from rl_mapping.experiments.figures import plot_beyond_curves
from rl_mapping.experiments.study import (
    PAPER_MARKS,
    PLANNERS,
    TEST_SEED,
    Study,
    evaluate_command,
    planner_row,
)
from rl_mapping.learners.acting import Searched, agent_policy
from rl_mapping.learners.loading import load_agent
from rl_mapping.policies.bound import upper_bound
from rl_mapping.policies.evaluation import evaluate, pooled
from rl_mapping.run.runs import time_to
from rl_mapping.run.shipping import keep_run_records, ship
from rl_mapping.runinfo import provenance, write_json

LABELS_OF = {
    "dart_ensemble_timed_search": f"{ENSEMBLE} DART students acting as one + a timed horizon-"
    f"{TIMED.horizon} search (weight {TIMED.search_weight:g} → {TIMED.search_weight_final:g} "
    "over the episode, richest-window pull; ours)",
    "dart_ensemble_search": f"{ENSEMBLE} DART students acting as one + a horizon-{SEARCH.horizon} "
    f"search on their logits (weight {SEARCH.search_weight:g}; ours)",
    "dart_ensemble": f"{ENSEMBLE} DART students acting as one (ours)",
    "dart_search_ensemble": f"{ENSEMBLE} DART students fine-tuned towards the second row's "
    "search (expert iteration), acting as one without it (ours)",
    "dart_ensemble3": f"{SMALL_ENSEMBLE} DART students acting as one (ours)",
    "dart": "DART(carry-on sweep) + egocentric net + failed-move, time and visited channels (ours)",
    "dagger_ppo": "DAgger(horizon) + PPO fine-tuning, 1024 episodes (ours)",
    "dagger": "DAgger(horizon) + egocentric net + failed-move and time channels (ours)",
    "dagger_two_channels": "DAgger(horizon) + egocentric net, the paper's two channels (ours)",
}
ROWS = (  # the planner rows (study.PLANNERS' names)
    "oracle_sweep",
    "sweep_carry_on",
    "sweep",
    "horizon4",
    "horizon",
    "frontier",
    "frontier_classic",
    "myopic",
    "random",
)


# Where each row's records are kept (results/beyond/runs/<folder>/seed<s>/), its signal,
# and its shipped weights (None: a lever whose weights were not shipped).
RECORDS = {
    "dart_ensemble_timed_search": "dart_ensemble_timed_search",
    "dart_ensemble_search": "dart_ensemble_search",
    "dart_ensemble": "dart_ensemble",
    "dart_search_ensemble": "dart_search_ensemble",
    "dart_ensemble3": "dart_ensemble3",
    "dart": "dart",
    "dagger": "dagger",
    "dagger_two_channels": "two_channels",
    "dagger_ppo": "ppo",
}
SIGNALS = {name: "imitation" for name in RECORDS} | {"dagger_ppo": "imitation+reward"}
SIGNALS |= dict.fromkeys(
    ("dart_ensemble_timed_search", "dart_ensemble_search", "dart_search_ensemble"),
    "imitation+search",
)
# The search rows: the recipe's ensembles searching as each PolicyConfig says.
SEARCHES = {"dart_ensemble_timed_search": TIMED, "dart_ensemble_search": SEARCH}
WEIGHTS = {name: name for name in ("dart_ensemble", "dart_ensemble3", "dart", "dagger")}
WEIGHTS["dart_search_ensemble"] = EXPERT_FOLDERS[1]
# The validation maps of the re-check: every recipe here was chosen on the test maps (eval.seed
# 0) before the validation protocol, so `selected_on` is 0 and these maps say what moves.
VALIDATION_SEED = 1
STUDY = Study(
    recipe="dart",
    label=LABELS_OF["dart_ensemble"],
    committed=COMMITTED,
    planners={name: PLANNERS[name] for name in ROWS},
    marks=PAPER_MARKS,
)


def validation_result(name: str, run: dict, env: EnvConfig, device: str) -> dict | None:
    """`run` sampling from π on the 1000 validation maps (VALIDATION_SEED), cached in the
    table's records (results/beyond/runs/<row>/seed<s>/eval_validation.json), which TRAIN=0
    reads; None for a lever whose weights were not shipped and that has no record."""
    path = COMMITTED / "runs" / RECORDS[name] / f"seed{run['config']['seed']}"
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
    folder = COMMITTED / "runs" / RECORDS[name] / f"seed{run['config']['seed']}"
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


def search_row(ensembles: list[dict], device: str, name: str = "dart_ensemble_search") -> dict:
    """A search row: the recipe's ensembles searching as SEARCHES[name] says, its settings
    chosen on the validation maps (the students' recipe, before the protocol, on the test
    maps)."""
    test = [search_result(run, TEST_SEED, device, name) for run in ensembles]
    valid = [search_result(run, VALIDATION_SEED, device, name)["mean"] for run in ensembles]
    overrides = search_overrides(SEARCHES[name])
    return {
        "approach": name,
        "label": LABELS_OF[name],
        "setting": "paper",
        "signal": SIGNALS[name],
        "selected_on": VALIDATION_SEED,  # the search's settings
        "students_selected_on": TEST_SEED,  # the DART recipe, before the protocol
        "eval_seed": TEST_SEED,
        **pooled(test),
        "validation_mean": float(np.mean(valid)),
        "validation_seed_means": valid,
        "train_seconds": float(sum(r["train_seconds"] for r in ensembles)),
        "episodes_trained": ensembles[0]["episodes_trained"],
        "budget": f"{ensembles[0]['episodes_trained']} episodes × {len(ensembles)} seeds",
        "evaluate": f"{evaluate_command('models/dart_ensemble/seed0', RECIPE.env)} {overrides}",
        "run_dirs": [r["run_dir"] for r in ensembles],
        "time_to": None,
    }


def expert_row(experts: list[dict], device: str) -> dict[str, Any]:
    """The expert-iteration row: its fine-tuning (EXPERT's lr, episodes; acting alone, not
    searching) chosen on the validation maps, on students whose recipe was chosen on test."""
    row = agent_rows(experts, device, "dart_search_ensemble", RECIPE.env, with_greedy=False)[0]
    return {**row, "selected_on": VALIDATION_SEED, "students_selected_on": TEST_SEED}


def agent_rows(
    runs: list[dict], device: str, name: str, env: EnvConfig, with_greedy: bool = True
) -> list[dict[str, Any]]:
    """A recipe's row (sampling from π, as every learned row) and, beside it, greedy (cached
    in a trained run's dir; a shipped agent's is evaluated anew each time). The sampled row
    carries its validation mean (the re-check) where the weights or a record exist."""
    label = LABELS_OF[name]
    curves = all(r.get("evals") for r in runs)  # an ensemble has no curve of its own
    rows = []
    for greedy in (False, True) if with_greedy else (False,):
        results = []
        for run in runs:
            if not greedy:
                results.append(run)
                continue
            path = Path(run["run_dir"]) / "eval_greedy.json"
            if path.is_file() and not run.get("shipped"):
                results.append(json.loads(path.read_text()))
                continue
            net, _, _ = load_agent(run["run_dir"], env, device)
            result = evaluate(agent_policy(net, greedy=True), env, 1000, device=device)
            if not run.get("shipped"):
                write_json(path, result)
            results.append(result)
        validation = [] if greedy else [validation_result(name, r, env, device) for r in runs]
        valid = [v["mean"] for v in validation if v] if all(validation) else []
        weights = WEIGHTS.get(name)
        rows.append(
            {
                "approach": f"{name}_greedy" if greedy else name,
                "label": label + (" — greedy" if greedy else ""),
                "setting": "paper",
                "signal": SIGNALS[name],
                "selected_on": TEST_SEED,  # chosen on the test maps, before the protocol
                "eval_seed": TEST_SEED,
                **pooled(results),
                "validation_mean": float(np.mean(valid)) if valid else None,
                "validation_seed_means": valid or None,
                "train_seconds": float(sum(r["train_seconds"] for r in runs)),
                "episodes_trained": runs[0]["episodes_trained"],
                "budget": f"{runs[0]['episodes_trained']} episodes × {len(runs)} seeds",
                "evaluate": evaluate_command(
                    f"models/{weights}/seed0", env, temperature=0.0 if greedy else 1.0
                )
                if weights
                else None,
                "run_dirs": [r["run_dir"] for r in runs],
                "time_to": {
                    name: [time_to(r["evals"], mark) for r in runs]
                    for name, mark in PAPER_MARKS.items()
                }
                if curves
                else None,
            }
        )
    return rows


def main(args, device: str) -> None:
    """Train the recipe and its levers for `args.seeds` seeds (cached runs reused), or with
    `args.train` 0 evaluate the shipped agents; evaluate them beside the planners, write
    results/beyond/."""
    start = time.perf_counter()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    root = Path(args.root) / "beyond"
    students, runs, folders, dagger, two, tuned = profile_runs(args, device, root, out)
    ensembles = {
        k: ensemble_runs(students, folders[k], device, shipped=not args.train, size=k)
        for k in ENSEMBLE_FOLDERS
    }
    together = ensembles[ENSEMBLE]
    expert = expert_students(students, folders[ENSEMBLE], args, device, root)
    experts = ensemble_runs(expert, expert_folders(args, root), device, shipped=not args.train)
    rows = [search_row(together, device, name) for name in SEARCHES]
    rows += agent_rows(together, device, "dart_ensemble", RECIPE.env, with_greedy=False)
    rows += [expert_row(experts, device)]
    small = ensembles[SMALL_ENSEMBLE]
    rows += agent_rows(small, device, "dart_ensemble3", RECIPE.env, with_greedy=False)
    rows += agent_rows(runs, device, "dart", RECIPE.env)
    rows += agent_rows(dagger, device, "dagger", HORIZON.env)
    rows += agent_rows(two, device, "dagger_two_channels", TWO_CHANNELS.env, with_greedy=False)
    rows += agent_rows(tuned, device, "dagger_ppo", HORIZON.env, with_greedy=False)
    for name, policy in STUDY.planners.items():
        rows.append(
            planner_row(STUDY, name, policy, EnvConfig(), device, Path(args.root), VALIDATION_SEED)
        )
    meta = {
        "profile": "beyond",
        "trained": bool(args.train),
        "maps": 1000,
        "test_seed": TEST_SEED,
        "validation_seed": VALIDATION_SEED,
        "seeds": args.seeds,
        **provenance(device),
        "bound": upper_bound(EnvConfig()),
        "train_seconds": rows[0]["train_seconds"],
        "recipe": "python train.py +experiment=dart (conf/experiment/dart.yaml)",
    }
    for name, row_runs in (("dart", runs), ("dagger", dagger)):
        keep_run_records(row_runs, out / "runs" / name)
    for size, folder in ENSEMBLE_FOLDERS.items():
        keep_run_records(ensembles[size], out / "runs" / folder, ("eval.json",))
    keep_run_records(experts, out / "runs" / EXPERT_FOLDERS[1], ("eval.json",))
    if args.train:  # the students' curves on validation maps (TRAIN=0: models/dart_search/)
        keep_run_records(expert, out / "runs" / EXPERT_FOLDERS[0], ("train_returns.json",))
    if out.resolve() != COMMITTED.resolve():  # the validation re-check travels with the table
        import shutil

        for folder in RECORDS.values():
            for record in sorted((COMMITTED / "runs" / folder).glob("seed*/eval_validation.json")):
                target = out / "runs" / folder / record.parent.name / record.name
                target.parent.mkdir(parents=True, exist_ok=True)
                shutil.copyfile(record, target)
    if args.train:  # TRAIN=0 read these records
        keep_run_records(two, out / "runs" / "two_channels")
        keep_run_records(tuned, out / "runs" / "ppo")
    if getattr(args, "ship", 0):
        ship_recipe(students, ensembles)
        ship_students(expert, EXPERT_FOLDERS[0], {EXPERT_FOLDERS[1]: experts})
        ship(dagger, "dagger")
    plot_beyond_curves(runs, rows, out / "learning_curves.png")
    best = max(together, key=lambda r: r["mean"])
    net, _, _ = load_agent(best["run_dir"], RECIPE.env, device)
    frames = episode_frames(search_policy(net, TIMED), device, env_cfg=RECIPE.env)  # the first row
    save_gif(frames[::2], out / "rollout.gif")
    meta["wall_seconds"] = time.perf_counter() - start
    meta["search_gain"] = {name: search_gain(rows, name) for name in SEARCHES}
    table = {"meta": meta, "rows": rows}
    write_json(out / "table.json", table)
    (out / "table.md").write_text(table_markdown(table))
    (out / "summary.md").write_text(summary_markdown(table))
    print(table_markdown(table))
