"""The maths of an occupancy-grid belief: log-odds, probabilities, entropies, centring.

Every function here is pure and works on tensors of any shape unless its docstring says
otherwise. Log-odds may be ±inf: -inf is a cell known to be free (the robot's own cell), +inf a
cell known to be occupied (a perfect sensor's reading, or the outside of the map).
"""

from __future__ import annotations

import math

import torch

LN2 = math.log(2.0)


def logodds_to_prob(logodds: torch.Tensor) -> torch.Tensor:
    """p = 1 - 1 / (1 + exp(l)) (paper, Section 3.1); exactly 0 at -inf and 1 at +inf."""
    return torch.sigmoid(logodds)


def prob_to_logodds(prob: torch.Tensor) -> torch.Tensor:
    """l = log(p / (1 - p)); ±inf at p ∈ {0, 1}."""
    return torch.logit(prob)


def binary_entropy(prob: torch.Tensor) -> torch.Tensor:
    """H(p) = -p ln p - (1-p) ln(1-p) in nats, exactly 0 at p ∈ {0, 1} (xlogy, not log)."""
    # 0 − (…) rather than −(…): +0.0, not −0.0, at certainty
    return 0.0 - (torch.special.xlogy(prob, prob) + torch.special.xlogy(1.0 - prob, 1.0 - prob))


def entropy_from_logodds(logodds: torch.Tensor) -> torch.Tensor:
    """Binary entropy in nats of the cell whose log-odds is `logodds`, stable for any |l|.

    With a = |l|: H = softplus(-a) + a·σ(-a) (both terms of -p ln p - (1-p) ln(1-p) written
    without forming p), and exactly 0 at l = ±inf where the formula would give inf·0.
    """
    neg_a = -logodds.abs()
    h = torch.nn.functional.softplus(neg_a) - neg_a * torch.sigmoid(neg_a)
    return h.nan_to_num_(nan=0.0)  # only a = inf gives NaN (inf·0); its entropy is 0


def scale_prob(prob: torch.Tensor) -> torch.Tensor:
    """Observation channel 0: p ↦ 2p − 1 ∈ [−1, 1]."""
    return 2.0 * prob - 1.0


def scaled_prob_from_logodds(logodds: torch.Tensor) -> torch.Tensor:
    """2σ(l) − 1 = tanh(l / 2): channel 0 in one pass, exactly ±1 at l = ±inf."""
    return torch.tanh(0.5 * logodds)


def scale_entropy(entropy: torch.Tensor) -> torch.Tensor:
    """Observation channel 1: H ↦ 2H/ln 2 − 1 ∈ [−1, 1] (H in nats, at most ln 2)."""
    return entropy * (2.0 / LN2) - 1.0


def cell_features(logodds: torch.Tensor) -> torch.Tensor:
    """Scaled [probability, entropy] of each cell: `[B, ...]` log-odds → `[B, 2, ...]`."""
    return torch.stack(
        [scaled_prob_from_logodds(logodds), scale_entropy(entropy_from_logodds(logodds))], 1
    )


def unscale_entropy(feature: torch.Tensor) -> torch.Tensor:
    """Inverse of `scale_entropy`: channel 1 back to nats."""
    return (feature + 1.0) * (0.5 * LN2)


# The outside of the map is known occupied: probability 1, entropy 0, scaled (1, −1).
OUTSIDE_FEATURES = (1.0, -1.0)


def centred_index(size: int, pose: torch.Tensor) -> torch.Tensor:
    """Flat index into the (2N−1)² window of every cell of an N×N map, for robots at `pose`.

    pose `[B, 2]` (row, col) → `[B, N²]`: cell (r, c) lands at window cell
    (r − i + N − 1, c − j + N − 1), so the robot at (i, j) sits at the centre (N−1, N−1).
    """
    window = 2 * size - 1
    cells = torch.arange(size, device=pose.device)
    base = (cells[:, None] * window + cells[None, :]).reshape(-1)  # [N²], pose (N−1, N−1)
    shift = (size - 1 - pose[:, 0]) * window + (size - 1 - pose[:, 1])  # [B]
    return shift[:, None] + base[None, :]


def centre(
    grid: torch.Tensor,
    pose: torch.Tensor,
    fill: tuple[float, ...],
    out: torch.Tensor | None = None,
) -> torch.Tensor:
    """Centre a map on the robot: `[B, C, N, N]` → `[B, C, 2N−1, 2N−1]`, outside filled.

    C_t = B_t[i−(N−1) : i+(N−1), j−(N−1) : j+(N−1)] with B padded by `fill[c]` in channel c
    (paper, Architecture Design). Built as one fill plus one scatter of the N² cells, which
    writes the large window once instead of gathering it cell by cell. `out`, if given, is
    written in place (e.g. a slot of rollout storage) and returned.
    """
    return scatter_window(grid, centred_index(grid.shape[-1], pose), fill, out)


def scatter_window(
    grid: torch.Tensor,
    index: torch.Tensor,
    fill: tuple[float, ...],
    out: torch.Tensor | None = None,
) -> torch.Tensor:
    """`centre` given the window cells of the map's cells, index `[B, N²]` (`centred_index`):
    grid `[B, C, N, N]` → out `[B, C, 2N−1, 2N−1]`."""
    batch, channels, size, _ = grid.shape
    window = 2 * size - 1
    if out is None:
        out = torch.empty(batch, channels, window, window, dtype=grid.dtype, device=grid.device)
    for c, value in enumerate(fill):  # a loop over the C (≤ 3) channels, not over envs or cells
        out[:, c].fill_(value)
    index = index[:, None, :].expand(batch, channels, size * size)
    out.view(batch, channels, window * window).scatter_(2, index, grid.reshape(batch, channels, -1))
    return out
