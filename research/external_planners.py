"""A planner that is not the project's, beside the learned maze row: Trémaux's depth-first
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

`python -m research.external_planners --maps 200` compares, on the maze setting's validation
maps (eval.seed 1) and on a map set no choice used (eval.seed 20261221, 300 maps), Trémaux
(each order), the project's frontier at its tuned options and the selected learned maze row
(its shipped agents, acting as the row acts): results/settings/maze/external_planners.json.
"""

from __future__ import annotations

import argparse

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


def compare(maps: int, fresh_maps: int, fresh_seed: int, device: str = "cpu") -> dict:
    """Trémaux (each order) and the maze table's frontier and selected learned row on the
    validation maps, then the order chosen there beside them on the fresh maps."""
    from rl_mapping.eval_config import PolicyConfig
    from rl_mapping.experiments.study import acting, acting_policy, world
    from rl_mapping.learners.loading import load_agent
    from rl_mapping.policies.evaluation import evaluate, pooled
    from rl_mapping.policies.registry import make_policy
    from rl_mapping.run.recipes import recipe
    from rl_mapping.runinfo import REPO, provenance, read_json

    rows = read_json(REPO / "results" / "settings" / "table.json")["rows"]
    learned = next(r for r in rows if r["setting"] == "maze" and r.get("selected"))
    frontier = next(r for r in rows if r["setting"] == "maze" and r["approach"] == "frontier")
    name = learned["approach"].removesuffix(acting(learned["temperature"])["suffix"])
    env = recipe(name).env
    validation_seed = recipe(name).train.eval_seed

    def run(policy, on_env, n: int, seed: int, desc: str) -> dict:
        result = evaluate(policy, on_env, n, seed, device=device, progress=True, desc=desc)
        return {k: v for k, v in result.items() if k not in ("entropy_curve",)}

    def agents(n: int, seed: int) -> dict:
        results = []
        for s in range(learned["seeds"]):
            net, _, _ = load_agent(str(REPO / "models" / name / f"seed{s}"), env, device)
            policy = acting_policy(net, learned["temperature"])
            results.append(run(policy, env, n, seed, f"{name} seed {s}"))
        return {k: v for k, v in pooled(results).items() if k != "returns"}

    config = PolicyConfig(**frontier["policy_config"])
    planners = {"frontier": lambda: make_policy(config.name, config)}
    grid = {f"tremaux order={o} wall_at={w:g}": (o, w) for o in ("fixed", "unread") for w in GRID}
    scores = {
        k: run(Tremaux(*v), world(env), maps, validation_seed, k)["mean"] for k, v in grid.items()
    }
    chosen = max(scores, key=lambda k: scores[k])
    out: dict = {
        "validation": {"eval_seed": validation_seed, "maps": maps, "grid": scores, "chosen": chosen}
    }
    fresh = {k: run(m(), world(env), fresh_maps, fresh_seed, k) for k, m in planners.items()}
    fresh[chosen] = run(Tremaux(*grid[chosen]), world(env), fresh_maps, fresh_seed, chosen)
    fresh[learned["approach"]] = agents(fresh_maps, fresh_seed)
    out["fresh"] = {
        "eval_seed": fresh_seed,
        "maps": fresh_maps,
        "rows": {
            k: {"mean": v["mean"], "ci95": v["ci95"], "coverage": v.get("coverage")}
            for k, v in fresh.items()
        },
    }
    return {**out, **provenance(device)}


if __name__ == "__main__":
    from rl_mapping.runinfo import REPO, write_json

    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--maps", type=int, default=200, help="validation maps a Trémaux order")
    parser.add_argument("--fresh-maps", type=int, default=300)
    parser.add_argument("--fresh-seed", type=int, default=20261221)
    cli = parser.parse_args()
    record = compare(cli.maps, cli.fresh_maps, cli.fresh_seed)
    write_json(REPO / "results" / "settings" / "maze" / "external_planners.json", record)
    print(record)
