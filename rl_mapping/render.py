"""Pictures of one env: the true map beside the belief, as in the paper's Figure 2.

Left: buildings gray, free cells white; right: occupancy probability from black (0) to green
(1); the drones pink in both.
"""

from __future__ import annotations

import numpy as np

from rl_mapping.env import MappingEnv

PINK = np.array([255, 64, 200], dtype=np.uint8)


def frame(env: MappingEnv, index: int = 0, scale: int = 8, gap: int = 1) -> np.ndarray:
    """`[H, W, 3]` uint8 image of env `index`: true map | belief, each cell `scale` pixels."""
    occupied = env.maps[index].cpu().numpy()
    prob = env.belief[index].cpu().numpy()
    drones = env.episode_of_row(env.pose)[index].tolist()  # every drone of the episode
    truth = np.where(occupied[..., None], 128, 255).astype(np.uint8).repeat(3, -1)
    green = np.zeros((*prob.shape, 3), dtype=np.uint8)
    green[..., 1] = np.round(prob * 255).astype(np.uint8)
    for img in (truth, green):
        for row, col in drones:
            img[row, col] = PINK
    spacer = np.full((prob.shape[0], gap, 3), 40, dtype=np.uint8)
    both = np.concatenate([truth, spacer, green], axis=1)
    return both.repeat(scale, 0).repeat(scale, 1)
