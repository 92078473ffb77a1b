"""`make reproduce-table PROFILE=beyond`: a learned agent against every hand-made policy.

The recipe (ours, not the paper's): students trained by DART imitation of the carry-on sweep
(`algo=dagger algo.teacher=sweep algo.teacher_carry_on=true algo.teacher_noise=0.1`, the
teacher at the controls) with the egocentric multi-scale net (`arch=egocentric`), ENSEMBLE of
them acting as one (`nets.Ensemble`), `SEEDS` seeds of that (default 3, so 15 students). Its
levers, each a row: three students acting as one; one student alone; DAgger imitation of the
receding-horizon planner (the recipe before); the same with the paper's two channels only; and
that followed by PPO fine-tuning. Every approach is evaluated on the same 1000 held-out maps
as Table 1; the planners' rows come from the same cached baseline runs. Writes
results/beyond/table.json and .md (Table 1's schema), learning_curves.png (held-out return
against training wall-clock and episodes), rollout.gif of the best seed, and each run's
records in results/beyond/runs/<row>/.

TRAIN=1 trains every learned row (finished runs reused from the cache; about 3.5 h here from
nothing). TRAIN=0 trains nothing: the shipped agents (models/dart, dart_ensemble*, dagger) are
evaluated anew on the 1000 maps, and the two lever rows without shipped weights are read from
their committed records (results/beyond/runs/two_channels, ppo). SHIP=1 (with TRAIN=1) exports
the recipe's and DAgger(horizon)'s weights to models/.
"""

from __future__ import annotations

import json
import time
from dataclasses import replace
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

import numpy as np

from rl_mapping.acting import agent_policy
from rl_mapping.bound import upper_bound
from rl_mapping.cache import app_run, baseline_run, batch_runs
from rl_mapping.config import (
    AlgoConfig,
    EnvConfig,
    PolicyConfig,
    TrainConfig,
)
from rl_mapping.evaluation import ENSEMBLE_FILE, evaluate, load_agent, summarize, write_ensemble
from rl_mapping.experiments import recipe
from rl_mapping.render import episode_frames, save_gif
from rl_mapping.runinfo import cpu_name, git_revision, write_json
from rl_mapping.shipping import SHIPPED, keep_run_records, ship, shipped_run
from rl_mapping.tables import LABELS, MARKS, time_to

# The committed records of the lever rows without shipped weights (what TRAIN=0 reads).
COMMITTED = Path(__file__).resolve().parent.parent / "results" / "beyond"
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
# A lever: PPO fine-tuning of each DAgger(horizon) seed (its weights via algo.init), the
# critic warmed up first; 1024 episodes of 32 envs, 60-step rollouts (an update ends every
# episode).
FINE_TUNE = replace(
    HORIZON,
    train=TrainConfig(
        episodes=1024,
        num_envs=32,
        n_steps=60,
        lr=1e-4,
        lr_decay_every=10**9,
        max_grad_norm=0.5,
        value_coef=0.5,
        reward_scale=0.1,
        eval_every=256,
        eval_maps=200,
    ),
    algo=AlgoConfig(name="ppo", warmup_updates=50),
)
LABELS_OF = {
    "dart_ensemble": f"{ENSEMBLE} DART students acting as one (ours)",
    "dart_ensemble3": f"{SMALL_ENSEMBLE} DART students acting as one (ours)",
    "dart": "DART(carry-on sweep) + egocentric net + failed-move, time and visited channels (ours)",
    "dagger_ppo": "DAgger(horizon) + PPO fine-tuning, 1024 episodes (ours)",
    "dagger": "DAgger(horizon) + egocentric net + failed-move and time channels (ours)",
    "dagger_two_channels": "DAgger(horizon) + egocentric net, the paper's two channels (ours)",
}
ROWS = (
    "oracle_sweep",
    "sweep_carry_on",
    "sweep",
    "horizon",
    "frontier",
    "frontier_classic",
    "myopic",
    "random",
)
# Planner rows that are a registered policy with options (the others: its defaults).
CONFIGURED = {"sweep_carry_on": PolicyConfig(name="sweep", carry_on=True)}


def learned_rows(
    runs: list[dict], device: str, name: str, env: EnvConfig, with_greedy: bool = True
) -> list[dict[str, Any]]:
    """A recipe's row (sampling from π, as every learned row) and, beside it, greedy (cached
    in a trained run's dir; a shipped agent's is evaluated anew each time)."""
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
        returns = np.concatenate([np.asarray(r["returns"]) for r in results])
        seed_means = [r["mean"] for r in results]
        rows.append(
            {
                "approach": f"{name}_greedy" if greedy else name,
                "label": label + (" — greedy" if greedy else ""),
                **summarize(returns),
                "maps": results[0]["episodes"],
                "seeds": len(results),
                "seed_means": seed_means,
                "seed_mean": float(np.mean(seed_means)),
                "seed_std": float(np.std(seed_means)),
                "seed_range": [float(min(seed_means)), float(max(seed_means))],
                "coverage": float(np.mean([r["coverage"] for r in results])),
                "map_accuracy": float(np.mean([r["map_accuracy"] for r in results])),
                "seconds": float(sum(r["seconds"] for r in results)),
                "train_seconds": float(sum(r["train_seconds"] for r in runs)),
                "episodes_trained": runs[0]["episodes_trained"],
                "budget": f"{runs[0]['episodes_trained']} episodes × {len(runs)} seeds",
                "run_dirs": [r["run_dir"] for r in runs],
                "time_to": {
                    name: [time_to(r["evals"], mark) for r in runs] for name, mark in MARKS.items()
                }
                if curves
                else None,
            }
        )
    return rows


