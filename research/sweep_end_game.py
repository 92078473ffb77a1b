"""What the team sweep leaves for a learned end game (issue #53, round six; results/settings/
README.md): on validation maps of the two-drone setting (eval.seed 1), the sweep at its tuned
lanes (2) run to the end, with the share of drones still on their lanes by step, the nats
gained in the last 60 steps, and the entropy left at the end, split into free cells and
buildings.

    python -m research.sweep_end_game            # 100 maps, as in the README
2026-12-24, written for the drones2 end-game recipe (conf/experiment/ppo_drones2_endgame.yaml).
"""

import argparse

from rl_mapping.config import EnvConfig
from rl_mapping.env.mapping_env import MappingEnv
from rl_mapping.env.seeding import eval_episode
from rl_mapping.policies.sweeps import Sweep


def on_validation_maps(cfg: EnvConfig, sweep: Sweep, maps: int, seed: int) -> MappingEnv:
    """An env of `cfg` on the first `maps` maps of `seed` (as `evaluate` draws them), `sweep`
    reset in it."""
    env = MappingEnv(cfg, num_envs=maps)
    env.reset(seed=seed, episodes=[eval_episode(i) for i in range(maps)])
    sweep.reset(env)
    return env


def entropy_left(env: MappingEnv) -> dict:
    """The entropy left in each map (a map's mean, nats), in all, in free cells, in buildings."""
    left = env.cell_entropy.flatten(1)
    buildings = env.maps.flatten(1).bool()
    return {
        "left_at_end": float(left.sum(1).mean()),
        "left_in_free_cells": float((left * ~buildings).sum(1).mean()),
        "left_in_buildings": float((left * buildings).sum(1).mean()),
    }


def end_game(maps: int, seed: int = 1, lane_spacing: int = 2) -> dict:
    """The team sweep on `maps` validation maps → shares on lanes by step, gains, residuals."""
    cfg = EnvConfig(num_agents=2)
    sweep = Sweep(lane_spacing=lane_spacing)
    env = on_validation_maps(cfg, sweep, maps, seed)
    on_lanes, entropy = [], [float(env.total_entropy().mean())]
    for _ in range(cfg.episode_length):
        env.step(sweep(env))
        on_lanes.append(float(sweep.in_lanes.float().mean()))
        entropy.append(float(env.total_entropy().mean()))
    return {
        "on_lanes": {t: on_lanes[t - 1] for t in (100, 200, 220, 240, 260)},
        "left_at_240": entropy[240],
        "gain_last_60": entropy[240] - entropy[300],
        **entropy_left(env),
    }


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--maps", type=int, default=100)
    args = parser.parse_args(argv)
    for key, value in end_game(args.maps).items():
        print(key, value)


if __name__ == "__main__":
    main()
