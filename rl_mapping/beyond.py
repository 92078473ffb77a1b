"""`make reproduce-table PROFILE=beyond`: a learned agent against every hand-made policy.

The recipe (ours, not the paper's): DAgger imitation of the receding-horizon planner
(`algo=dagger algo.teacher=horizon`) with the egocentric multi-scale net (`arch=egocentric`),
`SEEDS` training seeds (default 3). Every approach is evaluated on the same 1000 held-out maps
as Table 1; the planners' rows come from the same cached baseline runs. Writes
results/beyond/table.json and .md (Table 1's schema), learning_curves.png (held-out return
against training wall-clock and episodes) and rollout.gif of the best seed.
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
    ArchConfig,
    EnvConfig,
    PolicyConfig,
    TrainApp,
    TrainConfig,
)
from rl_mapping.evaluation import evaluate, load_agent, summarize
from rl_mapping.render import episode_frames, save_gif
from rl_mapping.runinfo import cpu_name, git_revision, write_json
from rl_mapping.tables import LABELS, MARKS, time_to

# The paper's two observation channels (the first recipe; a lever row now).
TWO_CHANNELS = TrainApp(
    env=EnvConfig(),
    arch=ArchConfig(name="egocentric"),
    train=TrainConfig(episodes=1500, num_envs=32, eval_every=250, eval_maps=200),
    algo=AlgoConfig(name="dagger", teacher="horizon", beta_episodes=500),
)
# The recipe: + the failed-move memory and the time left as observation channels (a failed
# move is certain information the belief does not hold; the teacher remembers it).
RECIPE = replace(TWO_CHANNELS, env=EnvConfig(bump_channel=True, time_channel=True))
# A lever: PPO fine-tuning of each DAgger seed (its weights via algo.init), the critic warmed
# up first; 1024 episodes of 32 envs, 60-step rollouts (an update ends every episode).
FINE_TUNE = replace(
    RECIPE,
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
    "dagger_ppo": "the recipe + PPO fine-tuning, 1024 episodes (ours)",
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
    runs: list[dict],
    device: str,
    name: str = "dagger",
    env: EnvConfig = RECIPE.env,
    with_greedy: bool = True,
) -> list[dict[str, Any]]:
    """A recipe's row (sampling from π, as every learned row) and, beside it, greedy."""
    label = LABELS_OF[name]
    rows = []
    for greedy in (False, True) if with_greedy else (False,):
        results = []
        for run in runs:
            if not greedy:
                results.append(run)
                continue
            path = Path(run["run_dir"]) / "eval_greedy.json"
            if path.is_file():
                results.append(json.loads(path.read_text()))
                continue
            net, _, _ = load_agent(run["run_dir"], env, device)
            result = evaluate(agent_policy(net, greedy=True), env, 1000, device=device)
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
                },
            }
        )
    return rows


