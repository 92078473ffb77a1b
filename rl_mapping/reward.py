"""`make reproduce-table PROFILE=rl`: agents trained by reward alone against every planner.

The recipe is `conf/experiment/ppo_reward.yaml` (PPO + GAE, the egocentric net, the
failed-move / time / visited channels; no teacher, no planner, no imitation weights). Honest
selection: every choice of the recipe (its levers, its length) was read off the validation
maps of its `train.eval_seed`; Table 1's maps (eval.seed 0) are the test set, read here once
per row. Each row shows both: the test maps (the headline) and the validation maps.

TRAIN=1 trains `--seeds` seeds (finished runs reused from the cache, an interrupted one
resumed) and evaluates each on the 1000 test maps, sampling from π and greedy; TRAIN=0
evaluates the shipped agents (models/ppo_reward/seed<s>/) anew on the test maps and reads
their training records (validation curve and 1000-map validation result) from their
eval.json. The planners run on both map sets (cached). Writes results/rl/table.json and .md,
learning_curves.png (validation return against training wall-clock) and rollout.gif.
"""

from __future__ import annotations

import json
import time
from dataclasses import asdict
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

import numpy as np

from rl_mapping.acting import agent_policy
from rl_mapping.bound import upper_bound
from rl_mapping.cache import app_run, baseline_run
from rl_mapping.config import EnvConfig, PolicyConfig, TrainApp
from rl_mapping.evaluation import evaluate, load_agent, summarize
from rl_mapping.experiments import recipe
from rl_mapping.render import episode_frames, save_gif
from rl_mapping.runinfo import cpu_name, git_revision, write_json
from rl_mapping.shipping import SHIPPED, keep_run_records, ship
from rl_mapping.tables import LABELS

RECIPE = "ppo_reward"
COMMITTED = Path(__file__).resolve().parent.parent / "results" / "rl"  # the levers' records
TEST_SEED = 0  # Table 1's maps
MAPS = 1000
# Hand-made policies compared on both map sets; the carry-on sweep is a configured sweep.
PLANNERS = {
    "oracle_sweep": PolicyConfig(name="oracle_sweep"),
    "sweep_carry_on": PolicyConfig(name="sweep", carry_on=True),
    "sweep": PolicyConfig(name="sweep"),
    "horizon": PolicyConfig(name="horizon"),
    "frontier": PolicyConfig(name="frontier"),
    "frontier_classic": PolicyConfig(name="frontier_classic"),
    "myopic": PolicyConfig(name="myopic"),
    "infogain": PolicyConfig(name="infogain"),
    "random": PolicyConfig(name="random"),
}
# Levers tried against the recipe, each its overrides on top of it: trained by
# `python -m rl_mapping.reward --train-seed S --lever NAME`, their validation curves kept in
# results/rl/levers/<name>/seed<s>/ and shown beside the recipe's at the same episodes.
LEVERS = {"lr3e-4": ("train.lr=3e-4",)}
# Validation returns the learned agent is timed to: myopic, the frontier planner and the
# carry-on sweep of Table 1's maps (the issue's marks).
MARKS = {"myopic": 251.15, "frontier": 317.06, "sweep_carry_on": 336.53}


def env_overrides(env: EnvConfig) -> list[str]:
    """The `env.<key>=<value>` overrides that make the paper's env into `env`."""
    default = asdict(EnvConfig())
    return [
        f"env.{key}={str(value).lower() if isinstance(value, bool) else value}"
        for key, value in asdict(env).items()
        if default[key] != value
    ]


def evaluate_command(folder: str, env: EnvConfig, greedy: bool = False) -> str:
    """The evaluate.py command line that reproduces a shipped agent's row."""
    parts = ["python evaluate.py policy=checkpoint", f"policy.path={folder}", *env_overrides(env)]
    return " ".join(parts + (["policy.greedy=true"] if greedy else []))


def test_result(run: dict, env: EnvConfig, device: str, greedy: bool, maps: int = MAPS) -> dict:
    """`run`'s final weights on `maps` test maps; cached in a trained run's dir (a shipped
    agent is evaluated anew each time: that is what TRAIN=0 checks)."""
    path = Path(run["run_dir"]) / f"eval_test{'_greedy' if greedy else ''}.json"
    if path.is_file() and not run.get("shipped"):
        cached = json.loads(path.read_text())
        if cached["episodes"] == maps:
            return cached
    net, _, _ = load_agent(run["run_dir"], env, device)
    mode = "greedy" if greedy else "sampled"
    desc = f"{RECIPE} seed {run['config']['seed']} ({mode}, test maps)"
    result = evaluate(
        agent_policy(net, greedy=greedy),
        env,
        maps,
        TEST_SEED,
        device=device,
        progress=True,
        desc=desc,
    )
    if not run.get("shipped"):
        write_json(path, result)
    return result


