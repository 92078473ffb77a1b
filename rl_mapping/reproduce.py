"""`make reproduce-table`: the paper's Table 1, its figures and a rollout, from one command.

Trains the three architectures (or loads the shipped checkpoints with --train 0), evaluates
them and the baselines on the same held-out maps, and writes results/table.md, table.json,
learning_curves.png, environment.png and rollout.gif, all generated from the runs' JSON.
Finished runs are reused: a run dir is named by a hash of its config and skipped when its
eval.json exists; an interrupted run resumes from its last checkpoint.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import time
from dataclasses import asdict, dataclass, replace
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

import numpy as np
import torch

from rl_mapping import checkpoint
from rl_mapping.acting import agent_policy
from rl_mapping.bound import upper_bound
from rl_mapping.config import (
    ArchConfig,
    EnvConfig,
    PolicyConfig,
    TrainApp,
    TrainConfig,
    resolve_device,
)
from rl_mapping.evaluation import evaluate, load_agent, summarize
from rl_mapping.policies import ORACLES, make_policy
from rl_mapping.render import episode_frames, save_gif
from rl_mapping.runinfo import cpu_name, git_revision, short_revision, write_json
from rl_mapping.runs import train_run, train_runs

# The paper's Table 1 (SPEC.md).
PAPER = {
    "resnet": (254.87, 47.26),
    "cnn": (201.20, 47.25),
    "mlp": (184.61, 75.75),
    "myopic": (251.07, 29.2),
    "random": (92.19, 23.84),
}
LABELS = {
    "resnet": "ResNet",
    "cnn": "CNN-MLP",
    "mlp": "MLP",
    "myopic": "Myopic",
    "infogain": "Info gain (exact, ours)",
    "frontier_classic": "Frontier, first rule (Yamauchi, ours)",
    "frontier": "Frontier (prior-aware, collision memory, gain − distance; ours)",
    "sweep": "Sweep (lanes 3 apart; ours)",
    "horizon": "Receding horizon H=3 (ours)",
    "oracle_sweep": "Oracle sweep (knows the true map)",
    "random": "Random",
}
ARCHS = ("resnet", "cnn", "mlp")
BASELINE_NAMES = (
    "oracle_sweep",
    "sweep",
    "horizon",
    "frontier",
    "frontier_classic",
    "myopic",
    "infogain",
    "random",
)
# Planners for one drone with the local sensor only (rl_mapping.planners).
SINGLE_DRONE = {"sweep", "horizon", "oracle_sweep"}
PROFILES = ["paper", "quick", "smoke", "beyond"]
DEFAULT_SEEDS = {"paper": 3, "beyond": 3}
SHIPPED = Path(__file__).resolve().parent.parent / "models"


@dataclass(frozen=True)
class Budget:
    episodes: int  # training episodes (0: not trained in this profile on this device)
    eval_episodes: int  # held-out maps for the learned agent
    note: str = ""
    num_envs: int = 1  # 1: the paper's single env; 16: our lock-step batch (`quick`)


def profile_budgets(profile: str, device: str) -> dict[str, Budget]:
    gpu = device.startswith("cuda")
    if profile == "paper":
        resnet = (
            Budget(10_000, 1000)
            if gpu
            else Budget(0, 0, "not run: the paper's 10k-episode budget needs a GPU")
        )
        return {"mlp": Budget(10_000, 1000), "cnn": Budget(10_000, 1000), "resnet": resnet}
    if profile == "quick":  # ours: 16 lock-step envs, 16× fewer updates than the paper's
        resnet = Budget(500, 1000, "", 16) if gpu else Budget(16, 20, "a CPU-sized smoke run", 16)
        return {
            "mlp": Budget(2_000, 1000, "", 16),
            "cnn": Budget(2_500, 1000, "", 16),
            "resnet": resnet,
        }
    if profile == "smoke":  # for the tests: every code path in seconds
        return {
            "mlp": Budget(16, 20, "", 8),
            "cnn": Budget(16, 20, "", 8),
            "resnet": Budget(0, 0, "smoke"),
        }
    raise SystemExit(f"PROFILE={profile!r} is not allowed: choose one of {PROFILES}")


def config_hash(data: Any) -> str:
    return hashlib.sha256(json.dumps(data, sort_keys=True).encode()).hexdigest()[:10]


def budget_app(arch: str, seed: int, budget: Budget, device: str, env: EnvConfig | None = None):
    train = TrainConfig(
        episodes=budget.episodes, eval_episodes=budget.eval_episodes, num_envs=budget.num_envs
    )
    return TrainApp(
        env=env or EnvConfig(), arch=ArchConfig(name=arch), train=train, seed=seed, device=device
    )


def learned_run(
    arch: str,
    seed: int,
    budget: Budget,
    device: str,
    root: Path,
    env: EnvConfig | None = None,
    name: str | None = None,
) -> dict:
    """Train `arch` in `env` (default: the paper's) for the budget, evaluate it, or reuse the
    finished run of the same config: run dirs are `<name>-<config hash>` under `root`."""
    app = budget_app(arch, seed, budget, device, env)
    return app_run(app, root, name or f"{arch}-seed{seed}")


def seed_runs(arch: str, seeds: int, budget: Budget, device: str, root: Path) -> list[dict]:
    """Seeds 0..seeds−1 of `arch`: finished runs reused, the others trained in one batch
    (`a2c.train_many`, each learner bit for bit its lone run)."""
    apps = [budget_app(arch, s, budget, device) for s in range(seeds)]
    dirs = [root / f"{arch}-seed{s}-{config_hash(run_key(a))}" for s, a in enumerate(apps)]
    results: list[dict | None] = []
    for run_dir in dirs:
        done = run_dir / "eval.json"
        final = run_dir / checkpoint.CHECKPOINT_DIR / checkpoint.FINAL
        if done.is_file() and final.is_file():
            print(f"reusing {run_dir}")
            results.append(json.loads(done.read_text()))
        else:
            results.append(None)
    todo = [i for i, r in enumerate(results) if r is None]
    if todo:
        resume = any(checkpoint.candidates(dirs[i]) for i in todo)
        batch = [replace(apps[i], train=replace(apps[i].train, resume=resume)) for i in todo]
        print(f"training {arch} seeds {todo} together for {budget.episodes} episodes")
        for i, result in zip(todo, train_runs(batch, [dirs[i] for i in todo]), strict=True):
            results[i] = result
    for run_dir, finished in zip(dirs, results, strict=True):
        assert finished is not None
        finished["run_dir"] = str(run_dir)
    return results  # type: ignore[return-value]


def run_key(app: TrainApp) -> dict:
    """What names a cached run: the config keys that differ from their defaults (so that a
    key added later, at its default, does not rename every cached run), without those that do
    not change its result."""
    key, default = asdict(app), asdict(TrainApp())
    for group in ("train",):
        for name in ("progress", "resume", "keep_checkpoints"):
            key[group].pop(name, None)
    key.pop("threads", None)
    return {
        group: {k: v for k, v in value.items() if default[group].get(k) != v}
        if isinstance(value, dict)
        else value
        for group, value in key.items()
        if value != default.get(group)
    }


def app_run(app: TrainApp, root: Path, name: str) -> dict:
    """Train and evaluate `app` in `root/<name>-<config hash>`, or reuse that finished run;
    an interrupted A2C run resumes from its last checkpoint."""
    run_dir = root / f"{name}-{config_hash(run_key(app))}"
    done = run_dir / "eval.json"
    if done.is_file() and (run_dir / checkpoint.CHECKPOINT_DIR / checkpoint.FINAL).is_file():
        print(f"reusing {run_dir}")
        result = json.loads(done.read_text())
    else:
        resume = bool(checkpoint.candidates(run_dir))
        app = replace(app, train=replace(app.train, resume=resume))
        print(f"training {name} for {app.train.episodes} episodes in {run_dir}")
        result = train_run(app, run_dir)
    result["run_dir"] = str(run_dir)
    return result


def shipped_run(arch: str, device: str, episodes: int) -> dict | None:
    """Evaluate the checkpoint shipped in models/<arch>/ (TRAIN=0)."""
    folder = SHIPPED / arch
    if not (folder / checkpoint.CHECKPOINT_DIR).is_dir():
        return None
    net, app, file = load_agent(str(folder), EnvConfig(), device)
    state = checkpoint.load(file)
    history = state["history"]
    result = evaluate(
        agent_policy(net),
        EnvConfig(),
        episodes,
        device=device,
        progress=True,
        desc=f"{arch} (shipped)",
    )
    return {
        **result,
        "policy": arch,
        "episodes_trained": state["episode"],
        "updates": state["update"],
        "last100_mean": float(np.mean(history[-100:])),
        "last100_std": float(np.std(history[-100:])),
        "run_dir": str(folder),
        "config": asdict(app),
    }


def baseline_run(
    name: str, device: str, root: Path, maps: int, env: EnvConfig | None = None
) -> dict:
    env = env or EnvConfig()
    key = {"env": asdict(env), "policy": asdict(PolicyConfig(name=name))}
    path = root / "baselines" / f"{name}-{maps}-{config_hash(key)}.json"
    if path.is_file():
        return json.loads(path.read_text())
    result = evaluate(make_policy(name), env, maps, device=device, progress=True, desc=name)
    result.update(policy=name, env=asdict(env), git=git_revision())
    write_json(path, result)
    return result


def maze_table(runs: dict[str, list[dict]], device: str, root: Path, maps: int) -> dict:
    """Every approach on the Prim's-maze prior; learned agents trained on the paper's prior
    are evaluated there as a transfer (policy.transfer)."""
    env = EnvConfig(map="prims")
    rows: list[dict[str, Any]] = []
    for arch, arch_runs in runs.items():
        run = arch_runs[0]
        path = Path(run["run_dir"]) / f"eval_prims_{maps}.json"
        if path.is_file():
            result = json.loads(path.read_text())
        else:
            net, _, _ = load_agent(run["run_dir"], env, device, transfer=True)
            result = evaluate(
                agent_policy(net),
                env,
                min(maps, run["episodes"]),
                device=device,
                progress=True,
                desc=f"{arch} on mazes",
            )
            write_json(path, result)
        rows.append(
            {
                "approach": arch,
                **result,
                "maps": result["episodes"],
                "paper_env": False,
                "budget": f"trained {run['episodes_trained']} episodes on bernoulli",
            }
        )
    for name in BASELINE_NAMES:
        result = baseline_run(name, device, root, maps, env)
        rows.append(
            {
                "approach": name,
                **result,
                "maps": result["episodes"],
                "paper_env": False,
                "budget": "no training",
            }
        )
    for row in rows:
        row.pop("returns", None), row.pop("entropy_curve", None)
    header = (
        f"Every approach on {maps} held-out Prim's mazes (`env.map=prims`); the learned agents "
        "were trained on the paper's Bernoulli(0.1) prior and are evaluated here as a transfer."
    )
    return {"meta": {"header": header}, "rows": rows}


def learned_row(arch: str, runs: list[dict], budget: Budget, trained_here: bool) -> dict:
    returns = np.concatenate([np.asarray(r["returns"]) for r in runs])
    seed_means = [r["mean"] for r in runs]
    train = runs[0].get("config", {}).get("train", {})
    setting = {
        "num_envs": train.get("num_envs", 16),
        "n_steps": train.get("n_steps", 20),
        "updates": runs[0].get("updates", 0),
        "seed_means": seed_means,
    }
    return {
        "approach": arch,
        **summarize(returns),
        "maps": runs[0]["episodes"],
        "seeds": len(runs),
        "seed_mean": float(np.mean(seed_means)),
        "seed_std": float(np.std(seed_means)),
        "last100_mean": float(np.mean([r["last100_mean"] for r in runs])),
        "episodes_trained": runs[0]["episodes_trained"],
        **setting,
        "budget": f"{runs[0]['episodes_trained']} episodes, {setting['num_envs']} env(s), "
        f"{setting['updates']:,} updates"
        + (" (ours: lock-step)" if setting["num_envs"] > 1 else " (the paper's)")
        + ("" if trained_here else ", shipped checkpoint"),
        "run_dirs": [r["run_dir"] for r in runs],
        "coverage": float(np.mean([r["coverage"] for r in runs])),
        "map_accuracy": float(np.mean([r["map_accuracy"] for r in runs])),
        "seconds": float(sum(r["seconds"] for r in runs)),
        "train_seconds": float(sum(r.get("train_seconds", 0.0) for r in runs)),
    }


def fmt(x: float | None, digits: int = 2) -> str:
    return "–" if x is None or x != x else f"{x:.{digits}f}"


def table_markdown(table: dict) -> str:
    rows, meta = table["rows"], table["meta"]
    header = meta.get("header") or (
        f"Profile **{meta['profile']}**, device {meta['device']}, this command's wall time "
        f"{meta['wall_seconds'] / 60:.1f} min (training, reused or not: "
        f"{meta.get('train_minutes', 0):.1f} min), git {short_revision(meta['git'])}, "
        f"{meta['date']}. "
        f"Held-out maps: the same {meta.get('maps', 1000)} for every approach (unless the row "
        "says otherwise); "
        "learned agents sample from π."
    )
    multi = any(r.get("seeds", 1) > 1 for r in rows)
    head = [
        header,
        "",
        "| Approach | Ours: mean ± std | 95% CI | maps | "
        + ("across seeds | " if multi else "")
        + "last 100 training eps | Paper | Ours − paper | Budget |",
        "|---|---:|---:|---:|" + ("---:|" if multi else "") + "---:|---:|---:|---|",
    ]
    for r in rows:
        # The paper's figure only means something beside a run of the paper's env.
        paper = PAPER.get(r["approach"]) if r.get("paper_env", True) else None
        if r.get("not_run"):
            cells = [
                LABELS.get(r["approach"], r["approach"]),
                "not run",
                "",
                "",
                *([""] if multi else []),
                "",
                f"{paper[0]:.2f} ± {paper[1]:.2f}" if paper else "–",
                "",
                r["note"],
            ]
        else:
            diff = r["mean"] - paper[0] if paper else None
            seeds = (
                [f"{r['seed_mean']:.2f} ± {r['seed_std']:.2f} ({r['seeds']} seeds)"]
                if multi and "seeds" in r
                else ([""] if multi else [])
            )
            cells = [
                LABELS.get(r["approach"], r["approach"]),
                f"{r['mean']:.2f} ± {r['std']:.2f}",
                f"{r['ci95'][0]:.1f}–{r['ci95'][1]:.1f}",
                str(r["maps"]),
                *seeds,
                fmt(r.get("last100_mean")),
                f"{paper[0]:.2f} ± {paper[1]:.2f}" if paper else "–",
                f"{diff:+.2f}" if diff is not None else "–",
                r.get("budget", ""),
            ]
        head.append("| " + " | ".join(cells) + " |")
    verdict = table.get("verdict")
    if verdict:
        head += ["", verdict]
    detail = [r for r in rows if "coverage" in r]
    bound = meta.get("bound")
    oracle = next((r["mean"] for r in rows if r["approach"] in ORACLES), None)
    if detail:
        head += [
            "",
            "| Approach | coverage (cells read) | map accuracy (most likely = true) | "
            "below the oracle | below the bound | evaluation s | training s |",
            "|---|---:|---:|---:|---:|---:|---:|",
        ]
        for r in detail:
            train_s = r.get("train_seconds")
            head.append(
                f"| {LABELS.get(r['approach'], r['approach'])} | {r['coverage']:.3f} | "
                f"{r['map_accuracy']:.3f} | "
                f"{fmt(oracle - r['mean'] if oracle is not None else None)} | "
                f"{fmt(bound - r['mean'] if bound is not None else None)} | "
                f"{r['seconds']:.1f} | {f'{train_s:.0f}' if train_s else '–'} |"
            )
    if bound is not None:
        head += [
            "",
            f"Ceiling: no policy can expect more than **{bound:.2f}** nats "
            "(`python -m rl_mapping.bound`: at most T cells landed on, ln 2 each, and 8 "
            "readings a step spread with diminishing returns); the oracle sweep knows the "
            "true map (sensing stays noisy).",
        ]
    return "\n".join(head) + "\n"


def gaussian_smooth(y: np.ndarray, sigma: float) -> np.ndarray:
    """Gaussian-kernel smoothing (as the paper's Figure 3), renormalised at the edges."""
    if len(y) == 0:
        return y
    radius = int(3 * sigma)
    x = np.arange(-radius, radius + 1)
    kernel = np.exp(-0.5 * (x / sigma) ** 2)
    window = slice(radius, radius + len(y))  # "full" convolution, centred back onto y
    num = np.convolve(y, kernel)[window]
    den = np.convolve(np.ones_like(y), kernel)[window]
    return num / den


def plot_learning_curves(runs: dict[str, list[dict]], baselines: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4.2))
    for arch, arch_runs in runs.items():
        for i, run in enumerate(arch_runs):
            returns = json.loads((Path(run["run_dir"]) / "train_returns.json").read_text())
            y = np.asarray(returns["returns"], dtype=float)
            label = LABELS[arch] if i == 0 else None
            ax.plot(
                np.arange(1, len(y) + 1),
                gaussian_smooth(y, 50),
                label=label,
                color={"resnet": "C0", "cnn": "C1", "mlp": "C2"}[arch],
                alpha=0.9,
            )
    for name, style in (("myopic", "--"), ("random", ":")):
        ax.axhline(
            baselines[name]["mean"],
            color="k",
            ls=style,
            lw=1,
            label=f"{LABELS[name]} (held-out mean)",
        )
    ax.set_xlabel("training episode")
    ax.set_ylabel("episode return (entropy drop, nats)")
    ax.set_title("Training curves (Gaussian-smoothed, σ = 50 episodes)")
    ax.legend(loc="lower right", fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def plot_environment(frames: list[np.ndarray], step: int, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    img = frames[step]
    half = (img.shape[1] - 10) // 2
    fig, axes = plt.subplots(1, 2, figsize=(8, 4.2))
    axes[0].imshow(img[:, :half])
    axes[0].set_title("true map (buildings gray, drone pink)")
    axes[1].imshow(img[:, -half:])
    axes[1].set_title(f"belief after {step} steps")
    for ax in axes:
        ax.set_xticks([])
        ax.set_yticks([])
    # the belief's colours: probability p drawn as green = p (black: known free)
    from matplotlib.cm import ScalarMappable
    from matplotlib.colors import LinearSegmentedColormap

    greens = LinearSegmentedColormap.from_list("belief", [(0, 0, 0), (0, 1, 0)])
    bar = fig.colorbar(ScalarMappable(cmap=greens), ax=axes[1], fraction=0.046, pad=0.04)
    bar.set_label("occupancy probability (0.5: unknown)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--profile", default="paper", choices=PROFILES)
    parser.add_argument(
        "--seeds", type=int, default=None, help="training seeds (default: 3 paper/beyond, else 1)"
    )
    parser.add_argument("--train", type=int, default=1, help="0: use the shipped checkpoints")
    parser.add_argument("--device", default="auto")
    parser.add_argument("--out", default=None, help="default: results (paper), results/<profile>")
    parser.add_argument("--root", default="outputs/reproduce")
    parser.add_argument("--maze", type=int, default=0, help="1: add the maze-prior table")
    args = parser.parse_args()
    if args.seeds is None:
        args.seeds = DEFAULT_SEEDS.get(args.profile, 1)
    if args.seeds < 1:
        raise SystemExit(f"SEEDS={args.seeds} is not allowed: an integer >= 1")
    start = time.perf_counter()
    device = resolve_device(args.device)
    if args.profile == "beyond":
        from rl_mapping import beyond

        beyond.main(args, device, baseline_run, app_run, LABELS)
        return
    root = Path(args.root) / args.profile
    out = Path(args.out or ("results" if args.profile == "paper" else f"results/{args.profile}"))
    out.mkdir(parents=True, exist_ok=True)
    budgets = profile_budgets(args.profile, device)

    maps = 30 if args.profile == "smoke" else 1000
    # baselines depend on the env and the maps only: one cache for every profile
    baselines = {n: baseline_run(n, device, Path(args.root), maps) for n in BASELINE_NAMES}
    runs: dict[str, list[dict]] = {}
    rows: list[dict[str, Any]] = []
    for arch in ARCHS:
        budget = budgets[arch]
        if args.train:
            if budget.episodes == 0:
                rows.append({"approach": arch, "not_run": True, "note": budget.note})
                continue
            runs[arch] = seed_runs(arch, args.seeds, budget, device, root)
        else:
            shipped = shipped_run(arch, device, 20 if args.profile == "smoke" else 1000)
            if shipped is None:
                note = f"no shipped checkpoint in models/{arch}/: train it (TRAIN=1)"
                rows.append({"approach": arch, "not_run": True, "note": note})
                continue
            runs[arch] = [shipped]
        row = learned_row(arch, runs[arch], budget, bool(args.train))
        if budget.note and args.train:
            row["budget"] += f"; {budget.note}"
        rows.append(row)
    for name in BASELINE_NAMES:
        rows.append(
            {
                "approach": name,
                **{
                    k: v
                    for k, v in baselines[name].items()
                    if k != "returns" and k != "entropy_curve"
                },
                "maps": baselines[name]["episodes"],
                "budget": "no training",
            }
        )

    learned = [r for r in rows if r["approach"] in ARCHS and not r.get("not_run")]
    best = max(learned, key=lambda r: r["mean"]) if learned else None
    verdict = None
    if best:
        myo = baselines["myopic"]
        beats = best["ci95"][0] > myo["ci95"][1]
        overlap = best["ci95"][1] >= myo["ci95"][0]
        word = "beats" if beats else ("does not clearly beat" if overlap else "falls below")
        verdict = (
            f"Best learned agent: {LABELS[best['approach']]} {best['mean']:.2f} "
            f"(95% CI {best['ci95'][0]:.1f}–{best['ci95'][1]:.1f}) {word} myopic "
            f"{myo['mean']:.2f} (95% CI {myo['ci95'][0]:.1f}–{myo['ci95'][1]:.1f}) "
            "on the same held-out maps."
        )

    meta = {
        "profile": args.profile,
        "seeds": args.seeds,
        "trained": bool(args.train),
        "device": torch.cuda.get_device_name() if device.startswith("cuda") else cpu_name(),
        "git": git_revision(),
        "date": datetime.now(timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
        "wall_seconds": 0.0,
        "maps": maps,
    }
    meta["bound"] = upper_bound(EnvConfig())
    meta["train_minutes"] = (
        sum(r.get("train_seconds", 0.0) for rs in runs.values() for r in rs) / 60
    )
    # -- figures, from the runs' JSON
    if runs and args.train:
        plot_learning_curves(runs, baselines, out / "learning_curves.png")
    if best:
        net, _, _ = load_agent(best["run_dirs"][0], EnvConfig(), device)
        policy, who = agent_policy(net), LABELS[best["approach"]]
    else:
        policy, who = make_policy("myopic"), "Myopic"
    frames = episode_frames(policy, device)
    plot_environment(frames, 100, out / "environment.png")
    save_gif(frames[::2], out / "rollout.gif")
    meta["rollout_policy"] = who

    if args.maze:
        maze = maze_table(runs, device, root, 20 if args.profile == "smoke" else 1000)
        write_json(out / "maze_table.json", maze)
        (out / "maze_table.md").write_text(table_markdown(maze))
        print(table_markdown(maze))

    meta["wall_seconds"] = time.perf_counter() - start
    table = {"meta": meta, "rows": rows, "verdict": verdict}
    write_json(out / "table.json", table)
    (out / "table.md").write_text(table_markdown(table))
    print(table_markdown(table))


if __name__ == "__main__":
    main()