def table_markdown(table: dict) -> str:
    meta, rows = table["meta"], table["rows"]
    lines = [
        f"Every approach on the same {meta['maps']} held-out maps (Table 1's), device "
        f"{meta['device']}, git {meta['git'][:12]}, {meta['date']}. Every learned row: "
        f"{meta['seeds']} training seeds, sampling from π (greedy beside some); the first "
        f"row's training took {meta['train_seconds'] / 60:.1f} min in all "
        f"({'trained here' if meta.get('trained', True) else 'recorded when trained'}).",
        "",
        "| Approach | mean ± std | 95% CI | across seeds (min–max) | coverage | "
        "below the bound | training s |",
        "|---|---:|---:|---:|---:|---:|---:|",
    ]
    for r in rows:
        seeds = (
            f"{r['seed_mean']:.2f} ({r['seed_range'][0]:.1f}–{r['seed_range'][1]:.1f})"
            if "seeds" in r
            else "–"
        )
        train_s = f"{r['train_seconds']:.0f}" if r.get("train_seconds") else "–"
        lines.append(
            f"| {r['label']} | {r['mean']:.2f} ± {r['std']:.2f} | "
            f"{r['ci95'][0]:.1f}–{r['ci95'][1]:.1f} | {seeds} | {r['coverage']:.3f} | "
            f"{meta['bound'] - r['mean']:.1f} | {train_s} |"
        )
    learned = rows[0]
    timed = next(r for r in rows if r.get("time_to"))
    hand = max((r for r in rows if r["approach"] in ROWS[1:]), key=lambda r: r["mean"])
    lines += [
        "",
        f"Ceiling: {meta['bound']:.2f} nats (`python -m rl_mapping.bound`). Best hand-made "
        f"policy without the true map: {hand['label']} {hand['mean']:.2f}; the learned agent "
        f"is {learned['mean'] - hand['mean']:+.2f} from it.",
        "",
        f"Time to score of {timed['label']} (training wall-clock until the 200-map held-out "
        "curve first reaches it, per seed): "
        + "; ".join(
            f"{name} ({MARKS[name]:.0f}): "
            + ", ".join("never" if t is None else f"{t:.0f} s" for t in times)
            for name, times in timed["time_to"].items()
        )
        + ".",
    ]
    return "\n".join(lines) + "\n"