def time_to(evals: list[dict], mark: float) -> float | None:
    """Training seconds until the validation curve first reaches `mark` (None: never)."""
    return next((e["train_seconds"] for e in evals if e["return"] >= mark), None)


def tenth(returns: np.ndarray) -> float:
    return float(np.percentile(returns, 10))


def greedy_validation(run: dict, env: EnvConfig, seed: int, device: str, maps: int) -> dict:
    """`run`'s final weights acting greedily on `maps` validation maps (`seed`): the other
    half of the sampled-or-greedy choice, made on these maps. Cached in a trained run's dir
    and kept with the table's records (results/rl/runs/), which a shipped agent reads."""
    name = "eval_validation_greedy.json"
    path = Path(run["run_dir"]) / name
    if run.get("shipped"):
        path = COMMITTED / "runs" / f"seed{run['config']['seed']}" / name
    if path.is_file():
        cached = json.loads(path.read_text())
        if cached["episodes"] == maps:
            return cached
    net, _, _ = load_agent(run["run_dir"], env, device)
    desc = f"{RECIPE} seed {run['config']['seed']} (greedy, validation maps)"
    result = evaluate(
        agent_policy(net, greedy=True), env, maps, seed, device=device, progress=True, desc=desc
    )
    write_json(path, result)
    return result


def learned_row(
    runs: list[dict], tests: list[dict], validation: list[float], app: TrainApp, greedy: bool
) -> dict:
    """The recipe's row: test maps pooled over the seeds (and each seed's mean), the
    validation maps beside them (`validation`: each seed's mean), the training time and time
    to score."""
    returns = np.concatenate([np.asarray(t["returns"]) for t in tests])
    seed_means = [t["mean"] for t in tests]
    folder = f"models/{RECIPE}/seed0"
    return {
        "approach": RECIPE + ("_greedy" if greedy else ""),
        "label": "PPO from reward alone, egocentric net + failed-move, time and visited "
        "channels (ours)" + (" — greedy" if greedy else ""),
        "signal": "reward",
        "selected_on": app.train.eval_seed,
        "eval_seed": TEST_SEED,
        **summarize(returns),
        "p10": tenth(returns),
        "maps": len(tests[0]["returns"]),
        "seeds": len(tests),
        "seed_means": seed_means,
        "seed_range": [min(seed_means), max(seed_means)],
        "validation_mean": float(np.mean(validation)),
        "validation_seed_means": validation,
        "coverage": float(np.mean([t["coverage"] for t in tests])),
        "train_seconds": float(sum(r["train_seconds"] for r in runs)),
        "episodes_trained": runs[0]["episodes_trained"],
        "time_to": {
            name: [time_to(r.get("evals") or [], mark) for r in runs]
            for name, mark in MARKS.items()
        },
        "evaluate": evaluate_command(folder, app.env, greedy),
        "run_dirs": [r["run_dir"] for r in runs],
    }


def planner_row(
    name: str, policy: PolicyConfig, device: str, root: Path, validation_seed: int, maps: int = MAPS
) -> dict:
    """A hand-made policy on the test maps and on the validation maps (both cached)."""
    from rl_mapping.policies import ORACLES

    test = baseline_run(policy.name, device, root, maps, policy=policy)
    valid = baseline_run(policy.name, device, root, maps, policy=policy, seed=validation_seed)
    returns = np.asarray(test["returns"])
    return {
        "approach": name,
        "label": LABELS.get(name, name) + (" (oracle)" if policy.name in ORACLES else ""),
        "signal": "hand-made",
        "eval_seed": TEST_SEED,
        **summarize(returns),
        "p10": tenth(returns),
        "maps": maps,
        "validation_mean": valid["mean"],
        "coverage": test["coverage"],
    }


def shipped_runs(seeds: int, device: str) -> list[dict]:
    """models/ppo_reward/seed<s>/: the training record (validation result and curve) of
    each shipped agent, for TRAIN=0 (its test maps are evaluated anew)."""
    runs = []
    for s in range(seeds):
        folder = SHIPPED / RECIPE / f"seed{s}"
        record = folder / "eval.json"
        if not record.is_file():
            raise SystemExit(f"no shipped agent in {folder}: train it (TRAIN=1 SHIP=1)")
        runs.append({**json.loads(record.read_text()), "run_dir": str(folder), "shipped": True})
    return runs


