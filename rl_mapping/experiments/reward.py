"""`make reproduce-table PROFILE=rl`: agents trained by reward alone against every planner.

The recipe is `conf/experiment/ppo_reward.yaml` (PPO + GAE, the egocentric net, the
failed-move / time / visited channels; no teacher, no planner, no imitation weights). Honest
selection: every choice of the recipe (its levers, its length, how its agent acts) was read
off the validation maps of its `train.eval_seed`; Table 1's maps (eval.seed 0) are the test
set, read here once per row. Each row shows both: the test maps (the headline) and the
validation maps.

TRAIN=1 trains `--seeds` seeds (finished runs reused from the cache, an interrupted one
resumed) and evaluates each on the 1000 test maps, sampling from π, greedy and at the
sampling temperature (of TEMPERATURES) best on the validation maps; TRAIN=0
evaluates the shipped agents (models/ppo_reward/seed<s>/) anew on the test maps and reads
their training records (validation curve and 1000-map validation result) from their
eval.json. The planners run on both map sets (cached). Writes results/rl/table.json and .md,
learning_curves.png (validation return against training wall-clock) and rollout.gif.
"""

from __future__ import annotations

import json
import time
from argparse import Namespace
from pathlib import Path

import numpy as np

from rl_mapping.config import EnvConfig
from rl_mapping.env.render import episode_frames, save_gif
from rl_mapping.experiments.study import (
    MAPS,
    PAPER_MARKS,
    PLANNERS,
    RESULTS,
    TEST_SEED,
    Study,
    acting_line,
    acting_policy,
    best_planner,
    inherited_seconds,
    planner_row,
    plot_curves,
    recipe_rows,
    rows_markdown,
    shipped_runs,
    time_to_line,
    validation_result,
    whole_curve,
    world,
)
from rl_mapping.learners.acting import agent_policy
from rl_mapping.learners.loading import load_agent
from rl_mapping.policies.bound import upper_bound
from rl_mapping.run.cache import app_run, baseline_run
from rl_mapping.run.recipes import recipe, table
from rl_mapping.run.shipping import keep_run_records, ship
from rl_mapping.runinfo import provenance, write_json

COMMITTED = RESULTS / "rl"  # the table's run records and the levers' curves
RECIPES = tuple(table("rl")["recipes"])
RECIPE = RECIPES[0]  # the headline recipe (round two, issue #51)
FIRST = table("rl")["levers_of"]  # round one: the levers' recipe, its shipped agents beside
LEVERS = {name: tuple(overrides) for name, overrides in table("rl")["levers"].items()}
# Validation returns the learned agent is timed to: myopic, the frontier planner and the
# carry-on sweep of Table 1's maps (the issue's marks).
MARKS = PAPER_MARKS
TEMPERATURES = tuple(table("rl")["temperatures"])
STUDIES = {
    name: Study(
        recipe=name,
        label=" ".join(entry["label"].split()),
        committed=(COMMITTED / entry["records"]).resolve(),
        planners=PLANNERS,
        marks=MARKS,
        temperatures=TEMPERATURES,
    )
    for name, entry in table("rl")["recipes"].items()
}


def study(name: str = RECIPE) -> Study:
    return STUDIES[name]


def table_markdown(table: dict) -> str:
    meta, rows = table["meta"], table["rows"]
    learned, hand = rows[0], best_planner(rows)
    lines = [
        f"Test maps: the {meta['maps']} of Table 1 (eval.seed {meta['test_seed']}); every "
        f"choice made on the validation maps (eval.seed {meta['validation_seed']}, "
        f"{meta['maps']} maps). Learned rows: {meta['seeds']} training seeds pooled, sampling "
        f"from π unless greedy or at a temperature T (softmax(logits / T)). Device "
        f"{meta['device']}, git {meta['git'][:12]}, {meta['date']}; agents "
        f"{'trained here' if meta['trained'] else 'shipped, evaluated anew'}.",
        "",
        *rows_markdown(rows),
        "",
        f"Best hand-made policy without the true map: {hand['label']} {hand['mean']:.2f}; "
        f"the reward-trained agent is {learned['mean'] - hand['mean']:+.2f} from it on the test "
        f"maps. Ceiling {meta['bound']:.2f} (`python -m rl_mapping.policies.bound`).",
        "",
        time_to_line(study(), learned),
        "",
        f"Reproduce a seed from its shipped weights: `{learned['evaluate']}` (add eval.seed=… "
        "for maps of your own).",
    ]
    return "\n".join(lines) + "\n"


