"""A planner that is not the project's, beside the learned rows: Trémaux's depth-first
maze exploration (Trémaux, in Lucas 1882; Even, *Graph Algorithms*, 2011, §3.1), written from
its textbook statement as a user's policy file (`evaluate.py policy=python
policy.target=research/external_planners.py:Tremaux`), none of the project's planner machinery
(no prior, no gain, no distance cost).

The rule: stand on a cell; step to a neighbour never stood on that the belief holds free
(log-odds ≤ 0) and no move has failed into; when there is none, walk back the way you came
(the path is a stack); when the stack is empty, go to the nearest cell no reading has settled
(the maze is explored). A failed move marks its target a wall. Readings are noisy (one reads
±1.4 nats of log-odds), so "believed free" is log-odds below `wall_at` (0: the textbook's
p ≤ ½; higher: a wall only once the readings agree); `order`: which free neighbour first, the
textbook's fixed order ("fixed": down, up, right, left) or the one with the most unsettled
cells around it ("unread"). Both are chosen on the validation maps (a logged grid).

`python -m research.external_planners --maps 200` chooses its options per setting (mazes, the
range sensor, two drones, the paper's) on 200 validation maps (eval.seed 1, a logged grid)
and runs the choice on the maps of each setting's fresh-maps record (maps no choice used,
rl_mapping.run.claims --fresh-maps), beside that record's selected learned row and best
planners: results/external_planners.json and .md.
"""

from __future__ import annotations

import argparse

import numpy as np
import torch

from rl_mapping.policies.baselines import at_targets, bfs, first_best

SETTLED = 1.0  # |log-odds| at or above: a reading has settled the cell
GRID = (0.0, 1.5, 3.0, 4.5)  # wall_at tried on the validation maps (one reading: ±1.4)


class Tremaux:
    """Depth-first exploration, one stack of cells a drone `[B·D]` (Python lists: a trial)."""

    def __init__(self, order: str = "fixed", wall_at: float = 0.0):
        if order not in ("fixed", "unread"):
            raise ValueError(f"order={order!r} is not allowed: 'fixed' or 'unread'")
        self.order, self.wall_at = order, wall_at

    def reset(self, env) -> None:
        poses = [tuple(p) for p in env.pose.tolist()]
        self.paths = [[p] for p in poses]  # the way back, current cell last
        self.visited = [{p} for p in poses]
        self.walls: list[set] = [set() for _ in poses]
        self.aimed: list[tuple | None] = [None for _ in poses]  # the cell the last move aimed at

    def __call__(self, env) -> torch.Tensor:
        logodds = env.belief_logodds  # [B, N, N]
        unread = (logodds.abs() < SETTLED).float()
        around = torch.nn.functional.avg_pool2d(unread[:, None], 3, 1, 1, False, False)[:, 0] * 9
        fallback = self.nearest(env, logodds, self.wall_at)
        free, count = (logodds < self.wall_at + 1e-9).tolist(), around.tolist()
        moves = env.moves[:4].tolist()
        actions = []
        for i, pose in enumerate(tuple(p) for p in env.pose.tolist()):
            b, n, path = i // env.num_agents, env.size, self.paths[i]
            if self.aimed[i] is not None and pose != self.aimed[i]:  # the move failed: a wall
                self.walls[i].add(self.aimed[i])
            if pose not in self.visited[i]:  # a step forward
                self.visited[i].add(pose)
                path.append(pose)
            elif len(path) > 1 and pose == path[-2]:  # a step back
                path.pop()
            if path[-1] != pose:  # moved by the fallback: the depth-first walk starts here
                self.paths[i] = path = [pose]
            options, open_moves = [], []
            for a, (dr, dc) in enumerate(moves):
                cell = (pose[0] + dr, pose[1] + dc)
                if not (0 <= cell[0] < n and 0 <= cell[1] < n) or cell in self.walls[i]:
                    continue
                open_moves.append(a)
                if cell not in self.visited[i] and free[b][cell[0]][cell[1]]:
                    first = -count[b][cell[0]][cell[1]] if self.order == "unread" else 0
                    options.append((first, a))
            if options:
                action = min(options)[1]
            elif len(path) > 1:  # back the way it came
                back = path[-2]
                action = moves.index([back[0] - pose[0], back[1] - pose[1]])
            elif fallback[i] >= 0:
                action = int(fallback[i])
            else:  # nothing unsettled within reach: any move not known to fail
                action = open_moves[0] if open_moves else 0
            self.aimed[i] = (pose[0] + moves[action][0], pose[1] + moves[action][1])
            actions.append(action)
        return torch.tensor(actions, device=env.device)

    @staticmethod
    def nearest(env, logodds: torch.Tensor, wall_at: float) -> torch.Tensor:
        """The first move of a shortest believed-free path to an unsettled cell `[B·D]`
        (−1: none within reach)."""
        dist = bfs(logodds.abs() < SETTLED, logodds < wall_at + 1e-9)
        to_go = at_targets(env, dist, torch.inf, 4)
        move = first_best(-to_go.clamp(max=1e9)).long()
        return torch.where(torch.isfinite(to_go).any(1), move, -1)


