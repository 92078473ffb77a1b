"""Map priors p(m): each draws one N×N occupancy map from a generator.

A prior is a function `(cfg, generator) -> [N, N]` bool tensor (True = occupied) on the CPU,
registered by name in `PRIORS`; `env.map=<name>` selects it. The env calls it once per episode
with that episode's own generator, so episode k's map depends only on (seed, k).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

import torch

if TYPE_CHECKING:
    from rl_mapping.config import EnvConfig

Prior = Callable[["EnvConfig", torch.Generator], torch.Tensor]


def bernoulli(cfg: EnvConfig, generator: torch.Generator) -> torch.Tensor:
    """Each cell occupied independently with probability `cfg.prior` (paper: 0.1). `[N, N]`."""
    return torch.rand(cfg.size, cfg.size, generator=generator) < cfg.prior


PRIORS: dict[str, Prior] = {"bernoulli": bernoulli}
