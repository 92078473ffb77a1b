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
from collections.abc import Callable
from dataclasses import asdict, replace
from pathlib import Path

from rl_mapping import checkpoint
from rl_mapping.config import ArchConfig, EnvConfig, TrainApp, TrainConfig
from rl_mapping.eval_config import PolicyConfig
from rl_mapping.figures import plot_team_entropy
from rl_mapping.hardware import resolve_device
from rl_mapping.learners.acting import agent_policy
from rl_mapping.learners.loading import load_agent
from rl_mapping.names import policy_env_problem
from rl_mapping.pages import Column, markdown_table, publish, table_meta
from rl_mapping.policies.evaluation import evaluate
from rl_mapping.run.cache import app_run, baseline_run
from rl_mapping.run.planners import PLANNERS as TUNABLE
from rl_mapping.run.planners import planners_for
from rl_mapping.run.recipes import LABELS, table
from rl_mapping.runinfo import REPO, provenance, read_json, short_revision, write_json

RESULTS = REPO / "results"
SPEC = table("multiagent")  # conf/table/multiagent.yaml: its sensors, planners, settings
SENSOR_ENVS = {name: EnvConfig(**env) for name, env in SPEC["sensors"].items()}
PLANNERS: tuple[str, ...] = tuple(SPEC["planners"])
SETTING_OF: dict[int, str] = SPEC["setting_of"]
ROUND_TWO: dict[int, tuple[str, str]] = {d: (t, s) for d, (t, s) in SPEC["round_two"].items()}


def round_two_cells(agents: list[int], results: Path = RESULTS) -> list[dict | None]:
    """Each D's round-two cell from the committed table of its setting: the row chosen on the
    validation maps (the first learned row where none is marked; None: no such table)."""
    cells: list[dict | None] = []
    for d in agents:
        table, setting = ROUND_TWO.get(d, (None, None))
        path = results / str(table) / "table.json"
        rows = read_json(path)["rows"] if table and path.is_file() else []
        learned = [r for r in rows if r.get("setting") == setting and r["signal"] != "hand-made"]
        if not learned:
            cells.append(None)
            continue
        row = next((r for r in learned if r.get("selected")), learned[0])
        kept = ("mean", "std", "ci95", "coverage", "approach", "signal", "seeds", "maps")
        cells.append({k: row[k] for k in kept} | {"table": f"results/{table}/table.json"})
    return cells


def team_app(env: EnvConfig, args, device: str) -> TrainApp:
    """The learned row's run for D drones (env.num_agents): the paper's MLP and training,
    `args.episodes` episodes of `args.num_envs` lock-step envs, `args.maps` held-out maps."""
    train = TrainConfig(episodes=args.episodes, eval_episodes=args.maps, num_envs=args.num_envs)
    return TrainApp(env=env, arch=ArchConfig(name="mlp"), train=train, device=device)


