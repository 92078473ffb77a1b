"""`make reproduce-table PROFILE=rl|settings`: learned recipes against every planner, each
table one spec, conf/table/<table>.yaml.

A table is settings; a setting is its recipes (conf/experiment/<recipe>.yaml) beside every
hand-made policy at the options its validation grid chose there (conf/table/tuning.yaml; one
built for another sensor or for one drone says why in its row). The first recipe heads its
setting: TRAIN=1 trains its seeds (cached runs reused, an interrupted one resumed, a `python
train.py +experiment=<recipe> seed=S` run of the same config adopted), TRAIN=0 evaluates its
shipped agents (models/<recipe>/seed<s>/) anew; the older recipes come as their shipped agents.
Honest selection: every choice of a recipe (its levers, its length, how its agent acts) was
read off the validation maps of its `train.eval_seed`; the test maps (eval.seed 0 of the
setting, Table 1's on the paper's) are read here once per row.

Writes table.json and table.md, and per setting (named `_<setting>` when the table has
several): learning_curves.png (validation return against training wall-clock), rollout.gif
(the selected agent beside the best planner on one held-out map), levers.md (the recipes'
curves seed by seed, the levers kept in results/<table>/levers/, how the agent acts) and, where
the spec asks (`end_game: true`), end_game.png.
"""

from __future__ import annotations

import json
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from rl_mapping.config import EnvConfig
from rl_mapping.env.render import episode_frames, save_gif, side_by_side
from rl_mapping.eval_config import PolicyConfig
from rl_mapping.experiments.study import (
    MAPS,
    RESULTS,
    TEST_SEED,
    Study,
    planner_row,
    recipe_rows,
    shipped_runs,
    validation_result,
)
from rl_mapping.experiments.tables import rows_markdown
from rl_mapping.figures import plot_end_game, plot_validation_curves
from rl_mapping.learners.acting import acting_options, acting_policy
from rl_mapping.learners.loading import load_agent
from rl_mapping.pages import publish, remade_note, table_meta
from rl_mapping.policies.registry import make_policy
from rl_mapping.run.cache import app_run, baseline_run
from rl_mapping.run.lineage import inherited_seconds, whole_curve
from rl_mapping.run.planners import best_planner, planners_for, world
from rl_mapping.run.recipes import learned_tables, recipe, table
from rl_mapping.run.shipping import keep_run_records, ship

TABLES = learned_tables()  # the specs this runner reads: conf/table/{rl,settings}.yaml, …
KEPT = ("eval.json", "eval_test*.json", "eval_validation*.json", "train_returns.json")
AVERAGING = "averaging.json"  # research/averaging_trial.py's record, in a setting's levers/


def folder_of(name: str, setting: str) -> Path:
    """results/<name>/<folder>: where a setting keeps its recipes' records and its levers/
    (`folder` of its entry, its name by default)."""
    return (RESULTS / name / table(name)["settings"][setting].get("folder", setting)).resolve()


def studies(name: str) -> dict[str, tuple[Study, ...]]:
    """Table `name`'s settings, each its recipes as studies (the first heads it), each keeping
    its runs' records in <folder_of>/<records>/runs/ (`records`: the recipe's name unless its
    entry says) and trying the table's sampling temperatures (or its entry's own)."""
    spec = table(name)
    return {
        setting: tuple(
            Study(
                recipe=recipe_name,
                label=" ".join(the["label"].split()),
                committed=(folder_of(name, setting) / the.get("records", recipe_name)).resolve(),
                planners=planners_for(setting),
                marks=dict(entry.get("marks", {})),
                temperatures=tuple(the.get("temperatures", spec.get("temperatures", ()))),
                setting=setting,
            )
            for recipe_name, the in entry["recipes"].items()
        )
        for setting, entry in spec["settings"].items()
    }


def with_marks(study: Study, planners: list[dict]) -> Study:
    """The study timed to the marks its spec gives, else to its own setting's myopic and best
    non-oracle planner (their validation means)."""
    if study.marks:
        return study
    ran = [p for p in planners if "validation_mean" in p]
    best = best_planner(planners)
    marks = {p["approach"]: p["validation_mean"] for p in ran if p["approach"] == "myopic"}
    marks[best["approach"]] = best["validation_mean"]
    return replace(study, marks=marks)


