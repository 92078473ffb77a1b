"""`make reproduce-table`: the paper's Table 1, its figures and a rollout, from one command.

Trains the three architectures (or loads the shipped checkpoints with --train 0), evaluates
them and the baselines on the same held-out maps, and writes results/table.md, table.json,
learning_curves.png, environment.png and rollout.gif, all generated from the runs' JSON.
Finished runs are reused (rl_mapping.run.cache): a run dir is named by a hash of its
config and skipped when its eval.json exists; an interrupted run resumes from its last
checkpoint. The rows and the page are built in rl_mapping.experiments.tables, the figures in
rl_mapping.figures. The command line of every table is rl_mapping/experiments/__main__.py.
"""

from __future__ import annotations

import json
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from rl_mapping.config import ArchConfig, EnvConfig, TrainApp, TrainConfig
from rl_mapping.env.render import episode_frames, save_gif
from rl_mapping.eval_config import PolicyConfig
from rl_mapping.experiments.tables import arch_row, table_markdown, train_seconds
from rl_mapping.figures import plot_environment, plot_learning_curves
from rl_mapping.learners.acting import agent_policy
from rl_mapping.learners.loading import load_agent
from rl_mapping.pages import publish, table_meta
from rl_mapping.policies.bound import upper_bound
from rl_mapping.policies.evaluation import evaluate
from rl_mapping.policies.registry import make_policy
from rl_mapping.run.cache import baseline_run, batch_runs
from rl_mapping.run.planners import planners_for
from rl_mapping.run.recipes import LABELS, recipe, table
from rl_mapping.run.shipping import ship, shipped_runs
from rl_mapping.run.verify import RETURNS_FILE
from rl_mapping.runinfo import write_json

TABLE_ARCHS = ("resnet", "cnn", "mlp")  # Table 1's learned rows, in its order
# Table 1's planner rows (keys of planners.PLANNERS, at the paper's tuning): conf/table/paper.yaml.
BASELINE_NAMES: tuple[str, ...] = tuple(table("paper")["planners"])


@dataclass(frozen=True)
class Budget:
    episodes: int  # training episodes (0: not trained in this profile on this device)
    eval_episodes: int  # held-out maps for the learned agent
    note: str = ""
    num_envs: int = 1  # 1: the paper's single env; 16: our lock-step batch (`quick`)
    eval_every: int = 0  # episodes between 200-map held-out evaluations (the eval/return curve)


def profile_budgets(profile: str, device: str) -> dict[str, Budget]:
    """Each arch's budget in `profile` (conf/table/paper.yaml; a GPU-less machine gets the
    `cpu:` budgets where a profile has them)."""
    spec, gpu = table("paper"), device.startswith("cuda")
    if profile == "paper":  # the recipes conf/experiment/paper_<arch>.yaml
        budgets = {a: recipe_budget(recipe(name)) for a, name in spec["paper_recipes"].items()}
        cpu = spec["paper_cpu"]
    elif profile in spec["budgets"]:
        budgets = {a: Budget(**b) for a, b in spec["budgets"][profile].items() if a != "cpu"}
        cpu = spec["budgets"][profile].get("cpu", {})
    else:
        allowed = ["paper", *spec["budgets"]]
        raise SystemExit(f"PROFILE={profile!r} is not allowed: choose one of {allowed}")
    return budgets if gpu else {**budgets, **{a: Budget(**b) for a, b in cpu.items()}}


def recipe_budget(app: TrainApp) -> Budget:
    """A recipe's training budget (what a profile varies; the rest is the paper's)."""
    train = app.train
    return Budget(train.episodes, train.eval_episodes, "", train.num_envs, train.eval_every)


def budget_app(arch: str, seed: int, budget: Budget, device: str, env: EnvConfig | None = None):
    train = TrainConfig(
        episodes=budget.episodes,
        eval_episodes=budget.eval_episodes,
        num_envs=budget.num_envs,
        eval_every=budget.eval_every,
    )
    return TrainApp(
        env=env or EnvConfig(), arch=ArchConfig(name=arch), train=train, seed=seed, device=device
    )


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
    for name, policy in planners_for("maze", BASELINE_NAMES).items():
        result = baseline_run(policy.name, device, root, maps, env, policy)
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


def arch_rows(args, device: str, root: Path) -> tuple[dict[str, list[dict]], list[dict]]:
    """Each architecture's runs (trained, reused or shipped) and its row, or a "not run" row
    saying why. → (runs by arch, rows)."""
    budgets = profile_budgets(args.profile, device)
    runs: dict[str, list[dict]] = {}
    rows: list[dict[str, Any]] = []
    for arch in TABLE_ARCHS:
        budget = budgets[arch]
        if args.train:
            if budget.episodes == 0:
                rows.append({"approach": arch, "not_run": True, "note": budget.note})
                continue
            apps = [budget_app(arch, s, budget, device) for s in range(args.seeds)]
            runs[arch] = batch_runs(apps, root, arch)
        else:
            shipped = shipped_runs(arch, device, 20 if args.profile == "smoke" else 1000)
            if not shipped:  # a budget this device cannot run says so, as TRAIN=1 would
                note = budget.note or f"no shipped checkpoint in models/{arch}/: train it (TRAIN=1)"
                rows.append({"approach": arch, "not_run": True, "note": note})
                continue
            runs[arch] = shipped
        row = arch_row(arch, runs[arch], bool(args.train))
        if budget.note and args.train:
            row["budget"] += f"; {budget.note}"
        rows.append(row)
    return runs, rows