def planners_at(drones: int, sensor: str) -> dict[str, PolicyConfig]:
    """The table's planners for D drones: tuned for D where a setting has a grid (the local
    sensor), else at their defaults; `frontier_nearest` is the frontier without assigned
    targets (each drone to its nearest new cell: the uncoordinated rule)."""
    keys = tuple(k for k in PLANNERS if k != "frontier_nearest")
    setting = SETTING_OF.get(drones) if sensor == "local" else None
    found = planners_for(setting, keys) if setting else {k: TUNABLE[k] for k in keys}
    return {**found, "frontier_nearest": PolicyConfig(name="frontier", utility="nearest")}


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
    source = meta.get("learned_from")
    if source:
        kept = meta.get("planners_from")
        planners = (
            f"the planners' are kept from the record of git {short_revision(kept['git'])} "
            f"({kept['date']}), each at the options its D's validation grid chose"
            if kept
            else "the planners ran anew, each at the options its D's validation grid chose"
        )
        for remake in meta.get("remade_planners", []):
            rows = ", ".join(LABELS.get(n, n) for n in remake["rows"])
            planners += (
                f"; re-made at their tuned options since: {rows} (git "
                f"{short_revision(remake['git'])}, {remake['date']})"
            )
        learned += (
            f" The MLP rows (the paper-era comparison) are kept from {source['file']} (git "
            f"{short_revision(source['git'])}, {source['date']}), not re-run; {planners} "
            "(results/tuning/)."
        )
    team = [c for c in table["rows"].get("ppo_round_two", []) if c]
    if team:
        learned += (
            " Round two: PPO (parameter sharing, each drone on its own view, the others as a "
            "channel), each D's row the selected one of "
            + ", ".join(
                f"{c['table']} ({c['approach']}, signal {c.get('signal', 'reward')}, "
                f"{c['seeds']} seeds, {c['maps']} maps)"
                for c in team
            )
            + ", where its training and choices are."
        )
    learned += (
        " With D > 1 the sweep splits its lanes between the drones (sweeps.team_lanes) and the "
        "frontier assigns targets drone by drone (planners.assigned_moves): the coordinated "
        "planners; the nearest-cell frontier is the uncoordinated rule."
    )
    lines = [
        f"{meta['sensor_note']} {meta['maps']} held-out maps per cell, the same for every "
        f"approach and D; each drone takes {meta['steps']} steps; team return = entropy drop "
        f"of the shared belief (nats). {learned} {meta['device']}, git "
        f"{short_revision(meta['git'])}, {meta['date']}.",
        "",
    ]
    returns, coverage = [], []  # a row: its label, then one cell a D
    for name, cells in table["rows"].items():
        label = LABELS.get(name, name)
        mean = [f"{c['mean']:.2f} ± {c['std']:.2f}" if c else "–" for c in cells]
        returns.append({"cells": [label, *mean]})
        if cells and all(c and "last100" in c for c in cells):
            last100 = [f"{c['last100'][0]:.2f} ± {c['last100'][1]:.2f}" for c in cells]
            returns.append({"cells": [f"{label}, last 100 training episodes", *last100]})
        covered = [f"{c['coverage']:.3f}" if c else "–" for c in cells]
        coverage.append({"cells": [label, *covered]})
    lines += markdown_table(by_count("D = {d}", counts), returns)
    lines += ["", *markdown_table(by_count("coverage D = {d}", counts), coverage)]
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


def by_count(header: str, counts: list[int]) -> list[Column]:
    """The columns of a table of cells by D (a row: its label, then one cell a D)."""

    def cell(i: int) -> Callable[[dict, dict], str]:
        return lambda r, ctx: r["cells"][i]

    by_d = [Column(header.format(d=d), cell(i + 1)) for i, d in enumerate(counts)]
    return [Column("Approach", cell(0), "---"), *by_d]


def run_counts(args, names: list[str], kept: dict | None, device: str, root: Path, base):
    """Every approach for each D of `args.agents`: → (rows, entropy curves, the MLPs'
    training seconds, their checkpoints' returns by D), an earlier record's MLP rows
    (`kept`) taken as they were."""
    rows: dict[str, list[dict | None]] = {name: [] for name in names}
    curves: dict[str, list[list[float] | None]] = {name: [] for name in names}
    train_seconds = []
    snapshots: dict[int, dict[str, float]] = {}
    for d in args.agents:
        env = replace(base, num_agents=d)
        planners = planners_at(d, args.sensor)
        for name in names:
            if name != "mlp" and policy_env_problem(planners[name].name, d, env.sensor):
                rows[name].append(None)  # a planner for one drone: its cell says "–"
                curves[name].append(None)
                continue
            keep_planner = args.keep_planners and name not in args.remake
            if kept is not None and (name == "mlp" or keep_planner):  # as recorded
                i = kept["meta"]["agents"].index(d)
                rows[name].append(kept["rows"][name][i])
                curves[name].append(kept["entropy_curves"][name][i])
                if name == "mlp":
                    train_seconds.append(kept["meta"]["train_seconds"][i])
                    snapshots[d] = kept["snapshots"].get(str(d), {})
                continue
            if name == "mlp":
                # run dirs keep their first names (k: drones), so cached runs are reused
                result = app_run(team_app(env, args, device), root, f"mlp-{env.sensor}-k{d}")
                train_seconds.append(result.get("train_seconds", 0.0))
            else:
                policy = planners[name]
                result = baseline_run(policy.name, device, root, args.maps, env, policy)
            curves[name].append(result["entropy_curve"])
            cell = {key: result[key] for key in ("mean", "std", "ci95", "coverage")}
            rows[name].append(cell)
            if name == "mlp":  # the policy while it trained, averaged over many updates
                cell["last100"] = [result["last100_mean"], result["last100_std"]]
                snapshots[d] = checkpoint_returns(
                    Path(result["run_dir"]), env, args.snapshot_maps, device
                )
    return rows, curves, train_seconds, snapshots


def remade_planners(kept: dict | None, names: list[str], device: str) -> list[dict]:
    """The kept record's list of planner re-makes, with this one's (`names`, where and when)
    added when there is one."""
    earlier = kept["meta"].get("remade_planners", []) if kept else []
    return [*earlier, {"rows": names, **provenance(device)}] if names else earlier


