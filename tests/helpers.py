from pathlib import Path

import torch

from rl_mapping.config import ArchConfig, EnvConfig, TrainApp, TrainConfig
from rl_mapping.env import belief
from rl_mapping.env.mapping_env import MappingEnv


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


def tiny_app(env: EnvConfig | None = None, **train) -> TrainApp:
    """A tiny TrainApp (6×6 map, 20-step episodes, 8 envs, an MLP) for learner tests."""
    defaults = dict(
        episodes=32,
        num_envs=8,
        n_steps=5,
        checkpoint_every=8,
        image_every=16,
        eval_episodes=0,
        progress=False,
    )
    return TrainApp(
        env=env or EnvConfig(size=6, episode_length=20),
        arch=ArchConfig(name="mlp"),
        train=TrainConfig(**{**defaults, **train}),
        seed=1,
        device="cpu",
    )


# The paper's worked example (Architecture Design): the 5×5 centred belief C_0 of a 3×3 map
# of belief 0.5 with 0 at the robot's cell (0, 0), outside filled with 1.
PAPER_C0 = torch.tensor(
    [
        [1, 1, 1, 1, 1],
        [1, 1, 1, 1, 1],
        [1, 1, 0, 0.5, 0.5],
        [1, 1, 0.5, 0.5, 0.5],
        [1, 1, 0.5, 0.5, 0.5],
    ],
    dtype=torch.float64,
)
