"""`make multiagent`: D = 1, 2, 4 drones sharing one belief, every approach, one table, one figure.

For each D: the baselines (greedy per drone, one target each) and an MLP trained with D drones
(parameter sharing, the same A2C and budget for every D) on the same held-out maps, each drone
taking the same T = 300 steps. Writes results/multiagent{,_range}.md, .json and .png (mean
belief entropy against time). Runs and evaluations are cached under outputs/multiagent by a
hash of their config, so a second call only redraws.
"""

from __future__ import annotations

import argparse
import json
import time
from dataclasses import replace
from pathlib import Path

from rl_mapping import checkpoint
from rl_mapping.config import EnvConfig
from rl_mapping.experiments.cache import baseline_run
from rl_mapping.experiments.reproduce import Budget, arch_run
from rl_mapping.experiments.tables import LABELS
from rl_mapping.hardware import resolve_device
from rl_mapping.learners.acting import agent_policy
from rl_mapping.learners.loading import load_agent
from rl_mapping.policies.evaluation import evaluate
from rl_mapping.runinfo import provenance, short_revision, write_json

SENSOR_ENVS = {
    "local": EnvConfig(),  # the paper's env
    "range": EnvConfig(sensor="range", num_actions=6),  # 5 cells, 90°, turning by 30°
}


def checkpoint_returns(run_dir: Path, env: EnvConfig, maps: int, device: str) -> dict:
    """Held-out mean return of every checkpoint a run saved, by episode: how far the policy
    still moves between snapshots (cached in the run dir)."""

    path = run_dir / f"eval_checkpoints_{maps}.json"
    if path.is_file():
        return json.loads(path.read_text())
    out = {}
    for file in sorted((run_dir / checkpoint.CHECKPOINT_DIR).glob("*.pt")):
        net, _, _ = load_agent(str(file), env, device)
        episode = checkpoint.load(file)["episode"]
        out[str(episode)] = evaluate(agent_policy(net), env, maps, device=device)["mean"]
    write_json(path, out)
    return out


def table_markdown(table: dict) -> str:
    meta, counts = table["meta"], table["meta"]["agents"]
    learned = (
        f"Learned: an MLP per D, trained {meta['episodes']} episodes with D drones (parameter "
        f"sharing, A2C, {meta.get('num_envs', 1)} lock-step envs)."
        if meta["episodes"]
        else "No learned rows (--episodes 0)."
    )
    lines = [
        f"{meta['sensor_note']} {meta['maps']} held-out maps per cell, the same for every "
        f"approach and D; each drone takes {meta['steps']} steps; team return = entropy drop "
        f"of the shared belief (nats). {learned} {meta['device']}, git "
        f"{short_revision(meta['git'])}, {meta['date']}.",
        "",
        "| Approach | " + " | ".join(f"D = {d}" for d in counts) + " |",
        "|---|" + "---:|" * len(counts),
    ]
    for name, cells in table["rows"].items():
        text = [f"{c['mean']:.2f} ± {c['std']:.2f}" if c else "–" for c in cells]
        lines.append(f"| {LABELS.get(name, name)} | " + " | ".join(text) + " |")
        if cells and all(c and "last100" in c for c in cells):
            text = [f"{c['last100'][0]:.2f} ± {c['last100'][1]:.2f}" for c in cells]
            label = f"{LABELS.get(name, name)}, last 100 training episodes"
            lines.append(f"| {label} | " + " | ".join(text) + " |")
    lines += ["", "| Approach | " + " | ".join(f"coverage D = {d}" for d in counts) + " |"]
    lines.append("|---|" + "---:|" * len(counts))
    for name, cells in table["rows"].items():
        text = [f"{c['coverage']:.3f}" if c else "–" for c in cells]
        lines.append(f"| {LABELS.get(name, name)} | " + " | ".join(text) + " |")
    snapshots = table.get("snapshots") or {}
    if snapshots:
        lines += [
            "",
            f"Held-out mean return ({meta['snapshot_maps']} maps) of each checkpoint the MLP "
            "runs saved, by training episode (the last is the final net):",
            "",
        ]
        for d, by_episode in snapshots.items():
            listed = ", ".join(f"{int(e)}: {r:.1f}" for e, r in by_episode.items())
            lines.append(f"- D = {d}: {listed}")
    if meta["episodes"]:
        train = [f"D = {d}: {s:.0f} s" for d, s in zip(counts, meta["train_seconds"], strict=True)]
        lines += ["", "Training time of the MLPs: " + ", ".join(train) + "."]
    return "\n".join(lines) + "\n"