def recipe_runs(name: str, args, device: str, root: Path, overrides: tuple[str, ...]) -> list:
    """The seeds of recipe `name`: trained (cached runs reused, an interrupted one resumed)
    when `args.train`, else the shipped agents' records."""
    if not args.train:
        return shipped_runs(study(name), args.seeds)
    return [
        app_run(
            recipe(name, f"seed={s}", f"device={device}", *overrides),
            root / "rl",
            f"{name}-seed{s}",
        )
        for s in range(args.seeds)
    ]


def main(
    args,
    device: str,
    overrides: tuple[str, ...] = (),
    maps: int = MAPS,
    recipes: tuple[str, ...] = RECIPES,
) -> None:
    """Train (or load the shipped) seeds of the headline recipe, `recipes[0]`, with
    `overrides` on top (the tests' small budgets); the older recipes' shipped agents beside
    it; evaluate them and the planners on `maps` maps of both sets, write the table, the
    curves, the end-game figure and a GIF."""
    start = time.perf_counter()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    root = Path(args.root)
    headline = recipes[0]
    app = recipe(headline, f"device={device}", *overrides)
    runs = recipe_runs(headline, args, device, root, overrides)
    rows = recipe_rows(study(headline), runs, app, device, maps)
    runs_of = {headline: runs}
    for older in recipes[1:]:  # always their shipped agents (TRAIN=1 trains the headline)
        shipped = Namespace(train=0, seeds=args.seeds)
        older_app = recipe(older, f"device={device}")
        runs_of[older] = recipe_runs(older, shipped, device, root, ())
        rows += recipe_rows(study(older), runs_of[older], older_app, device, maps)
    planners = [
        planner_row(study(), name, policy, app.env, device, root, app.train.eval_seed, maps)
        for name, policy in PLANNERS.items()
    ]
    rows += planners
    meta = {
        "profile": "rl",
        "recipe": f"python train.py +experiment={headline}",
        "trained": bool(args.train),
        "maps": maps,
        "test_seed": TEST_SEED,
        "validation_seed": app.train.eval_seed,
        "seeds": args.seeds,
        **provenance(device),
        "bound": upper_bound(EnvConfig()),
        "train_seconds": rows[0]["train_seconds"],
    }
    if args.train:  # beside the table, where study(headline).committed is for results/rl
        kept = ("eval.json", "eval_test*.json", "eval_validation*.json", "train_returns.json")
        folder = out / study(headline).committed.relative_to(COMMITTED)
        keep_run_records(runs, folder / "runs", kept)
    if getattr(args, "ship", 0):
        ship(runs, headline)
    title = "PPO from reward alone: return on validation maps during training"
    plot_curves(runs, planners, out / "learning_curves.png", title)
    selected = rows[0]
    best = max(zip(runs, selected["seed_means"], strict=True), key=lambda pair: pair[1])[0]
    net, _, _ = load_agent(best["run_dir"], app.env, device)
    policy = acting_policy(net, selected["temperature"])  # as the selected row acts
    save_gif(episode_frames(policy, device, env_cfg=app.env)[::2], out / "rollout.gif")
    meta["end_game"] = end_game(study(headline), runs, selected, planners, app, device, out, root)
    meta["wall_seconds"] = time.perf_counter() - start
    tried = [*curve_lines(runs_of), *lever_lines(runs_of.get(FIRST, runs), COMMITTED / "levers")]
    tried += acting_line(selected)
    table = {"meta": meta, "rows": rows, "levers": tried}
    write_json(out / "table.json", table)
    (out / "table.md").write_text(table_markdown(table))
    levers = "Levers tried (validation maps, 100 a point):\n\n" + "\n".join(tried)
    (out / "levers.md").write_text(levers + "\n")
    print(table_markdown(table))
    print(levers)


def end_game(
    the: Study,
    runs: list[dict],
    selected: dict,
    planners: list[dict],
    app,
    device: str,
    out: Path,
    root: Path,
) -> dict:
    """Entropy removed by step t on the validation maps: the selected agent (its seeds'
    mean, acting as the row acts) against the best planner on the same maps, as
    end_game.png, the curves in the table's meta and TensorBoard scalars (end_game/…, step t)
    in `root`/rl/end_game. → {"removed": {"agent": [T + 1], "<planner>": [T + 1]}, ...}."""
    from rl_mapping.learners.tb import Logger

    seed, temperature = app.train.eval_seed, selected["temperature"]
    maps = selected["maps"]
    curves = [  # π's own: the run's final evaluation on these maps (its eval.json)
        run["entropy_curve"]
        if temperature == 1.0
        else validation_result(the, run, app.env, seed, device, temperature, maps)["entropy_curve"]
        for run in runs
    ]
    agent = np.mean([np.asarray(c) for c in curves], axis=0)
    hand = best_planner(planners)
    policy = PLANNERS[hand["approach"]]
    env = world(app.env)
    planner = baseline_run(policy.name, device, root, maps, env=env, policy=policy, seed=seed)
    theirs = np.asarray(planner["entropy_curve"])
    removed = {
        "agent": (agent[0] - agent).tolist(),
        hand["approach"]: (theirs[0] - theirs).tolist(),
    }
    plot_end_game(removed, out / "end_game.png", hand["label"], maps, seed)
    logger = Logger(root / "rl" / "end_game", {"recipe": the.recipe, "planner": hand["approach"]})
    for t, (a, b) in enumerate(zip(*removed.values(), strict=True)):
        logger.scalar("end_game/agent_minus_planner", a - b, t)
        logger.scalar("end_game/agent_removed", a, t)
        logger.scalar(f"end_game/{hand['approach']}_removed", b, t)
    logger.close()
    return {"removed": removed, "maps": maps, "eval_seed": seed, "planner": hand["approach"]}