def baseline_row(name: str, result: dict, policy: PolicyConfig | None = None) -> dict[str, Any]:
    """A hand-made policy's row: its cached evaluation without the per-map lists, labelled
    with the options its tuning chose (`study.tuned_note`)."""
    from rl_mapping.experiments.study import tuned_note

    row = {k: v for k, v in result.items() if k not in ("returns", "entropy_curve")}
    label = LABELS.get(name, name) + (tuned_note(name, policy) if policy else "")
    budget = "no training" + ("; options chosen on validation maps" if "[" in label else "")
    return {"approach": name, **row, "label": label, "maps": result["episodes"], "budget": budget}


def verdict(rows: list[dict], myopic: dict) -> tuple[dict | None, str | None]:
    """The best learned row and one sentence placing it against myopic's 95% CI."""
    learned = [r for r in rows if r["approach"] in TABLE_ARCHS and not r.get("not_run")]
    if not learned:
        return None, None
    best = max(learned, key=lambda r: r["mean"])
    beats = best["ci95"][0] > myopic["ci95"][1]
    overlap = best["ci95"][1] >= myopic["ci95"][0]
    word = "beats" if beats else ("does not clearly beat" if overlap else "falls below")
    return best, (
        f"Best learned agent: {LABELS[best['approach']]} {best['mean']:.2f} "
        f"(95% CI {best['ci95'][0]:.1f}–{best['ci95'][1]:.1f}) {word} myopic "
        f"{myopic['mean']:.2f} (95% CI {myopic['ci95'][0]:.1f}–{myopic['ci95'][1]:.1f}) "
        "on the same held-out maps."
    )


def draw(runs, baselines, best: dict | None, device: str, out: Path, train: bool) -> str:
    """learning_curves.png (trained runs), environment.png and rollout.gif of the best learned
    agent (myopic if none). → who the rollout shows."""
    if runs and train:
        plot_learning_curves(runs, baselines, out / "learning_curves.png", LABELS)
    if best:
        net, _, _ = load_agent(best["run_dirs"][0], EnvConfig(), device)
        policy, who = agent_policy(net), LABELS[best["approach"]]
    else:
        policy, who = make_policy("myopic"), "Myopic"
    frames = episode_frames(policy, device)
    plot_environment(frames, 100, out / "environment.png")
    save_gif(frames[::2], out / "rollout.gif")
    return who


def main(args, device: str) -> None:
    """Table 1 in `args.profile`'s budgets (paper, quick, smoke): train or load the shipped
    agents, evaluate them beside the planners, write the table, its figures and rollout."""
    start = time.perf_counter()
    root = Path(args.root) / args.profile
    if args.train_only:
        budget = profile_budgets(args.profile, device)[args.train_only]
        if budget.episodes == 0:
            raise SystemExit(f"--train-only {args.train_only}: {budget.note}")
        apps = [budget_app(args.train_only, s, budget, device) for s in range(args.seeds)]
        batch_runs(apps, root, args.train_only)
        return
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    maps = 30 if args.profile == "smoke" else 1000
    # baselines depend on the env and the maps only: one cache for every profile
    policies = planners_for("paper", BASELINE_NAMES)
    baselines = {
        n: baseline_run(p.name, device, Path(args.root), maps, policy=p)
        for n, p in policies.items()
    }
    runs, rows = arch_rows(args, device, root)
    rows += [baseline_row(name, baselines[name], policies[name]) for name in BASELINE_NAMES]
    best, sentence = verdict(rows, baselines["myopic"])
    rollout_policy = draw(runs, baselines, best, device, out, bool(args.train))
    if args.maze:
        maze = maze_table(runs, device, root, 20 if args.profile == "smoke" else 1000)
        publish(out, maze, table_markdown(maze), "maze_table")
    if args.ship:
        for arch, arch_runs in runs.items():
            ship(arch_runs, arch)
    meta = table_meta(
        device,
        start,
        profile=args.profile,
        seeds=args.seeds,
        trained=bool(args.train),
        maps=maps,
        bound=upper_bound(EnvConfig()),
        train_minutes=sum(train_seconds(rs) for rs in runs.values()) / 60,
        train_minutes_by_arch={arch: train_seconds(rs) / 60 for arch, rs in runs.items()},
        rollout_policy=rollout_policy,
    )
    table = {"meta": meta, "rows": rows, "verdict": sentence}
    # each planner's per-map returns: what `make verify` compares a fresh evaluation with
    planner_returns = {
        name: {
            "returns": baselines[name]["returns"],
            "seconds": baselines[name]["seconds"],
            "policy_config": asdict(policies[name]),
        }
        for name in BASELINE_NAMES
    }
    write_json(out / RETURNS_FILE, {"seed": 0, "maps": maps, "returns": planner_returns})
    publish(out, table, table_markdown(table))
    print(f"wrote {out}/" + ("" if args.publish else " (PUBLISH=1 rewrites results/ instead)"))