# Each setting → (the table whose selected learned row it compares with, the fresh-maps record
# of that table: its learned row and best planners on maps no choice used, made by
# `python -m rl_mapping.run.claims --fresh-maps SEED --table NAME`).
SETTINGS = {
    "maze": ("settings", "fresh_maps_20261221.json"),
    "range": ("settings", "fresh_maps_20261221.json"),
    "drones2": ("settings", "fresh_maps_20261221.json"),
    "paper": ("rl", "fresh_maps_20261222.json"),
}


def compare(setting: str, maps: int, device: str = "cpu") -> dict:
    """Trémaux's grid (order × wall_at) on `maps` validation maps of `setting`, then the
    point chosen there on the maps of the setting's fresh-maps record, beside that record's
    rows (the selected learned row, the best planners), each on the same maps."""
    from rl_mapping.learners.acting import acting_options
    from rl_mapping.policies.evaluation import evaluate, summarize
    from rl_mapping.run.planners import world
    from rl_mapping.run.recipes import recipe
    from rl_mapping.runinfo import REPO, read_json

    table, record = SETTINGS[setting]
    fresh = read_json(REPO / "results" / table / record)
    rows = fresh["settings"][setting]["rows"]
    learned = rows[0]  # the record's first row: the setting's selected learned row
    selected = next(
        r
        for r in read_json(REPO / "results" / table / "table.json")["rows"]
        if r.get("setting", "paper") == setting and r.get("selected")
    )
    if selected["approach"] != learned["approach"]:
        raise SystemExit(f"{record} is of {learned['approach']}, not {selected['approach']}")
    app = recipe(
        learned["approach"].removesuffix(acting_options(selected["temperature"])["suffix"])
    )
    env = world(app.env)

    def run(policy: Tremaux, n: int, seed: int, desc: str) -> dict:
        return evaluate(policy, env, n, seed, device=device, progress=True, desc=desc)

    grid = {f"order={o} wall_at={w:g}": (o, w) for o in ("fixed", "unread") for w in GRID}
    scores = {
        k: run(Tremaux(*v), maps, app.train.eval_seed, f"{setting}: tremaux {k}")["mean"]
        for k, v in grid.items()
    }
    chosen = max(scores, key=lambda k: scores[k])
    mine = run(Tremaux(*grid[chosen]), fresh["maps"], fresh["eval_seed"], f"{setting}: {chosen}")
    tremaux = {"approach": f"tremaux ({chosen})", "signal": "hand-made, outside the project"}
    tremaux |= summarize(np.asarray(mine["returns"])) | {"coverage": mine["coverage"]}
    return {
        "validation": {"eval_seed": app.train.eval_seed, "maps": maps, "grid": scores},
        "chosen": chosen,
        "fresh": {
            "eval_seed": fresh["eval_seed"],
            "maps": fresh["maps"],
            "record": f"results/{table}/{record}",
            "rows": sorted([tremaux, *rows], key=lambda r: -r["mean"]),
        },
    }


def page(record: dict) -> str:
    """results/external_planners.md: each setting's fresh-maps rows, Trémaux's among them."""
    from rl_mapping.pages import Column, markdown_table

    columns = (
        Column("approach", lambda r, ctx: r["approach"], "---"),
        Column("signal", lambda r, ctx: r["signal"], "---"),
        Column("mean", lambda r, ctx: f"{r['mean']:.2f}"),
        Column("95% CI", lambda r, ctx: f"{r['ci95'][0]:.1f}–{r['ci95'][1]:.1f}"),
    )
    lines = [
        "Trémaux's depth-first exploration (research/external_planners.py, a planner from outside "
        "the project), its order and wall threshold chosen on each setting's validation maps, on "
        "the maps of the setting's fresh-maps record beside that record's rows "
        f"(`python -m research.external_planners`; {record['device']}, git "
        f"{record['git'][:12]}, {record['date']}).",
    ]
    for setting, entry in record["settings"].items():
        fresh = entry["fresh"]
        grid = ", ".join(f"{k} {v:.1f}" for k, v in entry["validation"]["grid"].items())
        lines += [
            "",
            f"**{setting}** ({fresh['maps']} maps of eval.seed {fresh['eval_seed']}, "
            f"{fresh['record']}; validation grid on {entry['validation']['maps']} maps: {grid}"
            + (
                f"; made at git {entry['made']['git'][:12]}, {entry['made']['date']}"
                if "made" in entry
                else ""
            )
            + ")",
            "",
            *markdown_table(columns, fresh["rows"]),
        ]
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    from rl_mapping.runinfo import REPO, provenance, read_json, write_json

    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--maps", type=int, default=200, help="validation maps a grid point")
    parser.add_argument("--settings", nargs="*", default=list(SETTINGS), choices=list(SETTINGS))
    cli = parser.parse_args()
    file = REPO / "results" / "external_planners.json"
    old = read_json(file) if file.is_file() else {"settings": {}}
    # the settings not re-run keep their record, dated as it was (its own date, else the file's)
    kept = {
        s: {"made": {k: old[k] for k in ("git", "date")}, **e} for s, e in old["settings"].items()
    }
    made = {k: v for k, v in provenance("cpu").items() if k in ("git", "date")}
    fresh = {s: {**compare(s, cli.maps), "made": made} for s in cli.settings}
    settings = {s: fresh.get(s) or kept[s] for s in SETTINGS if s in fresh or s in kept}
    record = {"settings": settings, **provenance("cpu")}
    write_json(file, record)
    (REPO / "results" / "external_planners.md").write_text(page(record))
    print(page(record))