def recipe_runs(study: Study, train: int, seeds: int, device: str, root: Path, overrides=()):
    """The seeds of `study`'s recipe: trained (cached runs reused, an interrupted one resumed,
    a `train.py` run of the same config adopted) when `train`, else the shipped agents'
    records."""
    if not train:
        return shipped_runs(study, seeds)
    return [
        app_run(
            recipe(study.recipe, f"seed={s}", f"device={device}", *overrides),
            root,
            f"{study.recipe}-seed{s}",
        )
        for s in range(seeds)
    ]


def setting_table(
    name: str, setting: str, args, device: str, overrides: tuple[str, ...], maps: int
) -> tuple[list[dict], dict]:
    """One setting's rows (its headline recipe's first, then its older recipes', then the
    planners') and its meta; writes its records, curves, GIF, levers.md and end game."""
    spec, (head, *older) = table(name), studies(name)[setting]
    out, root = Path(args.out), Path(args.root)
    app = recipe(head.recipe, f"device={device}", *overrides)
    runs = recipe_runs(head, args.train, args.seeds, device, root / name, overrides)
    validation_maps = min(maps, spec.get("planner_validation_maps", maps))
    seed = app.train.eval_seed
    planners = [
        planner_row(head, key, policy, app.env, device, root, seed, maps, validation_maps)
        for key, policy in head.planners.items()
    ]
    head = with_marks(head, planners)
    rows, runs_of = recipe_rows(head, runs, app, device, maps), {head.recipe: runs}
    for study in older:  # always their shipped agents (TRAIN=1 trains the headline)
        study = replace(study, marks=head.marks)
        runs_of[study.recipe] = recipe_runs(study, 0, args.seeds, device, root / name)
        older_app = recipe(study.recipe, f"device={device}")
        rows += recipe_rows(study, runs_of[study.recipe], older_app, device, maps)
    rows += planners
    if args.train:  # beside the table, where head.committed is for results/<name>
        keep_run_records(runs, out / head.committed.relative_to(RESULTS / name) / "runs", KEPT)
    if getattr(args, "ship", 0):
        ship(runs, head.recipe)
    draw_setting(name, setting, head, runs_of, rows[0], planners, app.env, device, out)
    meta = {
        "recipe": f"python train.py +experiment={head.recipe}",
        "validation_seed": seed,
        "description": " ".join(spec["settings"][setting]["description"].split()),
        "marks": head.marks,
        "train_seconds": rows[0]["train_seconds"],
        "time_to_line": time_to_line(head, rows[0]),
    }
    if spec.get("end_game"):
        meta["end_game"] = end_game(head, runs, rows[0], planners, app, device, out, root, name)
    return rows, meta


def draw_setting(
    name: str,
    setting: str,
    head: Study,
    runs_of: dict[str, list[dict]],
    selected: dict,
    planners: list[dict],
    env: EnvConfig,
    device: str,
    out: Path,
) -> None:
    """A setting's figures and levers page in `out` (named `_<setting>` when the table has
    several): its headline's validation curves, the rollout GIF of the `selected` row and
    levers.md (`runs_of`: each recipe's runs, the headline's first)."""
    spec, runs = table(name), runs_of[head.recipe]
    suffix = f"_{setting}" if len(spec["settings"]) > 1 else ""
    title = f"{head.recipe} ({setting}): return on validation maps during training"
    curves = [whole_curve(run, with_start=True) for run in runs]  # a carried-on run: whole
    plot_validation_curves(curves, planners, out / f"learning_curves{suffix}.png", title)
    rollout(head, runs, selected, planners, env, device, out / f"rollout{suffix}.gif")
    levers = folder_of(name, setting) / "levers"
    levers_of: str = spec.get("levers_of") or head.recipe  # the recipe the levers change
    base = runs_of.get(levers_of, runs)
    tried = [*curve_lines(runs_of), *lever_lines(base, levers, spec.get("levers", {}))]
    tried += acting_line(selected)
    text = "Levers tried (validation maps, 100 a point):\n\n" + "\n".join(tried)
    (out / f"levers{suffix}.md").write_text(text + "\n")


