"""A recipe's seeds against the hand-made policies on two map sets: the results layer of the
learned-against-planners tables (`learned.py`: PROFILE=rl and PROFILE=settings) and beyond's.

Honest selection: every choice of a recipe (its levers, its length, how it acts: sampled,
greedy or at a sampling temperature) is read off the validation maps of its
`train.eval_seed`; the test maps (eval.seed 0 of the setting's prior and sensor) are read once
per final row. A `Study` names the recipe, where its records are committed, the planners it
is compared with and the marks its curve is timed to; the functions below build its rows
from the runs' own records.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from rl_mapping.config import EnvConfig, TrainApp
from rl_mapping.eval_config import PolicyConfig
from rl_mapping.learners.acting import acting_options, acting_policy
from rl_mapping.learners.loading import load_agent
from rl_mapping.policies.evaluation import evaluate, pooled, summarize
from rl_mapping.run.cache import baseline_run
from rl_mapping.run.cli import evaluate_command
from rl_mapping.run.lineage import inherited_seconds, whole_curve
from rl_mapping.run.planners import PLANNERS as PLANNERS_AT_DEFAULTS
from rl_mapping.run.planners import not_run, planners_for, world
from rl_mapping.run.recipes import LABELS, table
from rl_mapping.run.runs import time_to
from rl_mapping.run.shipping import SHIPPED
from rl_mapping.runinfo import REPO, write_json

TEST_SEED = 0  # the test maps (Table 1's on the paper's prior)
# The paper env's planners on the test maps (myopic, the frontier planner, the carry-on sweep):
# the returns a learned agent's curve is timed to there (conf/table/rl.yaml).
PAPER_MARKS: dict[str, float] = table("rl")["settings"]["paper"]["marks"]
MAPS = 1000
RESULTS = REPO / "results"
# Every hand-made policy, compared on both map sets (one that cannot run in a setting says why
# in its row), at the paper env's tuned settings (results/tuning/paper.json).
PLANNERS = planners_for("paper")


@dataclass(frozen=True)
class Study:
    recipe: str  # conf/experiment/<recipe>.yaml
    label: str  # the learned row's label
    committed: Path  # results/<…>: runs/seed<s>/ records and levers/ kept with the table
    planners: dict[str, PolicyConfig]
    marks: dict[str, float] = field(default_factory=dict)  # validation returns timed to
    # Sampling temperatures tried on the validation maps beside π itself (1) and greedy (0);
    # only the best of them is read on the test maps.
    temperatures: tuple[float, ...] = ()
    setting: str = "paper"


def tenth(returns: np.ndarray) -> float:
    return float(np.percentile(returns, 10))


def _agent_eval(
    study: Study,
    run: dict,
    env: EnvConfig,
    seed: int,
    device: str,
    temperature: float,
    maps: int,
) -> dict:
    net, _, _ = load_agent(run["run_dir"], env, device)
    which = "test" if seed == TEST_SEED else "validation"
    mode = acting_options(temperature)["mode"]
    desc = f"{study.recipe} seed {run['config']['seed']} ({mode}, {which} maps)"
    policy = acting_policy(net, temperature)
    return evaluate(policy, env, maps, seed, device=device, progress=True, desc=desc)


def test_result(
    study: Study, run: dict, env: EnvConfig, device: str, temperature: float, maps: int = MAPS
) -> dict:
    """`run`'s final weights acting at `temperature` on `maps` test maps; cached in a trained
    run's dir (a shipped agent is evaluated anew each time: that is what TRAIN=0 checks)."""
    path = Path(run["run_dir"]) / f"eval_test{acting_options(temperature)['suffix']}.json"
    if path.is_file() and not run.get("shipped"):
        cached = json.loads(path.read_text())
        if cached["episodes"] == maps:
            return cached
    result = _agent_eval(study, run, env, TEST_SEED, device, temperature, maps)
    if not run.get("shipped"):
        write_json(path, result)
    return result


def validation_result(
    study: Study, run: dict, env: EnvConfig, seed: int, device: str, temperature: float, maps: int
) -> dict:
    """`run`'s final weights acting at `temperature` (≠ 1: π's own is the run's eval.json)
    on `maps` validation maps (`seed`), where how it acts is chosen. Cached in a trained
    run's dir and kept with the table's records (<committed>/runs/), which a shipped agent
    reads."""
    name = f"eval_validation{acting_options(temperature)['suffix']}.json"
    path = Path(run["run_dir"]) / name
    if run.get("shipped"):
        path = study.committed / "runs" / f"seed{run['config']['seed']}" / name
    if path.is_file():
        cached = json.loads(path.read_text())
        if cached["episodes"] == maps:
            return cached
    result = _agent_eval(study, run, env, seed, device, temperature, maps)
    if not (run.get("shipped") and path.is_file()):  # a shipped agent's records stay as made
        write_json(path, result)
    return result


def recipe_rows(
    study: Study, runs: list[dict], app: TrainApp, device: str, maps: int = MAPS
) -> list[dict]:
    """The recipe's rows: sampling from π, greedy and, of `study.temperatures`, the one with
    the highest validation mean (the others are not read on the test maps). The row with the
    highest validation mean comes first, marked `selected` (the choice made on validation
    maps); it carries every option's validation seed means (`acting_validation`)."""
    options, shown = acting_choices(study, runs, app, device, maps)
    rows = []
    for t in shown:
        tests = [test_result(study, run, app.env, device, t, maps) for run in runs]
        rows.append(recipe_row(study, runs, tests, options[t], app, t))
    best = max(rows, key=lambda r: r["validation_mean"])
    best["selected"] = True
    best["acting_validation"] = {acting_options(t)["mode"]: means for t, means in options.items()}
    return [best, *(r for r in rows if r is not best)]


