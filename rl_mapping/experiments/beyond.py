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

from rl_mapping.config import EnvConfig
from rl_mapping.env.render import episode_frames, save_gif
from rl_mapping.experiments.beyond_runs import (
    COMMITTED,
    ENSEMBLE,
    ENSEMBLE_FOLDERS,
    EXPERT_FOLDERS,
    HORIZON,
    RECIPE,
    ROWS,
    SEARCH,
    SEARCHES,
    SMALL_ENSEMBLE,
    SPEC,
    TIMED,
    TWO_CHANNELS,
    VALIDATION_SEED,
    ensemble_runs,
    expert_folders,
    expert_students,
    profile_runs,
    records_of,
    search_overrides,
    search_policy,
    search_result,
    ship_recipe,
    ship_students,
    validation_result,
)
from rl_mapping.experiments.study import (
    PAPER_MARKS,
    PLANNERS,
    TEST_SEED,
    Study,
    best_planner,
    evaluate_command,
    planner_row,
)
from rl_mapping.experiments.tables import rows_markdown
from rl_mapping.learners.acting import agent_policy
from rl_mapping.learners.loading import load_agent
from rl_mapping.pages import draw_levels, figure, publish, table_meta
from rl_mapping.policies.bound import upper_bound
from rl_mapping.policies.evaluation import evaluate, pooled
from rl_mapping.run.runs import time_to
from rl_mapping.run.shipping import keep_run_records, ship
from rl_mapping.runinfo import write_json

STUDY = Study(
    recipe="dart",
    label=ROWS["dart_ensemble"]["label"],
    committed=COMMITTED,
    planners={name: PLANNERS[name] for name in SPEC["planners"]},
    marks=PAPER_MARKS,
)


def search_row(ensembles: list[dict], device: str, name: str = "dart_ensemble_search") -> dict:
    """A search row: the recipe's ensembles searching as SEARCHES[name] says, its settings
    chosen on the validation maps (the students' recipe, before the protocol, on the test
    maps)."""
    test = [search_result(run, TEST_SEED, device, name) for run in ensembles]
    valid = [search_result(run, VALIDATION_SEED, device, name)["mean"] for run in ensembles]
    overrides = search_overrides(SEARCHES[name])
    return {
        "approach": name,
        "label": ROWS[name]["label"],
        "setting": "paper",
        "signal": ROWS[name]["signal"],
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
    label = ROWS[name]["label"]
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
        weights = ROWS[name].get("weights")
        rows.append(
            {
                "approach": f"{name}_greedy" if greedy else name,
                "label": label + (" — greedy" if greedy else ""),
                "setting": "paper",
                "signal": ROWS[name]["signal"],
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
    for name, row_runs in (("dart", runs), ("dagger", dagger)):
        keep_run_records(row_runs, out / "runs" / name)
    for size, folder in ENSEMBLE_FOLDERS.items():
        keep_run_records(ensembles[size], out / "runs" / folder, ("eval.json",))
    keep_run_records(experts, out / "runs" / EXPERT_FOLDERS[1], ("eval.json",))
    if args.train:  # the students' curves on validation maps (TRAIN=0: models/dart_search/)
        keep_run_records(expert, out / "runs" / EXPERT_FOLDERS[0], ("train_returns.json",))
    if out.resolve() != COMMITTED.resolve():  # the validation re-check travels with the table
        import shutil

        for folder in map(records_of, ROWS):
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
        recipe="python train.py +experiment=dart (conf/experiment/dart.yaml)",
        search_gain={name: search_gain(rows, name) for name in SEARCHES},
    )
    table = {"meta": meta, "rows": rows}
    (out / "summary.md").write_text(summary_markdown(table))
    publish(out, table, table_markdown(table))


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


def plot_beyond_curves(runs: list[dict], rows: list[dict], path: Path) -> None:
    """Each student's 200-map held-out curve against training wall-clock and episodes, with
    the ensemble's 1000-map mean (red) and every planner's (black) as levels (PROFILE=beyond)."""
    with figure(path, figsize=(10, 4), ncols=2, sharey=True) as (fig, axes):
        for i, run in enumerate(runs):
            evals = run["evals"]
            for ax, key in zip(axes, ("train_seconds", "episode"), strict=True):
                x = [e[key] / (60 if key == "train_seconds" else 1) for e in evals]
                ax.plot(x, [e["return"] for e in evals], "o-", color=f"C{i}", label=f"seed {i}")
        draw_levels(axes, [r for r in rows if r["signal"] == "hand-made" and "mean" in r])
        for r in rows:
            if r["approach"] == "dart_ensemble":
                for ax in axes:
                    ax.axhline(r["mean"], color="C3", lw=1.5, label=r["label"] + ", 1000 maps")
        axes[0].set_xlabel("training wall-clock (min, evaluations excluded)")
        axes[1].set_xlabel("training episodes")
        axes[0].set_ylabel("held-out return (200 maps, nats)")
        axes[1].legend(fontsize=6, loc="lower right")
        fig.suptitle(
            "DART students (carry-on sweep, egocentric net): held-out return during training"
        )
        for ax in axes:
            ax.grid(alpha=0.3)
