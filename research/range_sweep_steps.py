"""Where the range sensor's tuned sweep spends its 300 steps (issue #53; results/settings/
README.md, round six): on validation maps of the range setting (eval.seed 1), the carry-on fan
sweep at its tuned lanes (5) run to the end, with the steps that turn, move or fail (and of
those, the moves into a cell no reading had touched), how far along its lanes it gets, the
cells no reading has touched, and the entropy left at the end in free cells and buildings:
what a learned agent would have to do better than.

    python -m research.range_sweep_steps            # 100 maps, as in the README
2026-12-24, written after round six, to say where the range row's gap to its sweep can be.
"""

import argparse

import torch

from research.sweep_end_game import entropy_left, on_validation_maps
from rl_mapping.config import EnvConfig
from rl_mapping.policies.sweeps import Sweep

CHECKPOINTS = (100, 150, 200, 300)  # steps at which the gain so far and the phase are noted
TURNS = (4, 5)  # the range env's turn actions (+30°, −30°): the drone stays where it is


def spent(maps: int, seed: int = 1, lane_spacing: int = 5) -> dict:
    """The carry-on fan sweep on `maps` validation maps → steps by kind (a map's mean), the
    share of its lane cells passed, untouched cells, entropy left, the gain by some steps and
    the share still on the first pass of lanes then."""
    cfg = EnvConfig(sensor="range", num_actions=6)
    sweep = Sweep(carry_on=True, lane_spacing=lane_spacing)
    env = on_validation_maps(cfg, sweep, maps, seed)
    turned = failed = blind = moved = torch.zeros(maps)
    start, gained, on_first_pass = env.total_entropy(), {}, {}
    for t in range(1, cfg.episode_length + 1):
        before = env.pose.clone()
        actions = sweep(env)
        aim = (before + env.moves[actions]).clamp(0, env.size - 1)  # the cell it moves into
        unread = env.belief_logodds[torch.arange(maps), aim[:, 0], aim[:, 1]] == 0
        env.step(actions)
        turning = torch.isin(actions, torch.tensor(TURNS))
        stayed = (env.pose == before).all(-1)
        turned = turned + turning
        failed = failed + (~turning & stayed)
        blind = blind + (~turning & stayed & unread)
        moved = moved + (~turning & ~stayed)
        if t in CHECKPOINTS:
            gained[t] = float((start - env.total_entropy()).mean())
            on_first_pass[t] = float(sweep.in_first_pass.float().mean())
    left = env.cell_entropy.flatten(1)
    untouched = (env.belief_logodds == 0).flatten(1)
    return {
        "steps_turning": float(turned.mean()),
        "steps_moving": float(moved.mean()),
        "steps_failed": float(failed.mean()),
        "failed_into_unread_cells": float(blind.mean()),
        "lane_cells_passed": float((sweep.next.float() / sweep.lane_cells.shape[1]).mean()),
        "still_on_lanes_at_end": float(sweep.in_lanes.float().mean()),
        "cells_untouched": float(untouched.sum(1).float().mean()),
        "left_in_untouched_cells": float((left * untouched).sum(1).mean()),
        **entropy_left(env),
        **{f"gained_by_step_{t}": g for t, g in gained.items()},
        **{f"on_first_pass_at_step_{t}": share for t, share in on_first_pass.items()},
    }


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--maps", type=int, default=100)
    args = parser.parse_args(argv)
    for key, value in spent(args.maps).items():
        print(key, round(value, 3))


if __name__ == "__main__":
    main()
