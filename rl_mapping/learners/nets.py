"""The paper's actor-critics (Architecture Design). Each maps `[B, C, 2N−1, 2N−1]` to action
logits `[B, A]` and a value `[B]`, through a shared feature vector of size 256.

An architecture is a function `(cfg, channels, window, levels) -> nn.Module` that returns the
trunk (observation → features; `levels`, env.levels, is read by the egocentric net only);
`ARCHS` registers them by name for `train.py arch=<name>`. `arch.init=orthogonal` initialises
any of them as CleanRL does (`orthogonal_init`).
Sizes are computed from the window, not hard-coded to N = 25.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import torch
from torch import nn

from rl_mapping.config import ArchConfig
from rl_mapping.env.observation import multiscale
from rl_mapping.names import ARCH_NAMES, check_registry, parse_levels

DEFAULT_LEVELS = "15x1,7x7"  # env.levels: the egocentric net's two scales


def conv_out(size: int, kernel: int, stride: int, padding: int = 0) -> int:
    return (size + 2 * padding - kernel) // stride + 1


def mlp(cfg: ArchConfig, channels: int, window: int, levels: str = DEFAULT_LEVELS) -> nn.Module:
    """Flatten → FC 256 → ReLU."""
    return nn.Sequential(nn.Flatten(), nn.Linear(channels * window * window, cfg.hidden), nn.ReLU())


def cnn(cfg: ArchConfig, channels: int, window: int, levels: str = DEFAULT_LEVELS) -> nn.Module:
    """Conv 32×3×3 /2 → conv 32×4×4 /2 → conv 32×8×8 /1 (ReLU each) → FC 256 → ReLU.

    At N = 25 the map is 49 → 24 → 11 → 4, so the FC reads 32×4×4."""
    side = conv_out(conv_out(conv_out(window, 3, 2), 4, 2), 8, 1)
    if side < 1:
        raise ValueError(
            f"arch.name='cnn' needs a window of at least 37 (env.size >= 19), got {window}"
        )
    return nn.Sequential(
        nn.Conv2d(channels, 32, 3, stride=2),
        nn.ReLU(),
        nn.Conv2d(32, 32, 4, stride=2),
        nn.ReLU(),
        nn.Conv2d(32, 32, 8, stride=1),
        nn.ReLU(),
        nn.Flatten(),
        nn.Linear(32 * side * side, cfg.hidden),
        nn.ReLU(),
    )


class ResidualBlock(nn.Module):
    """x ↦ ReLU(x + conv(ReLU(conv(x)))), both convs 3×3, stride 1, padding 1."""

    def __init__(self, width: int):
        super().__init__()
        self.conv1 = nn.Conv2d(width, width, 3, padding=1)
        self.conv2 = nn.Conv2d(width, width, 3, padding=1)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return torch.relu(x + self.conv2(torch.relu(self.conv1(x))))


def resnet(
    cfg: ArchConfig, channels: int, window: int, levels: str = DEFAULT_LEVELS, width: int = 64
) -> nn.Module:
    """Conv 64×3×3 → ReLU → 6 residual blocks → flatten (64×49×49) → FC 256 → ReLU."""
    return nn.Sequential(
        nn.Conv2d(channels, width, 3, padding=1),
        nn.ReLU(),
        *[ResidualBlock(width) for _ in range(6)],
        nn.Flatten(),
        nn.Linear(width * window * window, cfg.hidden),
        nn.ReLU(),
    )


def resnet32(
    cfg: ArchConfig, channels: int, window: int, levels: str = DEFAULT_LEVELS
) -> nn.Module:
    """The released code's ResNet: as `resnet` with 32 filters."""
    return resnet(cfg, channels, window, width=32)


class CnnReleased(nn.Module):
    """The released code's CNN (its model.py): conv 32×8×8 /2 → conv 64×4×4 /2 → conv
    32×3×3 /1 (ReLU each) → flatten, concatenated with the 5×5 belief (probability channel)
    around the robot → FC `hidden` (the released code: 64, conf/arch/cnn_released.yaml) →
    ReLU. At N = 25: 49 → 21 → 9 → 7."""

    def __init__(self, cfg: ArchConfig, channels: int, window: int):
        super().__init__()
        side = conv_out(conv_out(conv_out(window, 8, 2), 4, 2), 3, 1)
        if side < 1:
            raise ValueError(
                f"arch.name='cnn_released' needs a window of at least 21, got {window}"
            )
        self.convs = nn.Sequential(
            nn.Conv2d(channels, 32, 8, stride=2),
            nn.ReLU(),
            nn.Conv2d(32, 64, 4, stride=2),
            nn.ReLU(),
            nn.Conv2d(64, 32, 3, stride=1),
            nn.ReLU(),
            nn.Flatten(),
        )
        self.centre = window // 2
        self.fc = nn.Sequential(nn.Linear(32 * side * side + 25, cfg.hidden), nn.ReLU())

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        """obs `[B, C, W, W]` → features `[B, hidden]`."""
        c = self.centre
        patch = obs[:, 0, c - 2 : c + 3, c - 2 : c + 3].flatten(1)  # the 5×5 belief
        return self.fc(torch.cat([self.convs(obs), patch], 1))


def cnn_released(
    cfg: ArchConfig, channels: int, window: int, levels: str = DEFAULT_LEVELS
) -> nn.Module:
    return CnnReleased(cfg, channels, window)