def rollout(study: Study, runs, selected: dict, planners, env: EnvConfig, device: str, path):
    """The best seed's agent, acting as the selected row acts, beside the best planner on the
    same held-out map in the same world, as a GIF."""
    best = max(zip(runs, selected["seed_means"], strict=True), key=lambda pair: pair[1])[0]
    net, _, _ = load_agent(best["run_dir"], env, device)
    policy = acting_policy(net, selected["temperature"])
    hand = best_planner(planners)
    theirs = make_policy(hand["policy_config"]["name"], PolicyConfig(**hand["policy_config"]))
    frames = side_by_side(
        episode_frames(policy, device, env_cfg=env)[::2],
        episode_frames(theirs, device, env_cfg=world(env))[::2],
        (f"{study.recipe} (learned)", f"{hand['approach']} (best planner)"),
    )
    save_gif(frames, path)


def main(name: str, args, device: str, overrides: tuple[str, ...] = (), maps: int = MAPS):
    """Table `name`'s rows, every setting's (`overrides` on top of each headline recipe: the
    tests' small budgets), written to `args.out`."""
    start = time.perf_counter()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    spec, rows, settings = table(name), [], {}
    rows_markdown([], spec.get("columns"))  # a bad `columns:` refused before any work
    for setting in spec["settings"]:
        setting_rows, settings[setting] = setting_table(
            name, setting, args, device, overrides, maps
        )
        rows += setting_rows
    if spec.get("ceiling"):
        from rl_mapping.policies.bound import upper_bound

        settings_meta = {"settings": settings, "bound": upper_bound(EnvConfig())}
    else:
        settings_meta = {"settings": settings}
    meta = table_meta(
        device,
        start,
        profile=name,
        trained=bool(args.train),
        maps=maps,
        test_seed=TEST_SEED,
        validation_seed=next(iter(settings.values()))["validation_seed"],
        seeds=args.seeds,
        planner_validation_maps=min(maps, spec.get("planner_validation_maps", maps)),
        train_seconds=sum(s["train_seconds"] for s in settings.values()),
        **settings_meta,
    )
    table_json = {"meta": meta, "rows": rows}
    publish(out, table_json, table_markdown(table_json))


def table_markdown(record: dict) -> str:
    """The table's page: how it was made, then each setting's rows, its best planner and the
    learned agent's gap to it, its time to score and how to reproduce a seed."""
    meta = record["meta"]
    lines = [
        f"Test maps: {meta['maps']} per setting (eval.seed {meta['test_seed']} of that "
        "setting: Table 1's on the paper's); every choice made on the validation maps "
        f"(eval.seed {meta['validation_seed']}: {meta['maps']} maps for the learned rows, "
        f"{meta['planner_validation_maps']} for the planners'). Learned rows: {meta['seeds']} "
        "training seeds pooled, sampling from π unless greedy or at a temperature T "
        f"(softmax(logits / T)). Device {meta['device']}, git {meta['git'][:12]}, "
        f"{meta['date']}; agents "
        f"{'trained here' if meta['trained'] else 'shipped, evaluated anew'}.",
    ]
    lines[0] += remade_note(meta)  # rows re-made since, the others kept as they were
    for name, setting in meta["settings"].items():
        rows = [r for r in record["rows"] if r["setting"] == name]
        learned, hand = rows[0], best_planner(rows)
        ceiling = f" Ceiling {meta['bound']:.2f} nats." if "bound" in meta else ""
        lines += [
            "",
            f"### {name}: {setting['description']}",
            "",
            *rows_markdown(rows, table(meta["profile"]).get("columns")),
            "",
            f"Best hand-made policy without the true map: {hand['label']} {hand['mean']:.2f}; "
            f"the learned agent is {learned['mean'] - hand['mean']:+.2f} from it "
            f"({learned['mean'] / hand['mean']:.3f}×) on the test maps.{ceiling} "
            + setting["time_to_line"],
            "",
            f"Recipe: `{setting['recipe']}`. Reproduce a seed from its shipped weights: "
            f"`{learned['evaluate']}` (add eval.seed=… for maps of your own).",
        ]
    return "\n".join(lines) + "\n"