def parse_args() -> argparse.Namespace:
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
    parser.add_argument(
        "--keep-learned",
        default=None,
        help="with --episodes 0: the MLP rows of this earlier record (e.g. results/"
        "multiagent.json), kept as they were and labelled so, beside planners run anew",
    )
    parser.add_argument(
        "--keep-planners",
        action="store_true",
        help="with --keep-learned: the planner rows of that record too (a page re-drawn with the "
        "round-two rows of the committed tables, nothing evaluated)",
    )
    parser.add_argument(
        "--remake",
        nargs="+",
        default=[],
        choices=PLANNERS,
        help="with --keep-planners: these planner rows run anew at their tuned options (a "
        "planner re-tuned since the record), every other row kept",
    )
    args = parser.parse_args()
    if args.remake and not args.keep_planners:
        raise SystemExit("--remake needs --keep-planners (the rows it does not re-make are kept)")
    if args.keep_planners and not args.keep_learned:
        raise SystemExit("--keep-planners needs --keep-learned FILE (the record they come from)")
    if min(args.agents) < 1 or args.episodes < 0 or min(args.maps, args.snapshot_maps) < 1:
        raise SystemExit("--agents must be >= 1, --episodes >= 0, --maps and --snapshot-maps >= 1")
    return args


def main() -> None:
    args = parse_args()
    start = time.perf_counter()
    device = resolve_device(args.device)
    root, out = Path(args.root), Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    base = SENSOR_ENVS[args.sensor]
    names = ["mlp", *PLANNERS]
    if args.sensor != "local":
        names = [n for n in names if n not in ("infogain", "sweep_carry_on")]  # local only
    kept = read_json(args.keep_learned) if args.keep_learned else None
    if args.episodes == 0 and kept is None:
        names.remove("mlp")
    rows, curves, train_seconds, snapshots = run_counts(args, names, kept, device, root, base)
    if args.sensor == "local":  # the round-two rows of the tables with a setting for each D
        rows = {"ppo_round_two": round_two_cells(args.agents), **rows}
        curves["ppo_round_two"] = [None for _ in args.agents]
    if "mlp" not in names:
        train_seconds = [0.0 for _ in args.agents]
    if kept is not None and [d for d in args.agents if d not in kept["meta"]["agents"]]:
        raise SystemExit(
            f"--keep-learned {args.keep_learned} has no rows for some of {args.agents}"
        )

    suffix = "" if args.sensor == "local" else f"_{args.sensor}"
    sensor_note = (
        "The paper's env (local 3×3 sensor)."
        if args.sensor == "local"
        else f"Range sensor ({base.sensor_range} cells, {base.sensor_fov:.0f}° field of view, "
        "turning by 30°, occluded by buildings)."
    )
    # a record that kept its rows from an earlier one names that one
    origin = (
        {"file": args.keep_learned, "git": kept["meta"]["git"], "date": kept["meta"]["date"]}
        if kept
        else None
    )
    meta = table_meta(
        device,
        start,
        **{
            "learned_from": kept["meta"].get("learned_from") or origin if kept else None,
            "planners_from": kept["meta"].get("planners_from") or origin
            if kept and args.keep_planners
            else None,
            "remade_planners": remade_planners(kept, args.remake, device),
            "planner_options": {
                str(d): {
                    n: asdict(p)
                    for n, p in planners_at(d, args.sensor).items()
                    if n in names and not policy_env_problem(p.name, d, base.sensor)
                }
                for d in args.agents
            },
            "sensor": args.sensor,
            "sensor_note": sensor_note,
            "agents": args.agents,
            "maps": args.maps,
            "snapshot_maps": args.snapshot_maps,
            "steps": base.episode_length,
            "episodes": kept["meta"]["episodes"] if kept else args.episodes,
            "num_envs": kept["meta"]["num_envs"] if kept else args.num_envs,
            "train_seconds": train_seconds,
        },
    )
    table = {"meta": meta, "rows": rows, "snapshots": snapshots}
    title = f"Shared belief entropy with D drones ({args.sensor} sensor)"
    plot_team_entropy(curves, args.agents, out / f"multiagent{suffix}.png", title, LABELS)
    page = table_markdown(table)
    publish(out, {**table, "entropy_curves": curves}, page, f"multiagent{suffix}")


if __name__ == "__main__":
    from rl_mapping.run.runs import exit_codes

    with exit_codes():  # a stop by signal: one line, exit 128 + signal, checkpoints kept
        main()