class Egocentric(nn.Module):
    """Multi-scale egocentric trunk (ours): squares around the drone at several scales
    (env.levels; by default the full-resolution 15×15 crop beside the whole window
    average-pooled to 7×7, one cell per 7×7 block at N = 25), flattened → FC hidden → ReLU →
    FC hidden → ReLU. Near cells decide the next move, the coarse view says where unexplored
    space lies; ~10× fewer inputs than the MLP's. It reads a window `[B, C, W, W]` and pools it
    itself, or the env's multi-scale observation `[B, F]` (env.observation=multiscale), which
    is the same view computed once per step instead of in every epoch."""

    def __init__(self, cfg: ArchConfig, channels: int, window: int, levels: str = DEFAULT_LEVELS):
        super().__init__()
        # The default levels on a window keep the original crop and adaptive pool (the
        # shipped agents' bits; at W = 49 the same means as the reshape-and-mean to rounding).
        self.original = levels == DEFAULT_LEVELS
        self.levels = parse_levels(levels)
        self.crop = min(15, window)
        self.start = (window - self.crop) // 2
        self.pool = nn.AdaptiveAvgPool2d(7)
        if self.original:
            inputs = channels * (self.crop**2 + 49)
        else:
            inputs = channels * sum(side * side for side, _ in self.levels)
        self.mlp = nn.Sequential(
            nn.Linear(inputs, cfg.hidden), nn.ReLU(), nn.Linear(cfg.hidden, cfg.hidden), nn.ReLU()
        )

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        """obs `[B, C, W, W]` (drone at the centre) or `[B, F]` (already multi-scale) →
        features `[B, hidden]`."""
        if obs.dim() == 2:
            return self.mlp(obs)
        if not self.original:
            return self.mlp(multiscale(obs, self.levels))
        a, c = self.start, self.crop
        near = obs[:, :, a : a + c, a : a + c].flatten(1)
        far = self.pool(obs).flatten(1)
        return self.mlp(torch.cat([near, far], 1))


def egocentric(cfg: ArchConfig, channels: int, window: int, levels: str) -> nn.Module:
    return Egocentric(cfg, channels, window, levels)


ARCHS: dict[str, Callable[[ArchConfig, int, int, str], nn.Module]] = {
    "egocentric": egocentric,
    "cnn_released": cnn_released,
    "mlp": mlp,
    "cnn": cnn,
    "resnet": resnet,
    "resnet32": resnet32,
}
check_registry("nets.ARCHS", ARCHS, ARCH_NAMES)


class ActorCritic(nn.Module):
    """A trunk from `ARCHS` and two heads: FC → logits of π (softmax taken by the caller's
    Categorical) and FC → V."""

    def __init__(
        self,
        cfg: ArchConfig,
        channels: int,
        window: int,
        num_actions: int,
        levels: str = DEFAULT_LEVELS,
    ):
        super().__init__()
        self.trunk = ARCHS[cfg.name](cfg, channels, window, levels)
        self.policy = nn.Linear(cfg.hidden, num_actions)
        self.value = nn.Linear(cfg.hidden, 1)
        if cfg.init == "orthogonal":
            orthogonal_init(self)
        # Convolutions run channels-last (NHWC, oneDNN's own layout: no reorder each call): the
        # same maths to float rounding, a third faster for the CNN-MLP's batch-1 forward on
        # this CPU. Only the strides change; the state_dict's shapes and values do not.
        self.channels_last = any(isinstance(m, nn.Conv2d) for m in self.trunk.modules())
        if self.channels_last:
            self.to(memory_format=torch.channels_last)  # type: ignore[call-overload]

    def forward(self, obs: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """obs `[B, C, W, W]` → logits `[B, A]`, value `[B]`."""
        if self.channels_last:
            obs = obs.contiguous(memory_format=torch.channels_last)
        features = self.trunk(obs)
        return self.policy(features), self.value(features)[:, 0]


def orthogonal_init(net: ActorCritic) -> None:
    """CleanRL's initialisation (after Engstrom et al. 2020): every linear and conv layer
    orthogonal with gain √2 and zero bias, the policy head with gain 0.01 (π starts near
    uniform) and the value head with gain 1."""
    for module in net.modules():
        if isinstance(module, nn.Linear | nn.Conv2d):
            nn.init.orthogonal_(module.weight, math.sqrt(2))
            if module.bias is not None:
                nn.init.zeros_(module.bias)
    nn.init.orthogonal_(net.policy.weight, 0.01)
    nn.init.orthogonal_(net.value.weight, 1.0)


def build(
    cfg: ArchConfig,
    env_window: int,
    num_actions: int,
    channels: int = 2,
    levels: str = DEFAULT_LEVELS,
) -> ActorCritic:
    return ActorCritic(cfg, channels, env_window, num_actions, levels)


def with_planner_prior(net: ActorCritic, app) -> ActorCritic:
    """`net`, marked with its planner prior (`app.algo`, when it names one: acting.agent_policy
    then acts with it); the mark is the config's, not a weight."""
    if getattr(app.algo, "prior", None) is not None:
        net.planner_prior = app.algo
    return net


def num_parameters(net: nn.Module) -> int:
    return sum(p.numel() for p in net.parameters())


class Ensemble(nn.Module):
    """Trained nets acting as one (ours): the mean of their logits, so π is the members'
    policies' geometric mean renormalised, and the mean of their values. Imitating students
    trained from different seeds err in different states; together they err less."""

    def __init__(self, members: list[nn.Module]):
        super().__init__()
        self.members = nn.ModuleList(members)

    def forward(self, obs: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """obs `[B, C, W, W]` → mean logits `[B, A]`, mean value `[B]`."""
        outputs = [member(obs) for member in self.members]
        logits = torch.stack([out[0] for out in outputs]).mean(0)
        return logits, torch.stack([out[1] for out in outputs]).mean(0)
