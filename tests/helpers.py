import torch

from rl_mapping import belief
from rl_mapping.env import MappingEnv


def set_belief(env: MappingEnv, logodds: torch.Tensor) -> None:
    """Overwrite the belief of every env with `logodds` `[B, N, N]` (for hand-built cases)."""
    env.logodds[:, env.interior] = logodds.reshape(env.num_envs, -1).float()
    env.features = belief.cell_features(env.logodds)
