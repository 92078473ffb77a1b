"""The search row's timing (results/beyond/trials.md, "When the search gains and when it
loses"): where in the episode the search row gains on the carry-on sweep and loses it again,
and searches whose weight changes with the time step.

    python -m scripts.schedule_trial curves [--row dart_ensemble_search]
        the mean entropy the row's validation records (eval.seed 1, 1000 maps) have removed by
        step t, minus the carry-on sweep's on the same maps (evaluated anew)
    python -m scripts.schedule_trial revisits [--maps 200]
        per 50-step phase, the share of steps that land on a cell the drone has stood on
        before, that fail (a building), and the mean reward a step: the carry-on sweep beside
        ensemble 0 of the search row and of the timed search row, on the first validation maps
    python -m scripts.schedule_trial grid --maps 200 --ensemble 0 "0:1,300:4|200|0.15|1" …
        settings KNOTS|WORTH_FROM|WORTH|TRUNCATE of `Scheduled` on the first validation maps
        of models/dart_ensemble/seed<e>: β(t) piecewise linear through the knots t:β ("0:2"
        is the search row's constant β = 2), the pull's targets the cells above WORTH nats
        from step WORTH_FROM on (0.3 before), and TRUNCATE 1 to score only the moves left in
        the episode's last H − 1 steps (0: the row's planner to the end); an optional fifth
        field PULL, `nearest` (the row's) or `richest` (policy.pull=richest)
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np
import torch

from rl_mapping.config import EnvConfig
from rl_mapping.env.mapping_env import MappingEnv
from rl_mapping.env.seeding import eval_episode
from rl_mapping.eval_config import PULLS, PolicyConfig
from rl_mapping.experiments.beyond import COMMITTED, RECIPE, RECORDS, TIMED, VALIDATION_SEED
from rl_mapping.learners.acting import Searched
from rl_mapping.learners.loading import load_agent
from rl_mapping.policies.evaluation import evaluate
from rl_mapping.policies.horizon import WORTH_NATS
from rl_mapping.policies.registry import make_policy

STEPS = (25, 50, 100, 150, 175, 200, 225, 250, 275, 300)


class Scheduled(Searched):
    """The search row's agent (H = 4, distance cost 0.3) with β(t) piecewise linear through
    `knots` [(t, β), …]; from step `worth_from` on the pull aims at cells above `worth` nats;
    `truncate` and `pull` are the planner's (`Horizon`: the last H − 1 steps plan only the
    moves left; the pull towards the nearest or the richest unread ground)."""

    def __init__(
        self, net, knots, worth_from=300, worth=WORTH_NATS, truncate=False, pull="nearest"
    ):
        super().__init__(net, float(knots[0][1]), 4, 0.3, pull=pull, truncate=truncate)
        self.times = [float(t) for t, _ in knots]
        self.weights = [float(b) for _, b in knots]
        self.worth_from, self.worth = worth_from, worth

    def weight_at(self, env: MappingEnv) -> float:
        """β(t); it also sets the pull's threshold of this step (`Searched` asks for β before
        the planner's scores)."""
        late = env.t >= self.worth_from
        for planner in (self.planner, *self.planner.ends.values()):
            planner.worth_nats = self.worth if late else WORTH_NATS
        return float(np.interp(env.t, self.times, self.weights))


def parse(setting: str) -> tuple[list[tuple[float, float]], int, float, bool, str]:
    parts = setting.split("|")
    if len(parts) not in (4, 5) or (len(parts) == 5 and parts[4] not in PULLS):
        raise ValueError(
            f"setting {setting!r}: expected KNOTS|WORTH_FROM|WORTH|TRUNCATE[|PULL], PULL one of "
            f"{PULLS}"
        )
    knots = [tuple(float(v) for v in k.split(":")) for k in parts[0].split(",")]
    if any(len(k) != 2 for k in knots) or [t for t, _ in knots] != sorted(t for t, _ in knots):
        raise ValueError(f"knots {parts[0]!r}: expected t:β pairs in time order, e.g. 0:1,300:4")
    pull = parts[4] if len(parts) == 5 else "nearest"
    return knots, int(parts[1]), float(parts[2]), parts[3] == "1", pull  # type: ignore[return-value]


def gained(curve: list[float]) -> np.ndarray:
    """The entropy removed by step t `[T + 1]` from an evaluation's `entropy_curve`."""
    c = np.asarray(curve)
    return c[0] - c


