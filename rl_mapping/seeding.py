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