def plot_curves(runs: list[dict], rows: list[dict], path: Path) -> None:
    """Each student's 200-map held-out curve against training wall-clock and episodes, with
    the ensemble's 1000-map mean (red) and every planner's (black) as levels."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(10, 4), sharey=True)
    for i, run in enumerate(runs):
        evals = run["evals"]
        for ax, key in zip(axes, ("train_seconds", "episode"), strict=True):
            x = [e[key] / (60 if key == "train_seconds" else 1) for e in evals]
            ax.plot(x, [e["return"] for e in evals], "o-", color=f"C{i}", label=f"seed {i}")
    styles = ("-", "--", "-.", ":", (0, (1, 3)), (0, (5, 5)), (0, (3, 1, 1, 1)), "-")
    for r, style in zip([r for r in rows if r["approach"] in ROWS], styles, strict=False):
        for ax in axes:
            ax.axhline(r["mean"], color="k", ls=style, lw=0.8, label=r["label"])
    for r in rows:
        if r["approach"] == "dart_ensemble":
            for ax in axes:
                ax.axhline(r["mean"], color="C3", lw=1.5, label=r["label"] + ", 1000 maps")
    axes[0].set_xlabel("training wall-clock (min, evaluations excluded)")
    axes[1].set_xlabel("training episodes")
    axes[0].set_ylabel("held-out return (200 maps, nats)")
    axes[1].legend(fontsize=6, loc="lower right")
    fig.suptitle("DART students (carry-on sweep, egocentric net): held-out return during training")
    for ax in axes:
        ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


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


def recorded_runs(folder: Path) -> list[dict]:
    """A lever's runs as committed in `folder/seed<s>/` (eval.json, its held-out curve from
    train_returns.json): what TRAIN=0 shows for the rows without shipped weights."""
    runs = []
    for seed_dir in sorted(folder.glob("seed*")):
        run = json.loads((seed_dir / "eval.json").read_text())
        curve = seed_dir / "train_returns.json"
        if "evals" not in run and curve.is_file():
            run["evals"] = json.loads(curve.read_text())["evals"]
        runs.append({**run, "run_dir": str(seed_dir)})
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


def member_records(seeds: int) -> list[dict]:
    """The shipped students' own records (models/dart/seed<s>/eval.json), for TRAIN=0's
    ensembles: their weights are read by the ensembles, their figures by the rows."""
    records = []
    for s in range(seeds):
        file = SHIPPED / "dart" / f"seed{s}" / "eval.json"
        if not file.is_file():
            raise SystemExit(f"no shipped student {file.parent}: train them (TRAIN=1 SHIP=1)")
        records.append(
            {**json.loads(file.read_text()), "run_dir": str(file.parent), "shipped": True}
        )
    return records


def ship_recipe(students: list[dict], ensembles: dict[int, list[dict]]) -> None:
    """Export the recipe's students to models/dart/seed<s>/ and each ensemble (an
    ensemble.json naming those, and its evaluation) to models/<ENSEMBLE_FOLDERS[size]>/seed<e>/:
    what TRAIN=0 evaluates."""
    import shutil

    ship(students, "dart")
    for size, together in ensembles.items():
        for run in together:
            folder = SHIPPED / ENSEMBLE_FOLDERS[size] / f"seed{run['config']['seed']}"
            members = [SHIPPED / "dart" / f"seed{s}" for s in run["config"]["members"]]
            write_ensemble(folder, members)
            shutil.copyfile(Path(run["run_dir"]) / "eval.json", folder / "eval.json")


def learned_runs(args, device: str, root: Path, out: Path):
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


def main(args, device: str) -> None:
    """Train the recipe and its levers for `args.seeds` seeds (cached runs reused), or with
    `args.train` 0 evaluate the shipped agents; evaluate them beside the planners, write
    results/beyond/."""
    start = time.perf_counter()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    root = Path(args.root) / "beyond"
    students, runs, folders, dagger, two, tuned = learned_runs(args, device, root, out)
    ensembles = {
        k: ensemble_runs(students, folders[k], device, shipped=not args.train, size=k)
        for k in ENSEMBLE_FOLDERS
    }
    together = ensembles[ENSEMBLE]
    rows = learned_rows(together, device, "dart_ensemble", RECIPE.env, with_greedy=False)
    small = ensembles[SMALL_ENSEMBLE]
    rows += learned_rows(small, device, "dart_ensemble3", RECIPE.env, with_greedy=False)
    rows += learned_rows(runs, device, "dart", RECIPE.env)
    rows += learned_rows(dagger, device, "dagger", HORIZON.env)
    rows += learned_rows(two, device, "dagger_two_channels", TWO_CHANNELS.env, with_greedy=False)
    rows += learned_rows(tuned, device, "dagger_ppo", HORIZON.env, with_greedy=False)
    for name in ROWS:
        policy = CONFIGURED[name] if name in CONFIGURED else PolicyConfig(name=name)
        result = baseline_run(policy.name, device, Path(args.root), 1000, policy=policy)
        row = {k: v for k, v in result.items() if k not in ("returns", "entropy_curve")}
        rows.append({"approach": name, "label": LABELS.get(name, name), **row, "maps": 1000})
    meta = {
        "profile": "beyond",
        "trained": bool(args.train),
        "maps": 1000,
        "seeds": args.seeds,
        "device": cpu_name(),
        "git": git_revision(),
        "date": datetime.now(timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
        "bound": upper_bound(EnvConfig()),
        "train_seconds": rows[0]["train_seconds"],
        "recipe": "python train.py +experiment=dart (conf/experiment/dart.yaml)",
    }
    for name, row_runs in (("dart", runs), ("dagger", dagger)):
        keep_run_records(row_runs, out / "runs" / name)
    for size, folder in ENSEMBLE_FOLDERS.items():
        keep_run_records(ensembles[size], out / "runs" / folder, ("eval.json",))
    if args.train:  # TRAIN=0 read these records
        keep_run_records(two, out / "runs" / "two_channels")
        keep_run_records(tuned, out / "runs" / "ppo")
    if getattr(args, "ship", 0):
        ship_recipe(students, ensembles)
        ship(dagger, "dagger")
    plot_curves(runs, rows, out / "learning_curves.png")
    best = max(together, key=lambda r: r["mean"])
    net, _, _ = load_agent(best["run_dir"], RECIPE.env, device)
    frames = episode_frames(agent_policy(net), device, env_cfg=RECIPE.env)
    save_gif(frames[::2], out / "rollout.gif")
    meta["wall_seconds"] = time.perf_counter() - start
    table = {"meta": meta, "rows": rows}
    write_json(out / "table.json", table)
    (out / "table.md").write_text(table_markdown(table))
    print(table_markdown(table))
