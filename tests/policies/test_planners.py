"""Strong planners: worked cases for each rule, and the harness's promises for stateful ones."""

import itertools
import math

import pytest
import torch

from rl_mapping.config import ConfigError, EnvConfig
from rl_mapping.env import belief
from rl_mapping.env.mapping_env import MappingEnv
from rl_mapping.eval_config import PolicyConfig
from rl_mapping.policies.baselines import expected_cell_gain, frontier, frontier_distance
from rl_mapping.policies.bound import read_drops
from rl_mapping.policies.evaluation import evaluate
from rl_mapping.policies.horizon import SCORE_FLOOR, Horizon, move_sequences
from rl_mapping.policies.planners import Bumps, expected_drop, passable, prior_logit
from rl_mapping.policies.registry import make_policy
from rl_mapping.policies.sweeps import Sweep, first_pattern, lanes, sweep_patterns
from tests.helpers import set_belief

L = math.log(4.0)  # one reading of the paper's sensor


def free_env(size: int, poses: list[list[int]], walls=()) -> MappingEnv:
    env = MappingEnv(EnvConfig(size=size, episode_length=20), len(poses))
    maps = torch.zeros(len(poses), size, size, dtype=torch.bool)
    for b, r, c in walls:
        maps[b, r, c] = True
    env.reset(seed=0, maps=maps, poses=torch.tensor(poses))
    return env


def test_passability_is_judged_from_the_posterior_with_the_prior():
    logit = prior_logit(EnvConfig())  # log(0.1 / 0.9)
    assert logit == pytest.approx(math.log(1 / 9))
    lo = torch.tensor([0.0, L, 2 * L, math.inf, -math.inf])
    ok = passable(lo, logit, torch.zeros(5, dtype=torch.bool))
    # one "occupied" reading leaves a ~31% chance of a building: still passable; two: not
    assert ok.tolist() == [True, True, False, False, True]
    assert belief.logodds_to_prob(torch.tensor(L + logit)).item() == pytest.approx(4 / 13)
    assert not passable(lo, logit, torch.ones(5, dtype=torch.bool)).any()  # remembered wall


def test_a_blocked_move_is_remembered_for_the_rest_of_the_episode():
    env = free_env(5, [[2, 2], [2, 2]], walls=[(0, 2, 3)])  # a building right of drone 0
    bumps = Bumps()
    bumps.reset(env)
    actions = torch.tensor([2, 2])  # both move right
    bumps.record(env, actions)
    env.step(actions)
    bumps.update(env)
    assert env.pose.tolist() == [[2, 2], [2, 3]]
    assert bumps.blocked[0].nonzero().tolist() == [[2, 3]] and not bumps.blocked[1].any()
    # a move off the map needs no memory (the edge is known); a turn-free stay is no bump
    env2 = free_env(3, [[0, 0]])
    bumps.reset(env2)
    bumps.record(env2, torch.tensor([1]))
    env2.step(torch.tensor([1]))
    bumps.update(env2)
    assert not bumps.blocked.any()


def test_frontier_avoids_a_remembered_building():
    # Drone at (0, 0) of a 1-row corridor world: a building at (0, 1) believed free.
    env = free_env(4, [[0, 0]], walls=[(0, 0, 1)])
    frontier = make_policy("frontier")
    frontier.reset(env)
    lo = torch.full((1, 4, 4), -math.inf)
    lo[0, 0, 1] = -L  # believed free (a wrong reading) ...
    lo[0, 0, 2] = 0.0  # ... on the way to the only uncertain cell
    set_belief(env, lo)
    first = frontier(env)
    assert first.tolist() == [2]  # straight right, through the cell believed free
    env.step(first)
    set_belief(env, lo)  # the step's readings aside, the belief is as before
    assert frontier(env).tolist() == [0]  # the bump is remembered: around, down first