def end_game(
    the: Study,
    runs: list[dict],
    selected: dict,
    planners: list[dict],
    app,
    device,
    out,
    root,
    name: str = "rl",
) -> dict:
    """Entropy removed by step t on the validation maps: the selected agent (its seeds'
    mean, acting as the row acts) against the best planner on the same maps, as
    end_game.png, the curves in the setting's meta and TensorBoard scalars (end_game/…, step
    t) in `root`/<name>/end_game (the table's name).
    → {"removed": {"agent": [T + 1], "<planner>": [T + 1]}, ...}."""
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
    policy = the.planners[hand["approach"]]
    env = world(app.env)
    planner = baseline_run(policy.name, device, root, maps, env=env, policy=policy, seed=seed)
    theirs = np.asarray(planner["entropy_curve"])
    removed = {
        "agent": (agent[0] - agent).tolist(),
        hand["approach"]: (theirs[0] - theirs).tolist(),
    }
    plot_end_game(removed, out / "end_game.png", hand["label"], maps, seed)
    tags = {"recipe": the.recipe, "planner": hand["approach"]}
    logger = Logger(root / name / "end_game", tags)
    for t, (a, b) in enumerate(zip(*removed.values(), strict=True)):
        logger.scalar("end_game/agent_minus_planner", a - b, t)
        logger.scalar("end_game/agent_removed", a, t)
        logger.scalar(f"end_game/{hand['approach']}_removed", b, t)
    logger.close()
    return {"removed": removed, "maps": maps, "eval_seed": seed, "planner": hand["approach"]}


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


def lever_lines(runs: list[dict], levers: Path, overrides_of: dict) -> list[str]:
    """For each lever kept in `levers`/<name>/seed<s>/train_returns.json: its validation
    curve beside the recipe's same seed at the same episodes (a lever stopped early shows
    the points it reached; `overrides_of`: each lever's overrides); then the saves-averaging
    records (research/averaging_trial.py)."""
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
        overrides = " ".join(overrides_of.get(folder.parent.name, ("?",)))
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


def averaging_line(path: Path, lever: str | None = None) -> list[str]:
    """The saves-averaging options' validation means (of the recipe's runs, or of `lever`'s)."""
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


def acting_line(row: dict) -> list[str]:
    """The selected row's acting options on the validation maps (`recipe_rows`), for
    levers.md: each option's seed means and their mean."""
    options = row.get("acting_validation")
    if not options:
        return []
    means = "; ".join(
        f"{mode} {' / '.join(f'{m:.2f}' for m in seeds)} (mean {np.mean(seeds):.2f})"
        for mode, seeds in options.items()
    )
    return [
        f"- how the agent acts (`policy.greedy`, `policy.temperature`), {row['maps']} "
        f"validation maps, seeds: {means}; chosen: {acting_options(row['temperature'])['mode']}"
    ]


def time_to_line(study: Study, row: dict) -> str:
    return (
        "Time to score (training wall-clock until the validation curve first reaches it, per "
        "seed): "
        + "; ".join(
            f"{name} ({study.marks[name]:.1f}): "
            + ", ".join("never" if t is None else f"{t / 60:.1f} min" for t in times)
            for name, times in row["time_to"].items()
        )
        + "."
    )


def headlines(name: str, settings: list[str] | tuple[str, ...] = ()) -> list[str]:
    """The headline recipe of each of table `name`'s `settings` (all by default): what TRAIN=1
    trains, and what `make train-rl` / `make train-settings` train (its CLI below)."""
    of = studies(name)
    unknown = sorted(set(settings) - set(of))
    if unknown:
        raise SystemExit(f"settings {unknown} are not in {name}: one of {sorted(of)}")
    return [of[s][0].recipe for s in settings or of]


def cli(argv: list[str] | None = None) -> None:
    """`python -m rl_mapping.experiments.learned --headlines TABLE [SETTING…]`: what `make
    train-rl` / `make train-settings` train, one name a headline."""
    import argparse

    parser = argparse.ArgumentParser(description="each setting's headline recipe of a table")
    parser.add_argument("--headlines", choices=TABLES, required=True)
    parser.add_argument("settings", nargs="*", help="some of the table's settings (default all)")
    args = parser.parse_args(argv)
    print(" ".join(headlines(args.headlines, args.settings)))


if __name__ == "__main__":
    cli()