def train_seed(
    seed: int,
    device: str = "cpu",
    root: str = "outputs/reproduce",
    lever: str | None = None,
    recipe_name: str | None = None,
) -> dict:
    """Seed `seed` of a recipe (default the headline's; a lever's overrides go on the first
    recipe, whose levers they are) in the profile's cache: the exact run TRAIN=1 makes (reused
    when finished, resumed when interrupted). `make train-rl` runs the seeds side by side."""
    recipe_name = recipe_name or (FIRST if lever else RECIPE)
    extra = LEVERS[lever] if lever else ()
    app = recipe(recipe_name, f"seed={seed}", f"device={device}", *extra)
    name = f"{recipe_name}-{lever}" if lever else recipe_name
    run = app_run(app, Path(root) / "rl", f"{name}-seed{seed}")
    if lever:  # its validation result and curve, committed for levers.md
        keep_run_records([run], COMMITTED / "levers" / lever, ("eval.json", "train_returns.json"))
    return run


AVERAGING = "averaging.json"  # in levers/ for the recipe, in levers/<name>/ for a lever's runs
# train.average_last's options against the final weights, on each seed's finished run: the
# newest saves of the run (final.pt first) averaged weight by weight, or as a logit ensemble.
AVERAGING_OPTIONS = {  # name: (saves, as an ensemble)
    "final weights": (1, False),
    "last 2": (2, False),
    "last 4": (4, False),
    "last 4, logit ensemble": (4, True),
}


def compare_averaging(
    seeds: int = 3, root: str = "outputs/reproduce", maps: int = MAPS, lever: str | None = None
) -> dict:
    """Each averaging option of each seed's cached run (of the recipe, or of `lever`) on
    `maps` validation maps (the choice of `train.average_last`, results/rl/README.md item 6):
    `python -m rl_mapping.experiments.reward --compare-averaging [--lever NAME]`, written to
    results/rl/levers/[<lever>/]averaging.json (a seed not in the cache is trained first, as
    TRAIN=1 would)."""
    import tempfile

    from rl_mapping import checkpoint
    from rl_mapping.learners.loading import write_ensemble
    from rl_mapping.policies.evaluation import evaluate

    app = recipe(RECIPE)
    means: dict[str, list[float]] = {name: [] for name in AVERAGING_OPTIONS}
    with tempfile.TemporaryDirectory() as tmp:
        for seed in range(seeds):
            saves = checkpoint.candidates(train_seed(seed, root=root, lever=lever)["run_dir"])
            for name, (last, ensemble) in AVERAGING_OPTIONS.items():
                files, folder = saves[:last][::-1], Path(tmp) / f"{seed}-{name}"
                if ensemble:
                    write_ensemble(folder, files)
                elif last > 1:
                    checkpoint.average(files, folder / checkpoint.CHECKPOINT_DIR / "final.pt")
                path = files[0] if last == 1 else folder
                net, _, _ = load_agent(str(path), app.env, "cpu")
                result = evaluate(agent_policy(net), app.env, maps, app.train.eval_seed)
                means[name].append(result["mean"])
                print(f"seed {seed}, {name}: {result['mean']:.2f}")
    record = {"maps": maps, "validation_seed": app.train.eval_seed, "seed_means": means}
    write_json(COMMITTED / "levers" / (lever or "") / AVERAGING, record)
    return record


def averaging_line(path: Path, lever: str | None = None) -> list[str]:
    """The averaging options' validation means (`compare_averaging`: of the recipe's runs,
    or of `lever`'s), for levers.md."""
    if not path.is_file():
        return []
    record = json.loads(path.read_text())
    options = "; ".join(
        f"{name} {' / '.join(f'{m:.2f}' for m in seeds)} (mean {sum(seeds) / len(seeds):.2f})"
        for name, seeds in record["seed_means"].items()
    )
    runs = f", runs of lever {lever}" if lever else ""
    return [
        f"- saves averaged (`train.average_last`){runs}, {record['maps']} maps, seeds: {options}"
    ]


