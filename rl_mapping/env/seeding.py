"""Where every random draw of an episode comes from, and which maps are held out.

Episode k of seed s draws its map, start pose, sensor noise and policy noise from generators
seeded by `episode_seed(s, k, stream)`: a pure function of (s, k), so the maps and noise an
episode sees never depend on the batch it runs in or the device. Training uses episode indices
in TRAIN_EPISODES, evaluation in EVAL_EPISODES.

torch's CPU generator (mt19937) keeps only the low 32 bits of a seed, so (seed, episode,
stream) is hashed to 31 bits and the top bit is the split: a training episode and an
evaluation episode never share a generator seed, whatever the seeds, which is what makes the
evaluation maps unseen. (Two episodes of one split may, with probability ~2⁻³¹ per pair, draw
the same map; that only repeats a map, it never leaks one across the split.)
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import torch

from rl_mapping.config import EnvConfig
from rl_mapping.env.maps import prior_of, starts_on_free
from rl_mapping.env.sensors import NUM_HEADINGS

TRAIN_EPISODES = range(0, 2**31)
EVAL_EPISODES = range(2**31, 2**32)
SEED_RANGE = range(0, 2**30)
STREAMS = {"map": 0, "pose": 1, "sensor": 2, "policy": 3}


_M64 = 2**64 - 1


def _mix64(x: int) -> int:
    """splitmix64's finaliser: a bijection of 64-bit integers that scatters nearby inputs."""
    x = ((x ^ (x >> 30)) * 0xBF58476D1CE4E5B9) & _M64
    x = ((x ^ (x >> 27)) * 0x94D049BB133111EB) & _M64
    return x ^ (x >> 31)


def episode_seed(seed: int, episode: int, stream: str) -> int:
    """32-bit generator seed of (seed, episode, stream); its top bit is the episode's split."""
    if seed not in SEED_RANGE:
        raise ValueError(f"seed={seed} is not allowed: an integer in [0, 2**30)")
    if not 0 <= episode < 2**32:
        raise ValueError(f"episode={episode} is not allowed: an integer in [0, 2**32)")
    key = (seed << 34) | (episode << 2) | STREAMS[stream]
    split = int(episode in EVAL_EPISODES)
    return (split << 31) | (_mix64(key) & 0x7FFFFFFF)


def eval_episode(index: int) -> int:
    """Episode id of the index-th held-out evaluation map."""
    episode = EVAL_EPISODES.start + index
    assert episode in EVAL_EPISODES, f"evaluation index {index} is outside the held-out range"
    return episode


def train_episode(index: int) -> int:
    """Episode id of the index-th training episode."""
    assert index in TRAIN_EPISODES, f"training episode {index} reaches the held-out range"
    return index


@dataclass
class EpisodeDraws:
    """Everything random about B episodes, drawn at reset (CPU tensors)."""

    maps: torch.Tensor | None  # [B, N, N] bool true maps from the prior (None: maps given)
    start_cells: torch.Tensor | None  # [B, D] flat start cells (None: poses given)
    headings: torch.Tensor  # [B·D] start headings (0 for a sensor that does not turn)
    sensor_noise: torch.Tensor  # [B, T, D, K] uniforms of the sensor readings
    policy_noise: torch.Tensor  # [B, T, D] uniforms of the policy's draws


def draw_episodes(
    cfg: EnvConfig,
    seeds: Sequence[int],
    episodes: Sequence[int],
    cells_read: int,
    turning: bool,
    draw_maps: bool = True,
    draw_poses: bool = True,
) -> EpisodeDraws:
    """The random draws of episodes `episodes[b]` of run seeds `seeds[b]` (B of each), a pure
    function of (seed, episode): each episode's map, start poses, sensor and policy noise come
    from their own generator streams (rl_mapping.env.seeding.episode_seed), so an episode is the
    same in any batch. One loop over episodes (at reset, never per step).

    Start poses are uniform over all cells (the released code forces each start cell free),
    or uniform over free cells for a prior in START_ON_FREE; headings are drawn after the
    poses, so a sensor that ignores them leaves every other draw as it was.
    """
    D, N, T, K = cfg.num_agents, cfg.size, cfg.episode_length, cells_read
    B = len(episodes)
    prior, start_on_free = prior_of(cfg), starts_on_free(cfg)
    maps, cells, headings = [], [], []
    # [B, T, D, K]: with D = 1 the same draws, in the same order, as a [B, T, K] tensor.
    sensor_noise = torch.empty(B, T, D, K)
    policy_noise = torch.empty(B, T, D)
    gen = torch.Generator()
    for b, episode in enumerate(episodes):
        seed = seeds[b]
        if draw_maps:
            gen.manual_seed(episode_seed(seed, episode, "map"))
            maps.append(prior(cfg, gen))
        gen.manual_seed(episode_seed(seed, episode, "pose"))
        if draw_poses:
            if start_on_free and draw_maps:
                free = (~maps[-1].reshape(-1)).nonzero()[:, 0]
                cells.append(free[torch.randint(len(free), (D,), generator=gen)])
            else:
                cells.append(torch.randint(N * N, (D,), generator=gen))
        headings.append(
            torch.randint(NUM_HEADINGS, (D,), generator=gen)
            if turning
            else torch.zeros(D, dtype=torch.long)
        )
        gen.manual_seed(episode_seed(seed, episode, "sensor"))
        torch.rand(T, D, K, generator=gen, out=sensor_noise[b])
        gen.manual_seed(episode_seed(seed, episode, "policy"))
        torch.rand(T, D, generator=gen, out=policy_noise[b])
    return EpisodeDraws(
        torch.stack(maps) if draw_maps else None,
        torch.stack(cells) if draw_poses else None,
        torch.cat(headings),
        sensor_noise,
        policy_noise,
    )
