"""`make reproduce-table PROFILE=settings`: agents trained where hand-design is hard.

Each setting of conf/table/settings.yaml is a recipe in conf/experiment/ trained by reward
alone (the round-two recipe, `ppo_reward_v2`, moved into the setting): Prim's mazes with the
local sensor (`ppo_maze_v2`), the occluded, turning range sensor on the paper's prior
(`ppo_range_v2`), and two drones sharing one belief and one policy (`ppo_drones2`). Every
choice was read off the setting's validation maps (`train.eval_seed`); the test maps (eval.seed
0 of that setting) are read once per final row. Every hand-made policy is run in each setting
at the options its validation grid chose there (conf/table/tuning.yaml); one built for the
local sensor or for one drone says so in its row.

TRAIN=1 trains `--seeds` seeds per setting (cached, resumed when interrupted; `make
train-settings` trains them two processes at a time), TRAIN=0 evaluates the shipped agents
(models/<recipe>/seed<s>/) anew. Writes results/settings/table.json and .md, and per setting
learning_curves_<setting>.png and rollout_<setting>.gif.
"""

from __future__ import annotations

import json
import time
from dataclasses import replace
from pathlib import Path

from rl_mapping.env.render import episode_frames, save_gif, side_by_side
from rl_mapping.eval_config import PolicyConfig
from rl_mapping.experiments.study import (
    MAPS,
    RESULTS,
    TEST_SEED,
    Study,
    acting_policy,
    best_planner,
    planner_row,
    plot_curves,
    recipe_rows,
    rows_markdown,
    shipped_runs,
    time_to_line,
    world,
)
from rl_mapping.learners.loading import load_agent
from rl_mapping.policies.registry import make_policy
from rl_mapping.run.cache import app_run
from rl_mapping.run.planners import planners_for
from rl_mapping.run.recipes import recipe, table
from rl_mapping.run.shipping import keep_run_records, ship
from rl_mapping.runinfo import provenance, write_json

COMMITTED = RESULTS / "settings"
SPEC = table("settings")  # conf/table/settings.yaml: each setting's recipe, label, words
PLANNER_VALIDATION_MAPS = SPEC["planner_validation_maps"]


def studies_of(name: str, entry: dict) -> tuple[Study, ...]:
    """A setting's recipes as studies (the table runs the first: TRAIN=1 trains it, TRAIN=0
    evaluates its shipped agents, models/<recipe>/seed<s>/), each keeping its runs' records in
    results/settings/<setting>/<records>/runs/."""
    return tuple(
        Study(
            recipe=recipe_name,
            label=the["label"],
            committed=COMMITTED / name / the.get("records", recipe_name),
            planners=planners_for(name),
            setting=name,
            temperatures=tuple(SPEC.get("temperatures", ())),
        )
        for recipe_name, the in entry["recipes"].items()
    )


STUDIES = {name: studies_of(name, entry) for name, entry in SPEC["settings"].items()}
SETTINGS = {name: studies[0] for name, studies in STUDIES.items()}  # each setting's headline
DESCRIPTIONS = {name: " ".join(e["description"].split()) for name, e in SPEC["settings"].items()}


def with_marks(study: Study, planners: list[dict]) -> Study:
    """The study timed to its own setting's myopic and best non-oracle planner (validation)."""
    ran = [p for p in planners if "validation_mean" in p]
    best = best_planner(planners)
    marks = {p["approach"]: p["validation_mean"] for p in ran if p["approach"] == "myopic"}
    marks[best["approach"]] = best["validation_mean"]
    return replace(study, marks=marks)