def test_sweep_lanes_are_three_apart_and_the_start_picks_the_order():
    assert lanes(25, 1) == [1, 4, 7, 10, 13, 16, 19, 22, 24]
    assert lanes(7, 1) == [1, 4, 6] and lanes(6, 1) == [1, 4]
    patterns = sweep_patterns(7, 1)
    assert patterns.shape == (8, 3 * 7)
    rc = [(int(c) // 7, int(c) % 7) for c in patterns[0]]
    assert rc[:8] == [(1, c) for c in range(7)] + [(4, 6)]  # boustrophedon
    assert [(int(c) // 7, int(c) % 7) for c in patterns[1][:2]] == [(1, 6), (1, 5)]  # flip
    assert [(int(c) // 7, int(c) % 7) for c in patterns[2][:1]] == [(5, 0)]  # from below
    assert [(int(c) // 7, int(c) % 7) for c in patterns[4][:2]] == [(0, 1), (1, 1)]  # columns
    poses = torch.tensor([[0, 0], [0, 6], [6, 0], [6, 6], [3, 1]])
    # nearest first lane cell: (1,0) p0; (1,6) p1; (5,0) p2; (5,6) p3; (3,1) → (1,0)? |2|+|1|
    # = 3 vs column pattern (0,1): 3 — the tie goes to the lowest pattern
    assert first_pattern(patterns, poses, 7).tolist() == [0, 1, 2, 3, 0]


def test_sweep_carry_on_goes_on_past_skipped_lane_cells_within_one_spacing():
    # 7×7, all free; both drones start at (1, 2) on lane 1: pattern 0 (its first lane cell
    # (1, 0) is 2 away, tied with column pattern 4's (0, 1): the lowest wins), whose order
    # along lane 1 is (1, 0), (1, 1), ..., (1, 6). Drone 0 has stood on (1, 2) (order 2),
    # drone 1 on (1, 3) (order 3).
    env = free_env(7, [[1, 2], [1, 2]])
    lo = torch.zeros(2, 7, 7)
    lo[0, 1, 2] = lo[1, 1, 3] = -math.inf
    set_belief(env, lo)
    strict = make_policy("sweep")
    carry_on = make_policy("sweep", PolicyConfig("sweep", carry_on=True))
    strict.reset(env)
    carry_on.reset(env)
    assert strict(env).tolist() == [3, 3]  # both back left, to (1, 0) first
    # order 2 is within one spacing (3) of the next cell (order 0): on to (1, 3), right; order
    # 3 is not: back to (1, 0) (only a short skip is let go: an approach path that crosses
    # the lane further on must not skip what comes before)
    assert carry_on(env).tolist() == [2, 3]


def test_replanning_sweep_takes_the_pattern_with_the_shortest_tour_left():
    # 7×7, all free, lane 1 known free already; the drone at (2, 0). The start pose picks
    # pattern 0 (its first cell (1, 0) is nearest), whose lane 4 runs from (4, 6): 8 steps
    # away. Replanning takes pattern 1 instead (lane 1 the other way, so lane 4 from (4, 0):
    # 2 steps, the same tour after it).
    env = free_env(7, [[2, 0], [0, 0]])
    lo = torch.zeros(2, 7, 7)
    lo[0, 1, :] = -math.inf
    set_belief(env, lo)
    sweep = make_policy("sweep_replan")
    sweep.reset(env)
    ok = torch.ones(2, 7, 7, dtype=torch.bool)
    target, left = sweep.replanned(env, ok)
    # drone 1, nothing known, at (0, 0): patterns 0 and 4 tie (1 + 23 steps), the lowest wins
    assert target.tolist() == [4 * 7 + 0, 1 * 7 + 0] and left.all()
    assert sweep(env).tolist() == [0, 0]  # down, both


def test_expected_drop_matches_one_reading_and_brute_force():
    lo = torch.tensor([0.0, L, -2 * L, 0.7, math.inf, -math.inf], dtype=torch.float64)
    p = belief.logodds_to_prob(lo)
    one = expected_drop(lo, 1, L, 0.8, p)
    assert torch.allclose(one, expected_cell_gain(lo, L, 0.8))
    for k in (2, 3):
        for p_true in (0.1, 0.5):
            want = []
            for l0 in lo.tolist():
                if math.isinf(l0):
                    want.append(0.0)
                    continue
                after = 0.0
                for occupied, prob_state in ((True, p_true), (False, 1 - p_true)):
                    for readings in itertools.product((0, 1), repeat=k):  # 1: says occupied
                        right = [r == occupied for r in readings]
                        prob = prob_state * math.prod(0.8 if x else 0.2 for x in right)
                        lk = l0 + sum(L if r else -L for r in readings)
                        after += prob * belief.entropy_from_logodds(torch.tensor(lk)).item()
                want.append(belief.entropy_from_logodds(torch.tensor(l0)).item() - after)
            got = expected_drop(lo, k, L, 0.8, torch.full_like(lo, p_true))
            assert torch.allclose(got, torch.tensor(want, dtype=torch.float64)), (k, p_true)


def test_horizon_score_of_a_two_step_case_by_hand():
    # 5×5, all free and unknown but the drone's cell; the drone at the centre.
    env = free_env(5, [[2, 2]])
    lo = torch.zeros(1, 5, 5)
    lo[0, 2, 2] = -math.inf
    set_belief(env, lo)
    planner = Horizon(horizon=2, distance_cost=0.1)
    planner.reset(env)
    scores = planner.scores(env)[0]
    sequences = move_sequences(2).tolist()
    assert len(sequences) == 4 * 3 and [1, 0] not in sequences  # no move straight back
    # (down, down): lands on (3,2), (4,2): 2 ln 2. Reads: (2,1), (2,3) once; (3,1), (3,3),
    # (4,1), (4,3) twice; row 5 is off the map. The prior makes a reading "occupied" w.p.
    # 0.1·0.8 + 0.9·0.2. The end (4,2) is itself unexplored: terminal 0.
    h1 = 0.8 * math.log(1 / 0.8) + 0.2 * math.log(1 / 0.2)  # H after one reading
    d1 = math.log(2) - h1
    p16 = 16 / 17
    h2 = p16 * math.log(1 / p16) + (1 - p16) * math.log(1 / (1 - p16))
    both_ways = 0.1 * 2 * 0.8 * 0.2 + 0.9 * 2 * 0.2 * 0.8  # one reading each way: back to 0
    d2 = math.log(2) - (both_ways * math.log(2) + (1 - both_ways) * h2)
    want = 2 * math.log(2) + 2 * d1 + 4 * d2
    assert scores[sequences.index([0, 0])].item() == pytest.approx(want, rel=1e-6)
    assert read_drops(EnvConfig(), 2)[1:] == pytest.approx([d1, d2])
    # by symmetry every straight pair scores the same; the tie goes to the lowest action
    for pair in ([1, 1], [2, 2], [3, 3]):
        assert scores[sequences.index(pair)].item() == pytest.approx(want, rel=1e-6)
    assert planner(env).tolist() == [0]


@pytest.mark.parametrize(
    "name", ["frontier", "sweep", "horizon", "oracle_sweep", "sweep_replan", "oracle_sweep_replan"]
)
def test_stateful_planners_give_the_same_returns_whatever_the_batch(name):
    cfg = EnvConfig(size=10, episode_length=60)
    one = evaluate(make_policy(name), cfg, episodes=12, batch_size=12)
    chunks = evaluate(make_policy(name), cfg, episodes=12, batch_size=5)
    assert one["returns"] == chunks["returns"]


@pytest.mark.slow
def test_planners_beat_the_first_frontier_and_the_oracle_beats_them():
    cfg = EnvConfig(size=12, episode_length=80)
    means = {
        name: evaluate(make_policy(name), cfg, episodes=30, batch_size=30)["mean"]
        for name in ("frontier_classic", "frontier", "sweep", "horizon", "oracle_sweep")
    }
    for name in ("frontier", "sweep", "horizon"):
        assert means[name] > means["frontier_classic"], means
    assert means["oracle_sweep"] > means["sweep"], means


def test_single_drone_planners_refuse_what_they_do_not_plan_for():
    for name in ("sweep_replan", "horizon"):  # a sweep splits its lanes instead
        env = MappingEnv(EnvConfig(size=6, num_agents=2), 2)
        env.reset(seed=0)
        with pytest.raises(ValueError, match="num_agents=2"):
            make_policy(name).reset(env)  # type: ignore[attr-defined]
    with pytest.raises(ConfigError, match="policy.horizon"):
        PolicyConfig(name="horizon", horizon=9)
    with pytest.raises(ConfigError, match="policy.utility"):
        PolicyConfig(name="frontier", utility="far")


def test_the_first_frontier_rule_on_hand_built_beliefs():
    cfg = EnvConfig(size=5, episode_length=10)
    env = MappingEnv(cfg, 3)
    env.reset(
        seed=0,
        maps=torch.zeros(3, 5, 5, dtype=torch.bool),
        poses=torch.tensor([[0, 0], [0, 0], [2, 2]]),
    )
    lo = torch.full((3, 5, 5), -math.inf)
    lo[0, 0, 3] = 0.0  # uncertain to the right: go right
    lo[1, 0, 1] = math.inf  # wall to the right ...
    lo[1, 0, 2] = 0.0  # ... of the uncertain cell: around it, down first
    lo[2, 4, 2] = 0.0  # below
    set_belief(env, lo)
    dist = frontier_distance(env.belief_logodds)
    assert dist[0, 0, 0] == 3 and dist[0, 0, 3] == 0 and dist[0, 0, 2] == 1
    assert dist[1, 0, 0] == 4 and math.isinf(dist[1, 0, 1])  # (0,0)→(1,0)→(1,1)→(1,2)→(0,2)
    assert frontier(env).tolist() == [2, 0, 0]
    set_belief(env, torch.full((3, 5, 5), -math.inf))  # nothing left: action 0
    assert torch.isinf(frontier_distance(env.belief_logodds)).all()
    assert frontier(env).tolist() == [0, 0, 0]


def test_a_configured_planner_has_its_own_cached_evaluation(tmp_path):
    from rl_mapping.run.cache import baseline_run

    cfg = EnvConfig(size=8, episode_length=30)
    strict = baseline_run("sweep", "cpu", tmp_path, 4, cfg)
    carry_on = baseline_run("sweep", "cpu", tmp_path, 4, cfg, PolicyConfig("sweep", carry_on=True))
    assert len(list((tmp_path / "baselines").glob("sweep-4-*.json"))) == 2
    want = evaluate(make_policy("sweep", PolicyConfig("sweep", carry_on=True)), cfg, 4)
    assert carry_on["returns"] == want["returns"]
    assert baseline_run("sweep", "cpu", tmp_path, 4, cfg)["returns"] == strict["returns"]


def test_policy_mistakes_replace_that_share_of_moves_by_random_ones():
    from rl_mapping.policies.baselines import random as uniform

    env_cfg = EnvConfig(size=9, episode_length=30)
    sweep = make_policy("sweep", PolicyConfig(name="sweep"))
    assert isinstance(sweep, Sweep)  # share 0: the planner itself, unwrapped
    # every move a mistake: the uniform policy, draw for draw (the same stream)
    always = make_policy("sweep", PolicyConfig(name="sweep", mistakes=1.0))
    assert evaluate(always, env_cfg, 8)["returns"] == evaluate(uniform, env_cfg, 8)["returns"]
    # some: each mistaken move is where u < share, the others are the sweep's own
    env = MappingEnv(env_cfg, 64)
    env.reset(3)
    some = make_policy("sweep", PolicyConfig(name="sweep", mistakes=0.3))
    some.reset(env)
    plain = Sweep()
    plain.reset(env)
    u = env.action_noise()
    planned, made = plain(env), some(env)
    wrong = u < 0.3
    assert torch.equal(made[~wrong], planned[~wrong])
    assert torch.equal(made[wrong], (u[wrong] / 0.3 * 4).long().clamp(max=3))
    assert 0 < int(wrong.sum()) < 64
    # the draws belong to each episode: the same returns in batches of 8 as of 16
    mixed = PolicyConfig(name="sweep", mistakes=0.2)
    one = evaluate(make_policy("sweep", mixed), env_cfg, 16, batch_size=16)["returns"]
    two = evaluate(make_policy("sweep", mixed), env_cfg, 16, batch_size=8)["returns"]
    assert one == two


@pytest.mark.parametrize("value", [-0.1, 1.5])
def test_policy_mistakes_outside_zero_to_one_name_the_key(value):
    with pytest.raises(ConfigError, match=r"policy\.mistakes"):
        PolicyConfig(name="sweep", mistakes=value)


def test_carry_on_with_a_sweep_that_keeps_no_pointer_is_refused():
    with pytest.raises(ConfigError, match=r"policy\.carry_on.*sweep or oracle_sweep"):
        PolicyConfig(name="sweep_replan", carry_on=True)
    assert PolicyConfig(name="oracle_sweep", carry_on=True).carry_on


def test_move_scores_are_each_first_moves_best_sequence_below_the_best():
    # 5×5 unknown but the drone's cell, the drone one row below the top edge, a known
    # building to its right (as if a move there had failed).
    env = free_env(5, [[1, 2]], walls=[(0, 1, 3)])
    lo = torch.zeros(1, 5, 5)
    lo[0, 1, 2], lo[0, 1, 3] = -math.inf, math.inf
    set_belief(env, lo)
    planner = Horizon(horizon=2, distance_cost=0.1)
    planner.reset(env)
    scores = planner.scores(env)[0].double()
    firsts = move_sequences(2)[:, 0]
    best = torch.stack([scores[firsts == a].max() for a in range(4)])  # the slow reference
    want = (best - best.max()).clamp(min=SCORE_FLOOR).float()
    got = planner.move_scores(env)[0]
    assert torch.equal(got, want)
    # left, away from the building (down's reads take in the known cell): the best
    assert got.max() == 0 and got.argmax().item() == 3
    assert got[2] == SCORE_FLOOR  # right: into the building, floored (FAILED_MOVE_COST)
    # up reads a row of the border (known occupied, no gain): below down
    assert got[1] < got[0] < 0