def curve_lines(runs_of: dict[str, list[dict]]) -> list[str]:
    """The headline recipe's validation curve beside each older recipe's same seed at the same
    episodes (its levers all at once, against the recipe they change)."""
    (headline, runs), *older = runs_of.items()
    lines = []
    for name, their_runs in older:
        theirs = {r["config"]["seed"]: r for r in their_runs}
        for run in runs:
            seed = run["config"]["seed"]
            base = {e["episode"]: e["return"] for e in theirs.get(seed, {}).get("evals", [])}
            points = ", ".join(  # episodes counted from nothing (a carried-on run's too)
                f"{e['episode']}: {e['return']:.1f}"
                + (f" ({base[e['episode']]:.1f})" if e["episode"] in base else "")
                for e in whole_curve(run)
            )
            line = f"- `{headline}` against `{name}` ({name}'s figures in brackets), seed {seed}: "
            line += f"episode: validation return {points}; final agent {run['mean']:.2f}"
            if seed in theirs:
                line += f" ({theirs[seed]['mean']:.2f})"
            seconds = run["train_seconds"] + inherited_seconds(run)
            lines.append(line + f" on {run['episodes']} maps, in {seconds:.0f} s in all")
    return lines


def lever_lines(runs: list[dict], levers: Path) -> list[str]:
    """For each lever kept in `levers`/<name>/seed<s>/train_returns.json: its validation
    curve beside the recipe's same seed at the same episodes (a lever stopped early shows
    the points it reached)."""
    recipe_curves = {r["config"]["seed"]: r.get("evals") or [] for r in runs}
    recipe_finals = {r["config"]["seed"]: r for r in runs}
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
        line = f"- `{overrides}`, seed {seed}: episode: validation return (recipe) {points}"
        if (folder / "eval.json").is_file():  # a finished lever: its final agent, 1000 maps
            final = json.loads((folder / "eval.json").read_text())
            line += f"; final agent {final['mean']:.2f} on {final['episodes']} maps"
            if seed in recipe_finals:
                line += f" (recipe {recipe_finals[seed]['mean']:.2f})"
            line += f", trained in {final['train_seconds']:.0f} s"
        lines.append(line)
    for path in [levers / AVERAGING, *sorted(levers.glob(f"*/{AVERAGING}"))]:
        lines += averaging_line(path, None if path.parent == levers else path.parent.name)
    return lines


def plot_end_game(removed: dict[str, list[float]], path: Path, planner: str, maps: int, seed: int):
    """Entropy removed by step t, the agent and the best planner on the same maps (top), and
    the agent minus the planner (bottom: where it gains and where it gives back)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    (name, agent_removed), (_, hand_removed) = removed.items()
    agent, hand = np.asarray(agent_removed), np.asarray(hand_removed)
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    top.plot(agent, color="C3", label=f"learned ({name})")
    top.plot(hand, color="k", label=planner)
    top.set_ylabel("entropy removed by step t (nats)")
    top.legend(fontsize=7, loc="lower right")
    bottom.plot(agent - hand, color="C3")
    bottom.axhline(0, color="k", lw=0.8)
    bottom.set_ylabel("learned − planner (nats)")
    bottom.set_xlabel("step t")
    top.set_title(f"End game on {maps} validation maps (eval.seed {seed})", fontsize=9)
    for ax in (top, bottom):
        ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


if __name__ == "__main__":
    import argparse

    import torch

    from rl_mapping.run.runs import exit_codes

    parser = argparse.ArgumentParser(description="train one seed of the rl profile's recipe")
    what = parser.add_mutually_exclusive_group(required=True)
    what.add_argument("--train-seed", type=int)
    what.add_argument(
        "--compare-averaging", action="store_true", help="train.average_last's options"
    )
    parser.add_argument("--lever", choices=sorted(LEVERS), default=None)
    parser.add_argument("--root", default="outputs/reproduce")
    parser.add_argument("--recipe", default=None, help=f"a conf/experiment/ name ({RECIPE})")
    args = parser.parse_args()
    torch.set_num_threads(1)  # one process a core: `make train-rl`
    with exit_codes():
        if args.compare_averaging:
            compare_averaging(root=args.root, lever=args.lever)
        else:
            run = train_seed(
                args.train_seed, root=args.root, lever=args.lever, recipe_name=args.recipe
            )
            print(run["mean"])
