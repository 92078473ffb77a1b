"""Two changes to the range sensor's fan sweep, tried on validation maps before the learned
end game was (issue #53; results/settings/README.md): (a) the cone tilted by `tilt` · 30°
from across the lane towards the way it runs (at tilt 3 it faces along the lane, so it reads
the next lane cells before moving into them: the 9 blind failed moves of
`research.range_sweep_steps`), and (b) one pass only (the lanes facing the unswept side, then
the frontier, not the way back on the lanes between). Each point is the carry-on sweep at a
lane spacing, run on the same validation maps (eval.seed 1), its mean return; the record goes
to results/settings/range/sweep_variants.json.

    python -m research.range_sweep_variants           # 100 maps, spacings 4–8, tilts 0, 2, 3
2026-12-24, written when the learned range end game (ppo_range_endgame) was set up.
"""

from __future__ import annotations

import argparse
import itertools

import torch

from research.sweep_end_game import on_validation_maps
from rl_mapping.config import EnvConfig
from rl_mapping.env.sensors import NUM_HEADINGS
from rl_mapping.policies.sweeps import FACING, Sweep, fan_lanes
from rl_mapping.runinfo import REPO, provenance, write_json

RECORD = REPO / "results" / "settings" / "range" / "sweep_variants.json"


def running_headings(cells: torch.Tensor, size: int) -> torch.Tensor:
    """The heading of the way a sweep runs at each of its lane cells `[B, M]` flat: towards
    the next lane cell where that is a neighbour (on a lane), else the last such heading
    (a lane's end, where the sweep changes lanes). → `[B, M]` long."""
    following = torch.cat([cells[:, 1:], cells[:, -1:]], 1)
    rows, cols = following // size - cells // size, following % size - cells % size
    running = torch.full_like(cells, FACING[(0, 1)])
    for (dr, dc), heading in FACING.items():
        running = torch.where((rows == dr) & (cols == dc), heading, running)
    along = (rows.abs() + cols.abs()) == 1
    for j in range(1, cells.shape[1]):  # once per lane cell, at reset: not a hot path
        running[:, j] = torch.where(along[:, j], running[:, j], running[:, j - 1])
    return running


def tilted(headings: torch.Tensor, running: torch.Tensor, tilt: int) -> torch.Tensor:
    """Each lane cell's heading `[B, M]` turned `tilt` · 30° towards the way the sweep runs
    `[B, M]` there (a quarter turn from it either way). → `[B, M]` long."""
    towards = torch.where((running - headings) % NUM_HEADINGS == NUM_HEADINGS // 4, 1, -1)
    return (headings + tilt * towards) % NUM_HEADINGS


def sweep_return(maps: int, spacing: int, tilt: int, passes: int, seed: int = 1) -> float:
    """The carry-on fan sweep at lanes `spacing`, its cone tilted by `tilt`, over 1 or 2
    passes, on `maps` validation maps → its mean return (nats)."""
    cfg = EnvConfig(sensor="range", num_actions=6)
    sweep = Sweep(carry_on=True, lane_spacing=spacing)
    env = on_validation_maps(cfg, sweep, maps, seed)
    if tilt:
        running = running_headings(sweep.lane_cells, env.size)
        sweep.lane_headings = tilted(sweep.lane_headings, running, tilt)
    if passes == 1:  # the first pass's lane cells only: the frontier after them
        first = len(fan_lanes(env.size, spacing)[0]) * env.size
        sweep.lane_cells = sweep.lane_cells[:, :first]
        sweep.lane_headings = sweep.lane_headings[:, :first]
    start = env.total_entropy()
    for _ in range(cfg.episode_length):
        env.step(sweep(env))
    return float((start - env.total_entropy()).mean())


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--maps", type=int, default=100)
    parser.add_argument("--spacings", type=int, nargs="+", default=[4, 5, 6, 7, 8])
    parser.add_argument("--tilts", type=int, nargs="+", default=[0, 2, 3])
    args = parser.parse_args(argv)
    points = []
    for spacing, tilt, passes in itertools.product(args.spacings, args.tilts, (1, 2)):
        mean = sweep_return(args.maps, spacing, tilt, passes)
        points.append({"lane_spacing": spacing, "tilt": tilt, "passes": passes, "mean": mean})
        print(f"lanes {spacing}, tilt {tilt * 30}°, {passes} pass(es): {mean:.2f}", flush=True)
    best = max(points, key=lambda p: p["mean"])
    print("best:", best)
    write_json(RECORD, {"validation_seed": 1, "maps": args.maps, "points": points, "best": best,
                        **provenance()})  # fmt: skip
    print(f"wrote {RECORD.relative_to(REPO)}")


if __name__ == "__main__":
    main()