def curves(row: str) -> None:
    sweep = evaluate(make_policy("sweep", PolicyConfig(name="sweep", carry_on=True)), EnvConfig(),
                     1000, VALIDATION_SEED)  # fmt: skip
    base = gained(sweep["entropy_curve"])
    files = sorted((COMMITTED / "runs" / RECORDS[row]).glob("seed*/eval_validation.json"))
    mine = np.mean([gained(json.loads(f.read_text())["entropy_curve"]) for f in files], 0)
    print(f"{row} ({len(files)} seeds) minus the carry-on sweep, entropy removed by step t:")
    for t in STEPS:
        print(f"  t = {t:3d}: {mine[t]:7.2f} − {base[t]:7.2f} = {mine[t] - base[t]:+.2f}")


def phases(policy, env_cfg: EnvConfig, maps: int) -> np.ndarray:
    """`[6, 3]`: per 50 steps, the share of steps onto a cell stood on before, of failed
    moves, and the mean reward a step, over the first `maps` validation maps."""
    env = MappingEnv(env_cfg, maps)
    env.reset(seed=VALIDATION_SEED, episodes=[eval_episode(i) for i in range(maps)])
    if hasattr(policy, "reset"):
        policy.reset(env)
    rows, N = torch.arange(maps), env_cfg.size
    stood = torch.zeros(maps, N, N, dtype=torch.bool)
    stood[rows, env.pose[:, 0], env.pose[:, 1]] = True  # the start
    totals = np.zeros((env_cfg.episode_length // 50, 3))
    for t in range(env_cfg.episode_length):
        before = env.pose.clone()
        reward, _ = env.step(policy(env))
        r, c = env.pose[:, 0], env.pose[:, 1]
        stayed = (env.pose == before).all(1)
        again = stood[rows, r, c] & ~stayed
        stood[rows, r, c] = True
        totals[t // 50] += [again.float().mean(), stayed.float().mean(), reward.mean()]
    return totals / 50


def revisits(maps: int) -> None:
    sweep = phases(make_policy("sweep", PolicyConfig(name="sweep", carry_on=True)), EnvConfig(),
                   maps)  # fmt: skip
    net, _, _ = load_agent("models/dart_ensemble/seed0", RECIPE.env, "cpu")
    search = phases(Searched(net, 2.0, 4, 0.3), RECIPE.env, maps)
    timed = phases(Searched.from_config(net, TIMED), RECIPE.env, maps)
    print("steps    sweep / search row / timed search: onto a cell stood on; failed moves; reward")
    for k, rows in enumerate(zip(sweep, search, timed, strict=True)):
        print(
            f"{50 * k:3d}–{50 * k + 50:3d}  "
            + ";  ".join(" / ".join(f"{r[i]:.3f}" for r in rows) for i in range(3))
        )


def grid(maps: int, ensemble: int, settings: list[str]) -> None:
    parsed = [parse(s) for s in settings]  # every setting checked before the first runs
    net, _, _ = load_agent(f"models/dart_ensemble/seed{ensemble}", RECIPE.env, "cpu")
    for setting, (knots, worth_from, worth, truncate, pull) in zip(settings, parsed, strict=True):
        start = time.perf_counter()
        policy = Scheduled(net, knots, worth_from, worth, truncate, pull)
        r = evaluate(policy, RECIPE.env, maps, VALIDATION_SEED, batch_size=min(maps, 500))
        g = gained(r["entropy_curve"])
        print(
            f"ensemble {ensemble} {setting}: {r['mean']:.2f} ± {r['std']:.2f}, 10th pct "
            f"{np.percentile(r['returns'], 10):.1f}; removed by t = 150 {g[150]:.2f}, by 250 "
            f"{g[250]:.2f} ({time.perf_counter() - start:.0f} s)",
            flush=True,
        )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    c = sub.add_parser("curves")
    c.add_argument("--row", default="dart_ensemble_search", choices=sorted(RECORDS))
    v = sub.add_parser("revisits")
    v.add_argument("--maps", type=int, default=200)
    g = sub.add_parser("grid")
    g.add_argument("--maps", type=int, default=200)
    g.add_argument("--ensemble", type=int, default=0)
    g.add_argument("settings", nargs="+", help="KNOTS|WORTH_FROM|WORTH|TRUNCATE")
    args = parser.parse_args()
    torch.set_num_threads(1)  # as the records were made
    with torch.no_grad():
        if args.command == "curves":
            curves(args.row)
        elif args.command == "revisits":
            revisits(args.maps)
        else:
            grid(args.maps, args.ensemble, args.settings)


if __name__ == "__main__":
    main()