def acting_choices(
    study: Study, runs: list[dict], app: TrainApp, device: str, maps: int = MAPS
) -> tuple[dict[float, list[float]], list[float]]:
    """Each way of acting's validation seed means ({temperature: means}, 1 = π, 0 = greedy)
    and the temperatures read on the test maps: π, greedy and the best of
    `study.temperatures` on validation."""
    seed = app.train.eval_seed
    options = {1.0: [r["mean"] for r in runs if r.get("eval_seed") == seed]}
    for t in (0.0, *study.temperatures):
        options[t] = [
            validation_result(study, r, app.env, seed, device, t, maps)["mean"] for r in runs
        ]
    shown = [1.0, 0.0]
    if study.temperatures:
        shown.append(max(study.temperatures, key=lambda t: float(np.mean(options[t]))))
    return options, shown


def labelled(label: str, app: TrainApp) -> str:
    """A recipe's label, saying when its agent is its last saves' mean (train.average_last)."""
    n, ours = app.train.average_last, " (ours)"
    if not n:
        return label
    mark = ours if label.endswith(ours) else ""
    return f"{label.removesuffix(ours)}, its last {n} saves averaged{mark}"


def recipe_row(
    study: Study,
    runs: list[dict],
    tests: list[dict],
    validation: list[float],
    app: TrainApp,
    temperature: float,
) -> dict:
    """A recipe's row: test maps pooled over the seeds (and each seed's mean), the
    validation maps beside them (`validation`: each seed's mean), the training time and time
    to score."""
    folder, how = f"models/{study.recipe}/seed0", acting_options(temperature)
    return {
        "approach": study.recipe + how["suffix"],
        "label": labelled(study.label, app) + ("" if temperature == 1 else f" — {how['mode']}"),
        "setting": study.setting,
        "signal": "reward+prior" if getattr(app.algo, "prior", None) else "reward",
        "selected_on": app.train.eval_seed,
        "eval_seed": TEST_SEED,
        **pooled(tests),
        "validation_mean": float(np.mean(validation)),
        "validation_seed_means": validation,
        "train_seconds": float(sum(r["train_seconds"] + inherited_seconds(r) for r in runs)),
        "episodes_trained": runs[0]["episodes_trained"],
        "time_to": {
            name: [time_to(whole_curve(r, with_start=True), mark) for r in runs]
            for name, mark in study.marks.items()
        },
        "temperature": temperature,
        "evaluate": evaluate_command(folder, app.env, temperature=temperature),
        "run_dirs": [r["run_dir"] for r in runs],
    }


def planner_row(
    study: Study,
    name: str,
    policy: PolicyConfig,
    env: EnvConfig,
    device: str,
    root: Path,
    validation_seed: int,
    maps: int = MAPS,
    validation_maps: int | None = None,
) -> dict:
    """A hand-made policy on `maps` test maps and on `validation_maps` (default `maps`)
    validation maps, both cached. One that cannot run in `env` (a planner built for the local
    sensor) is a row that says why."""
    from rl_mapping.policies.registry import ORACLES

    label = LABELS.get(name, name) + (" (oracle)" if policy.name in ORACLES else "")
    label += tuned_note(name, policy)
    row: dict[str, Any] = {
        "approach": name,
        "label": label,
        "setting": study.setting,
        "signal": "hand-made",
        "eval_seed": TEST_SEED,
    }
    why_not = not_run(study.setting).get(name)
    if why_not is not None:  # left out by the setting's spec: the reason is the row
        return {**row, "cannot_run": why_not, "left_out": True}
    env = world(env)
    try:
        test = baseline_run(policy.name, device, root, maps, env=env, policy=policy)
    except ValueError as err:  # refused for this env: the reason is the row
        return {**row, "cannot_run": str(err)}
    valid = baseline_run(
        policy.name,
        device,
        root,
        validation_maps or maps,
        env=env,
        policy=policy,
        seed=validation_seed,
    )
    returns = np.asarray(test["returns"])
    return {
        **row,
        **summarize(returns),
        "p10": tenth(returns),
        "maps": maps,
        "validation_mean": valid["mean"],
        "validation_maps": valid["episodes"],
        "coverage": test["coverage"],
        "seconds": test["seconds"],
        "policy_config": asdict(policy),
    }


def shipped_runs(study: Study, seeds: int) -> list[dict]:
    """models/<recipe>/seed<s>/: the training record (validation result and curve) of each
    shipped agent, for TRAIN=0 (its test maps are evaluated anew)."""
    runs = []
    for s in range(seeds):
        folder = SHIPPED / study.recipe / f"seed{s}"
        record = folder / "eval.json"
        if not record.is_file():
            raise SystemExit(f"no shipped agent in {folder}: train it (TRAIN=1 SHIP=1)")
        runs.append({**json.loads(record.read_text()), "run_dir": str(folder), "shipped": True})
    return runs


def tuned_note(name: str, policy: PolicyConfig) -> str:
    """ " [distance_cost=0.02]": the options a row runs that differ from its planner's
    defaults (planners.PLANNERS), i.e. those its setting's validation grid chose."""
    base = asdict(PLANNERS_AT_DEFAULTS.get(name, PolicyConfig(name=policy.name)))
    changed = {k: v for k, v in asdict(policy).items() if base.get(k) != v}
    return " [" + ", ".join(f"{k}={v}" for k, v in changed.items()) + "]" if changed else ""