def table_markdown(table: dict) -> str:
    meta, rows = table["meta"], table["rows"]
    lines = [
        f"Every approach on the same {meta['maps']} held-out maps (Table 1's), device "
        f"{meta['device']}, git {meta['git'][:12]}, {meta['date']}. The learned row: "
        f"{meta['seeds']} training seeds, sampling from π (greedy beside it); its training "
        f"took {meta['train_seconds'] / 60:.1f} min in all.",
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
    hand = max((r for r in rows if r["approach"] in ROWS[1:]), key=lambda r: r["mean"])
    lines += [
        "",
        f"Ceiling: {meta['bound']:.2f} nats (`python -m rl_mapping.bound`). Best hand-made "
        f"policy without the true map: {hand['label']} {hand['mean']:.2f}; the learned agent "
        f"is {learned['mean'] - hand['mean']:+.2f} from it.",
        "",
        "Time to score (training wall-clock until the 200-map held-out curve first reaches "
        "it, per seed): "
        + "; ".join(
            f"{name} ({MARKS[name]:.0f}): "
            + ", ".join("never" if t is None else f"{t:.0f} s" for t in times)
            for name, times in learned["time_to"].items()
        )
        + ".",
    ]
    return "\n".join(lines) + "\n"


def plot_curves(runs: list[dict], rows: list[dict], path: Path) -> None:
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
    axes[0].set_xlabel("training wall-clock (min, evaluations excluded)")
    axes[1].set_xlabel("training episodes")
    axes[0].set_ylabel("held-out return (200 maps, nats)")
    axes[1].legend(fontsize=6, loc="lower right")
    fig.suptitle("DAgger(horizon) + egocentric net: held-out return during training")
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


def keep_run_records(
    runs: list[dict],
    folder: Path,
    patterns: tuple[str, ...] = ("eval.json", "eval_greedy.json", "train_returns.json"),
) -> None:
    """Copy each run's JSON records matching `patterns` (default: held-out returns, greedy
    returns, training curve) to `folder/seed<s>/`, committed with the table so that it can be
    rebuilt without outputs/."""
    import shutil

    for run in runs:
        seed = run["config"]["seed"]
        for pattern in patterns:
            for source in sorted(Path(run["run_dir"]).glob(pattern)):
                (folder / f"seed{seed}").mkdir(parents=True, exist_ok=True)
                shutil.copyfile(source, folder / f"seed{seed}" / source.name)


def main(args, device: str) -> None:
    """Train the recipe for `args.seeds` seeds (cached runs reused), evaluate it beside the
    planners, write results/beyond/."""
    start = time.perf_counter()
    out = Path(args.out or "results/beyond")
    out.mkdir(parents=True, exist_ok=True)
    root = Path(args.root) / "beyond"
    recipe = replace(RECIPE, device=device)
    runs = [app_run(replace(recipe, seed=s), root, f"dagger-seed{s}") for s in range(args.seeds)]
    rows = learned_rows(runs, device)
    lever = replace(TWO_CHANNELS, device=device)
    two = [app_run(replace(lever, seed=s), root, f"dagger-seed{s}") for s in range(args.seeds)]
    rows += learned_rows(two, device, "dagger_two_channels", TWO_CHANNELS.env, with_greedy=False)
    tuned = fine_tuned(runs, device, root)
    rows += learned_rows(tuned, device, "dagger_ppo", RECIPE.env, with_greedy=False)
    for name in ROWS:
        policy = CONFIGURED[name] if name in CONFIGURED else PolicyConfig(name=name)
        result = baseline_run(policy.name, device, Path(args.root), 1000, policy=policy)
        row = {k: v for k, v in result.items() if k not in ("returns", "entropy_curve")}
        rows.append({"approach": name, "label": LABELS.get(name, name), **row, "maps": 1000})
    meta = {
        "profile": "beyond",
        "maps": 1000,
        "seeds": args.seeds,
        "device": cpu_name(),
        "git": git_revision(),
        "date": datetime.now(timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
        "bound": upper_bound(EnvConfig()),
        "train_seconds": rows[0]["train_seconds"],
        "recipe": "python train.py algo=dagger algo.teacher=horizon arch=egocentric "
        "env.bump_channel=true env.time_channel=true train.episodes=1500 train.num_envs=32 "
        "algo.beta_episodes=500",
    }
    keep_run_records(runs, out / "runs")
    keep_run_records(two, out / "runs" / "two_channels")
    keep_run_records(tuned, out / "runs" / "ppo")
    plot_curves(runs, rows, out / "learning_curves.png")
    best = max(runs, key=lambda r: r["mean"])
    net, _, _ = load_agent(best["run_dir"], RECIPE.env, device)
    frames = episode_frames(agent_policy(net), device, env_cfg=RECIPE.env)
    save_gif(frames[::2], out / "rollout.gif")
    meta["wall_seconds"] = time.perf_counter() - start
    table = {"meta": meta, "rows": rows}
    write_json(out / "table.json", table)
    (out / "table.md").write_text(table_markdown(table))
    print(table_markdown(table))
