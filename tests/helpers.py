from pathlib import Path

import torch

from rl_mapping import belief
from rl_mapping.env import MappingEnv


def set_belief(env: MappingEnv, logodds: torch.Tensor) -> None:
    """Overwrite the belief of every env with `logodds` `[B, N, N]` (for hand-built cases)."""
    env.logodds[:, env.interior] = logodds.reshape(env.num_envs, -1).float()
    env.features = belief.cell_features(env.logodds)


ROOT = Path(__file__).resolve().parent.parent
# A tiny training run as Hydra overrides: a 6×6 map, 20-step episodes, 8 envs, CPU, quiet.
TINY = [
    "env.size=6",
    "env.episode_length=20",
    "train.num_envs=8",
    "train.n_steps=5",
    "train.checkpoint_every=8",
    "train.progress=false",
    "device=cpu",
]