def plot_curves(runs: list[dict], planners: list[dict], path: Path) -> None:
    """Each seed's validation curve against training wall-clock, with the planners'
    validation means as levels."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4))
    for i, run in enumerate(runs):
        evals = run.get("evals") or []
        x = [e["train_seconds"] / 60 for e in evals]
        ax.plot(x, [e["return"] for e in evals], "o-", color=f"C{i}", label=f"PPO seed {i}")
    styles = ("-", "--", "-.", ":", (0, (1, 3)), (0, (5, 5)), (0, (3, 1, 1, 1)))
    for row, style in zip([p for p in planners if p["approach"] != "random"], styles, strict=False):
        ax.axhline(row["validation_mean"], color="k", ls=style, lw=0.8, label=row["label"])
    ax.set_xlabel("training wall-clock (min, evaluations excluded)")
    ax.set_ylabel("validation return (nats)")
    ax.set_title("PPO from reward alone: return on validation maps during training", fontsize=9)
    ax.legend(fontsize=5.5, loc="lower right")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def table_markdown(table: dict) -> str:
    meta, rows = table["meta"], table["rows"]
    lines = [
        f"Test maps: the {meta['maps']} of Table 1 (eval.seed {meta['test_seed']}); every "
        f"choice made on the validation maps (eval.seed {meta['validation_seed']}, "
        f"{meta['maps']} maps). Learned rows: {meta['seeds']} training seeds pooled, sampling "
        f"from π unless greedy. Device {meta['device']}, git {meta['git'][:12]}, {meta['date']}"
        f"; agents {'trained here' if meta['trained'] else 'shipped, evaluated anew'}.",
        "",
        "| Approach | signal | test: mean ± std | 95% CI | 10th pct | across seeds (min–max) | "
        "validation mean | training s |",
        "|---|---|---:|---:|---:|---:|---:|---:|",
    ]
    for r in rows:
        seeds = (
            f"{np.mean(r['seed_means']):.2f} ({r['seed_range'][0]:.1f}–{r['seed_range'][1]:.1f})"
            if r.get("seed_means")
            else "–"
        )
        valid = f"{r['validation_mean']:.2f}" if r.get("validation_mean") is not None else "–"
        train = f"{r['train_seconds']:.0f}" if r.get("train_seconds") else "–"
        label = r["label"] + (" **(selected on validation)**" if r.get("selected") else "")
        lines.append(
            f"| {label} | {r['signal']} | {r['mean']:.2f} ± {r['std']:.2f} | "
            f"{r['ci95'][0]:.1f}–{r['ci95'][1]:.1f} | {r['p10']:.1f} | {seeds} | {valid} | "
            f"{train} |"
        )
    learned = rows[0]
    hand = max(
        (r for r in rows if r["signal"] == "hand-made" and "oracle" not in r["approach"]),
        key=lambda r: r["mean"],
    )
    lines += [
        "",
        f"Best hand-made policy without the true map: {hand['label']} {hand['mean']:.2f}; "
        f"the reward-trained agent is {learned['mean'] - hand['mean']:+.2f} from it on the test "
        f"maps. Ceiling {meta['bound']:.2f} (`python -m rl_mapping.bound`).",
        "",
        "Time to score (training wall-clock until the validation curve first reaches it, per "
        "seed): "
        + "; ".join(
            f"{name} ({MARKS[name]:.1f}): "
            + ", ".join("never" if t is None else f"{t / 60:.1f} min" for t in times)
            for name, times in learned["time_to"].items()
        )
        + ".",
        "",
        f"Reproduce a seed from its shipped weights: `{learned['evaluate']}` (add eval.seed=… "
        "for maps of your own).",
    ]

    return "\n".join(lines) + "\n"


def main(args, device: str, overrides: tuple[str, ...] = (), maps: int = MAPS) -> None:
    """Train (or load the shipped) seeds of the recipe, with `overrides` on top (the tests'
    small budgets), evaluate them and the planners on `maps` maps of both sets, write the
    table, the curves and a GIF."""
    start = time.perf_counter()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    root = Path(args.root)
    app = recipe(RECIPE, f"device={device}", *overrides)
    if args.train:
        runs = [
            app_run(
                recipe(RECIPE, f"seed={s}", f"device={device}", *overrides),
                root / "rl",
                f"{RECIPE}-seed{s}",
            )
            for s in range(args.seeds)
        ]
    else:
        runs = shipped_runs(args.seeds, device)
    rows: list[dict[str, Any]] = []
    seed = app.train.eval_seed
    for greedy in (False, True):
        if greedy:
            validation = [greedy_validation(r, app.env, seed, device, maps)["mean"] for r in runs]
        else:
            validation = [r["mean"] for r in runs if r.get("eval_seed") == seed]
        tests = [test_result(run, app.env, device, greedy, maps) for run in runs]
        rows.append(learned_row(runs, tests, validation, app, greedy))
    # the headline mode, sampled or greedy, is the one with the higher validation mean
    best = max(rows[:2], key=lambda r: r["validation_mean"])
    best["selected"] = True
    rows[:2] = [best, *(r for r in rows[:2] if r is not best)]
    planners = [
        planner_row(name, policy, device, root, app.train.eval_seed, maps)
        for name, policy in PLANNERS.items()
    ]
    rows += planners
    meta = {
        "profile": "rl",
        "recipe": f"python train.py +experiment={RECIPE}",
        "trained": bool(args.train),
        "maps": maps,
        "test_seed": TEST_SEED,
        "validation_seed": app.train.eval_seed,
        "seeds": args.seeds,
        "device": cpu_name(),
        "git": git_revision(),
        "date": datetime.now(timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
        "bound": upper_bound(EnvConfig()),
        "train_seconds": rows[0]["train_seconds"],
    }
    if args.train:
        kept = ("eval.json", "eval_test*.json", "eval_validation*.json", "train_returns.json")
        keep_run_records(runs, out / "runs", kept)
    if getattr(args, "ship", 0):
        ship(runs, RECIPE)
    plot_curves(runs, planners, out / "learning_curves.png")
    best = max(zip(runs, rows[0]["seed_means"], strict=True), key=lambda pair: pair[1])[0]
    net, _, _ = load_agent(best["run_dir"], app.env, device)
    save_gif(episode_frames(agent_policy(net), device, env_cfg=app.env)[::2], out / "rollout.gif")
    meta["wall_seconds"] = time.perf_counter() - start
    tried = lever_lines(runs, COMMITTED / "levers")
    table = {"meta": meta, "rows": rows, "levers": tried}
    write_json(out / "table.json", table)
    (out / "table.md").write_text(table_markdown(table))
    levers = "Levers tried (validation maps, 100 a point):\n\n" + "\n".join(tried)
    (out / "levers.md").write_text(levers + "\n")
    print(table_markdown(table))
    print(levers)


def train_seed(
    seed: int, device: str = "cpu", root: str = "outputs/reproduce", lever: str | None = None
) -> dict:
    """Seed `seed` of the recipe (with a lever's overrides) in the profile's cache: the exact
    run TRAIN=1 makes (reused when finished, resumed when interrupted). `make train-rl` runs
    the recipe's seeds side by side."""
    extra = LEVERS[lever] if lever else ()
    app = recipe(RECIPE, f"seed={seed}", f"device={device}", *extra)
    name = f"{RECIPE}-{lever}" if lever else RECIPE
    return app_run(app, Path(root) / "rl", f"{name}-seed{seed}")


def lever_lines(runs: list[dict], levers: Path) -> list[str]:
    """For each lever kept in `levers`/<name>/seed<s>/train_returns.json: its validation
    curve beside the recipe's same seed at the same episodes (a lever stopped early shows
    the points it reached)."""
    recipe_curves = {r["config"]["seed"]: r.get("evals") or [] for r in runs}
    lines = []
    for folder in sorted(p for p in levers.glob("*/seed*") if (p / "train_returns.json").is_file()):
        seed = int(folder.name.removeprefix("seed"))
        curve = json.loads((folder / "train_returns.json").read_text())["evals"]
        base = {e["episode"]: e["return"] for e in recipe_curves.get(seed, [])}
        points = ", ".join(
            f"{e['episode']}: {e['return']:.1f}"
            + (f" ({base[e['episode']]:.1f})" if e["episode"] in base else "")
            for e in curve
        )
        overrides = " ".join(LEVERS.get(folder.parent.name, ("?",)))
        lines.append(f"- `{overrides}`, seed {seed}: episode: validation return (recipe) {points}")
    return lines


if __name__ == "__main__":
    import argparse

    import torch

    from rl_mapping.runs import exit_codes

    parser = argparse.ArgumentParser(description="train one seed of the rl profile's recipe")
    parser.add_argument("--train-seed", type=int, required=True)
    parser.add_argument("--lever", choices=sorted(LEVERS), default=None)
    parser.add_argument("--root", default="outputs/reproduce")
    args = parser.parse_args()
    torch.set_num_threads(1)  # one process a core: `make train-rl`
    with exit_codes():
        print(train_seed(args.train_seed, root=args.root, lever=args.lever)["mean"])