def plot(curves: dict[str, list[list[float] | None]], counts: list[int], path: Path, title: str):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    styles = {"mlp": "-", "myopic": "--", "frontier": "-.", "random": ":"}  # the rest: table only
    fig, ax = plt.subplots(figsize=(9.5, 4.2))
    for name, per_count in curves.items():
        if name not in styles:
            continue
        for i, (d, curve) in enumerate(zip(counts, per_count, strict=True)):
            if curve is None:
                continue
            ax.plot(curve, ls=styles[name], color=f"C{i}", lw=1.4,
                    label=f"{LABELS.get(name, name)}, D = {d}")  # fmt: skip
    ax.set_xlabel("step (per drone)")
    ax.set_ylabel("mean belief entropy (nats)")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="center left", bbox_to_anchor=(1.01, 0.5))
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--sensor", default="local", choices=sorted(SENSOR_ENVS))
    parser.add_argument("--agents", type=int, nargs="+", default=[1, 2, 4])
    parser.add_argument("--episodes", type=int, default=4000, help="training budget per D")
    parser.add_argument("--num-envs", type=int, default=16, help="lock-step envs of the MLPs")
    parser.add_argument("--maps", type=int, default=1000, help="held-out maps per evaluation")
    parser.add_argument(
        "--snapshot-maps", type=int, default=200, help="held-out maps for each checkpoint"
    )
    parser.add_argument("--device", default="auto")
    parser.add_argument("--out", default="results")
    parser.add_argument("--root", default="outputs/multiagent")
    args = parser.parse_args()
    if min(args.agents) < 1 or args.episodes < 0 or min(args.maps, args.snapshot_maps) < 1:
        raise SystemExit("--agents must be >= 1, --episodes >= 0, --maps and --snapshot-maps >= 1")
    start = time.perf_counter()
    device = resolve_device(args.device)
    root, out = Path(args.root), Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    base = SENSOR_ENVS[args.sensor]
    names = ["mlp", "myopic", "infogain", "frontier_classic", "frontier", "random"]
    if args.sensor != "local":
        names.remove("infogain")  # closed form for the local sensor only
    if args.episodes == 0:
        names.remove("mlp")
    rows: dict[str, list[dict | None]] = {name: [] for name in names}
    curves: dict[str, list[list[float] | None]] = {name: [] for name in names}
    train_seconds = []
    snapshots: dict[int, dict[str, float]] = {}
    for d in args.agents:
        env = replace(base, num_agents=d)
        for name in names:
            if name == "mlp":
                budget = Budget(args.episodes, args.maps, num_envs=args.num_envs)
                # run dirs keep their first names (k: drones), so cached runs are reused
                result = arch_run("mlp", 0, budget, device, root, env, f"mlp-{env.sensor}-k{d}")
                train_seconds.append(result.get("train_seconds", 0.0))
            else:
                result = baseline_run(name, device, root, args.maps, env)
            curves[name].append(result["entropy_curve"])
            cell = {key: result[key] for key in ("mean", "std", "ci95", "coverage")}
            rows[name].append(cell)
            if name == "mlp":  # the policy while it trained, averaged over many updates
                cell["last100"] = [result["last100_mean"], result["last100_std"]]
                snapshots[d] = checkpoint_returns(
                    Path(result["run_dir"]), env, args.snapshot_maps, device
                )
    if "mlp" not in names:
        train_seconds = [0.0 for _ in args.agents]

    suffix = "" if args.sensor == "local" else f"_{args.sensor}"
    sensor_note = (
        "The paper's env (local 3×3 sensor)."
        if args.sensor == "local"
        else f"Range sensor ({base.sensor_range} cells, {base.sensor_fov:.0f}° field of view, "
        "turning by 30°, occluded by buildings)."
    )
    meta = {
        "sensor": args.sensor,
        "sensor_note": sensor_note,
        "agents": args.agents,
        "maps": args.maps,
        "snapshot_maps": args.snapshot_maps,
        "steps": base.episode_length,
        "episodes": args.episodes,
        "num_envs": args.num_envs,
        "train_seconds": train_seconds,
        **provenance(device),
        "wall_seconds": time.perf_counter() - start,
    }
    table = {"meta": meta, "rows": rows, "snapshots": snapshots}
    write_json(out / f"multiagent{suffix}.json", {**table, "entropy_curves": curves})
    (out / f"multiagent{suffix}.md").write_text(table_markdown(table))
    title = f"Shared belief entropy with D drones ({args.sensor} sensor)"
    plot(curves, args.agents, out / f"multiagent{suffix}.png", title)
    print(table_markdown(table))


if __name__ == "__main__":
    from rl_mapping.experiments.runs import exit_codes

    with exit_codes():  # a stop by signal: one line, exit 128 + signal, checkpoints kept
        main()
