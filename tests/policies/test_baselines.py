import itertools
import math

import pytest
import torch

from rl_mapping.config import ConfigError, EnvConfig
from rl_mapping.env import belief
from rl_mapping.env.mapping_env import MappingEnv
from rl_mapping.eval_config import PolicyConfig
from rl_mapping.policies.baselines import (
    infogain_scores,
    myopic,
    myopic_scores,
    random,
    sample,
)
from rl_mapping.policies.evaluation import evaluate
from rl_mapping.policies.registry import make_policy
from tests.helpers import set_belief

FREE = -math.inf


def env_at(size, pose, num_actions=4, batch=1, accuracy=0.8, radius=1):
    cfg = EnvConfig(
        size=size,
        num_actions=num_actions,
        sensor_accuracy=accuracy,
        sensor_radius=radius,
        episode_length=10,
    )
    env = MappingEnv(cfg, batch)
    maps = torch.zeros(batch, size, size, dtype=torch.bool)
    env.reset(seed=0, maps=maps, poses=torch.tensor([pose] * batch))
    return env


def test_myopic_scores_by_hand():
    """Robot at (2, 2) of a 5×5 known-free map, except: (1,4), (2,4), (3,4) and (2,1) at 0.5
    (1 bit each), (1,0), (2,0), (3,0) at 0.5. Hand computation, score = p_free(target) ×
    bits of its 8 neighbours:
      down  (3,2): neighbours rows 2–4, cols 1–3 → (2,1): 1 bit, p_free 1 → 1
      up    (1,2): rows 0–2, cols 1–3 → (2,1) → 1
      right (2,3): rows 1–3, cols 2–4 → (1,4), (2,4), (3,4) → 3
      left  (2,1): p_free 0.5; rows 1–3, cols 0–2 → (1,0), (2,0), (3,0) → 0.5 × 3 = 1.5
    """
    env = env_at(5, [2, 2])
    lo = torch.full((1, 5, 5), FREE)
    for r, c in [(1, 4), (2, 4), (3, 4), (2, 1), (1, 0), (2, 0), (3, 0)]:
        lo[0, r, c] = 0.0
    set_belief(env, lo)
    assert torch.allclose(myopic_scores(env), torch.tensor([[1.0, 1.0, 3.0, 1.5]]).double())
    assert myopic(env).tolist() == [2]


def test_myopic_ties_go_to_lowest_action_and_all_zero_gives_zero():
    env = env_at(5, [2, 2])  # uniform belief: all four scores 0.5 × 8 = 4
    assert torch.allclose(myopic_scores(env), torch.full((1, 4), 4.0).double())
    assert myopic(env).tolist() == [0]
    set_belief(env, torch.full((1, 5, 5), FREE))  # nothing left to learn
    assert (myopic_scores(env) == 0).all() and myopic(env).tolist() == [0]
    lo = torch.full((1, 5, 5), FREE)
    lo[0, 0, 1] = lo[0, 0, 3] = 0.0  # neighbours of up's target (1,2), of no other
    lo[0, 1, 4] = 0.0  # a neighbour of right's target (2,3) only
    set_belief(env, lo)
    scores = myopic_scores(env)[0]
    assert scores.tolist() == [0.0, 2.0, 1.0, 0.0]
    lo[0, 3, 4] = 0.0  # now right (2,3) also sees (3,4): 2 bits, a tie with up
    set_belief(env, lo)
    assert myopic_scores(env)[0].tolist() == [0.0, 2.0, 2.0, 0.0]
    assert myopic(env).tolist() == [1]


def test_myopic_target_off_the_map_scores_zero():
    env = env_at(4, [0, 0])
    scores = myopic_scores(env)[0]
    assert scores[1] == 0 and scores[3] == 0 and scores[0] > 0 and scores[2] > 0