def setting_table(
    name: str, args, device: str, overrides: tuple[str, ...], maps: int
) -> tuple[list[dict], dict]:
    """One setting's rows (learned first) and its meta; writes its curves and GIF."""
    the = SETTINGS[name]
    out, root = Path(args.out), Path(args.root)
    app = recipe(the.recipe, f"device={device}", *overrides)
    if args.train:
        runs = [
            app_run(
                recipe(the.recipe, f"seed={s}", f"device={device}", *overrides),
                root / "settings",
                f"{the.recipe}-seed{s}",
            )
            for s in range(args.seeds)
        ]
    else:
        runs = shipped_runs(the, args.seeds)
    planners = [
        planner_row(
            the,
            key,
            policy,
            app.env,
            device,
            root,
            app.train.eval_seed,
            maps,
            min(maps, PLANNER_VALIDATION_MAPS),
        )
        for key, policy in the.planners.items()
    ]
    the = with_marks(the, planners)
    rows = recipe_rows(the, runs, app, device, maps) + planners
    if args.train:
        kept = ("eval.json", "eval_test*.json", "eval_validation*.json", "train_returns.json")
        keep_run_records(
            runs, out / name / the.committed.relative_to(COMMITTED / name) / "runs", kept
        )
    if getattr(args, "ship", 0):
        ship(runs, the.recipe)
    title = f"PPO from reward alone, {name}: return on validation maps during training"
    plot_curves(runs, planners, out / f"learning_curves_{name}.png", title)
    best = max(zip(runs, rows[0]["seed_means"], strict=True), key=lambda pair: pair[1])[0]
    net, _, _ = load_agent(best["run_dir"], app.env, device)
    policy = acting_policy(net, rows[0]["temperature"])  # as the selected row acts
    hand = best_planner(planners)  # on the same held-out map, in the same world
    theirs = make_policy(hand["policy_config"]["name"], PolicyConfig(**hand["policy_config"]))
    frames = side_by_side(
        episode_frames(policy, device, env_cfg=app.env)[::2],
        episode_frames(theirs, device, env_cfg=world(app.env))[::2],
        (f"{the.recipe} (learned)", f"{hand['approach']} (best planner)"),
    )
    save_gif(frames, out / f"rollout_{name}.gif")
    meta = {
        "recipe": f"python train.py +experiment={the.recipe}",
        "validation_seed": app.train.eval_seed,
        "description": DESCRIPTIONS[name],
        "marks": the.marks,
        "train_seconds": rows[0]["train_seconds"],
        "time_to_line": time_to_line(the, rows[0]),
    }
    return rows, meta


def table_markdown(table: dict) -> str:
    meta = table["meta"]
    lines = [
        f"Test maps: {meta['maps']} per setting (eval.seed {meta['test_seed']} of that "
        f"setting); every choice made on the validation maps (eval.seed "
        f"{meta['validation_seed']}: {meta['maps']} maps for the learned rows, "
        f"{meta['planner_validation_maps']} for the planners'). Learned rows: {meta['seeds']} "
        f"training seeds pooled, sampling from π unless greedy. Device {meta['device']}, git "
        f"{meta['git'][:12]}, {meta['date']}; agents "
        f"{'trained here' if meta['trained'] else 'shipped, evaluated anew'}.",
    ]
    for name, setting in meta["settings"].items():
        rows = [r for r in table["rows"] if r["setting"] == name]
        learned, hand = rows[0], best_planner(rows)
        lines += [
            "",
            f"### {name}: {setting['description']}",
            "",
            *rows_markdown(rows),
            "",
            f"Best hand-made policy without the true map: {hand['label']} {hand['mean']:.2f}; "
            f"the learned agent is {learned['mean'] - hand['mean']:+.2f} from it "
            f"({learned['mean'] / hand['mean']:.3f}×) on the test maps. " + setting["time_to_line"],
            "",
            f"Recipe: `{setting['recipe']}`. Reproduce a seed: `{learned['evaluate']}`.",
        ]
    return "\n".join(lines) + "\n"


def main(args, device: str, overrides: tuple[str, ...] = (), maps: int = MAPS) -> None:
    """Every setting's rows (`overrides` on top of each recipe: the tests' small budgets)."""
    start = time.perf_counter()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    rows, settings = [], {}
    for name in SETTINGS:
        setting_rows, settings[name] = setting_table(name, args, device, overrides, maps)
        rows += setting_rows
    meta = {
        "profile": "settings",
        "trained": bool(args.train),
        "maps": maps,
        "test_seed": TEST_SEED,
        "validation_seed": next(iter(settings.values()))["validation_seed"],
        "seeds": args.seeds,
        "planner_validation_maps": min(maps, PLANNER_VALIDATION_MAPS),
        **provenance(device),
        "settings": settings,
        "train_seconds": sum(s["train_seconds"] for s in settings.values()),
        "wall_seconds": time.perf_counter() - start,
    }
    table = {"meta": meta, "rows": rows}
    write_json(out / "table.json", table)
    (out / "table.md").write_text(table_markdown(table))
    print(table_markdown(table))


def train_seed(setting: str, seed: int, device: str = "cpu", root: str = "outputs/reproduce"):
    """Seed `seed` of a setting's recipe in the profile's cache: the exact run TRAIN=1 makes."""
    the = SETTINGS[setting]
    app = recipe(the.recipe, f"seed={seed}", f"device={device}")
    return app_run(app, Path(root) / "settings", f"{the.recipe}-seed{seed}")


if __name__ == "__main__":
    import argparse

    import torch

    from rl_mapping.run.runs import exit_codes

    parser = argparse.ArgumentParser(description="train one seed of a setting's recipe")
    parser.add_argument("--setting", choices=sorted(SETTINGS), required=True)
    parser.add_argument("--train-seed", type=int, required=True)
    parser.add_argument("--root", default="outputs/reproduce")
    args = parser.parse_args()
    torch.set_num_threads(1)  # one process a core: `make train-settings`
    with exit_codes():
        print(json.dumps(train_seed(args.setting, args.train_seed, root=args.root)["mean"]))