def brute_force_gain(env, b=0):
    """H(b) − E[H(b')] for each action by enumerating both move outcomes and every joint
    reading of the window (2^|W| cases), with the env's own update rules."""
    N = env.size
    lo = env.belief_logodds[b].double()
    step = env.sensor.logodds_step
    acc = env.sensor.accuracy
    now = belief.entropy_from_logodds(lo).sum().item()

    def expected_after(pose):
        cells = [(pose[0] + dr, pose[1] + dc) for dr, dc in env.sensor.offsets[0].tolist()]
        cells = [(r, c) for r, c in cells if 0 <= r < N and 0 <= c < N]
        total = 0.0
        for readings in itertools.product([0, 1], repeat=len(cells)):
            post = lo.clone()
            weight = 1.0
            for (r, c), z in zip(cells, readings, strict=True):
                p = belief.logodds_to_prob(lo[r, c]).item()
                q = p * acc + (1 - p) * (1 - acc)
                weight *= q if z else 1 - q
                if not math.isinf(post[r, c].item()):
                    post[r, c] += step if z else -step
            post[pose] = -math.inf
            total += weight * belief.entropy_from_logodds(post).sum().item()
        return total

    x = tuple(env.pose[b].tolist())
    gains = []
    for dr, dc in env.moves.tolist():
        t = (x[0] + dr, x[1] + dc)
        inside = 0 <= t[0] < N and 0 <= t[1] < N
        p_occ = belief.logodds_to_prob(lo[t]).item() if inside else 1.0
        exp = (1 - p_occ) * expected_after(t) if p_occ < 1 else 0.0
        exp += p_occ * expected_after(x) if p_occ > 0 else 0.0
        gains.append(now - exp)
    return torch.tensor(gains, dtype=torch.float64)


@pytest.mark.parametrize(
    ("pose", "num_actions", "accuracy"),
    [([1, 2], 4, 0.8), ([0, 0], 6, 0.8), ([3, 1], 4, 0.65), ([2, 2], 4, 1.0)],
)
def test_infogain_matches_brute_force(pose, num_actions, accuracy):
    env = env_at(4, pose, num_actions, accuracy=accuracy)
    gen = torch.Generator().manual_seed(1)
    levels = torch.randint(-3, 4, (1, 4, 4), generator=gen).double() * env.sensor.logodds_step
    known = torch.rand(1, 4, 4, generator=gen) < 0.2
    lo = torch.where(known, torch.tensor(FREE).double(), levels).nan_to_num(0.0)
    lo[0, pose[0], pose[1]] = FREE
    set_belief(env, lo)
    assert torch.allclose(infogain_scores(env)[0], brute_force_gain(env), atol=1e-5)


def test_random_policy_is_uniform_and_from_the_episode_stream():
    env = MappingEnv(EnvConfig(), 500)
    env.reset(seed=0)
    counts = torch.zeros(4)
    for _ in range(20):
        a = random(env)
        counts += torch.bincount(a, minlength=4)
        env.step(a)
    assert (counts / counts.sum() - 0.25).abs().max() < 0.01


def test_sample_inverts_the_cdf_by_hand():
    probs = torch.tensor([[0.2, 0.3, 0.5]]).expand(5, 3)
    u = torch.tensor([0.0, 0.19, 0.2, 0.49, 0.999])
    assert sample(probs, u).tolist() == [0, 0, 1, 1, 2]


@pytest.mark.slow
def test_evaluation_identical_in_one_batch_or_in_chunks():
    cfg = EnvConfig()
    one = evaluate(make_policy("random"), cfg, episodes=1000, seed=3, batch_size=1000)
    chunks = evaluate(make_policy("random"), cfg, episodes=1000, seed=3, batch_size=100)
    assert one["returns"] == chunks["returns"]
    one = evaluate(make_policy("myopic"), cfg, episodes=1000, batch_size=1000)
    chunks = evaluate(make_policy("myopic"), cfg, episodes=1000, batch_size=100)
    assert one["returns"] == chunks["returns"]
    assert len(one["entropy_curve"]) == cfg.episode_length + 1
    assert one["entropy_curve"][0] == pytest.approx(625 * math.log(2))
    assert one["entropy_curve"][-1] == pytest.approx(625 * math.log(2) - one["mean"], rel=1e-6)
    assert 0 < one["coverage"] <= 1 and 0 < one["map_accuracy"] <= 1


def test_bad_policy_name_lists_the_valid_ones():
    with pytest.raises(ConfigError, match=r"policy\.name='greedy'.*checkpoint.*infogain.*myopic"):
        PolicyConfig(name="greedy")
    with pytest.raises(ConfigError, match="policy.path"):
        PolicyConfig(name="checkpoint")
