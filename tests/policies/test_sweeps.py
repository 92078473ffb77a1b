"""rl_mapping/policies/planners.py: the fan sensor's sweep, tuned lane spacings, the maze
prior in the planners and several drones' assigned targets, on cases worked by hand."""

import math

import pytest
import torch

from rl_mapping.config import EnvConfig
from rl_mapping.env.mapping_env import MappingEnv
from rl_mapping.policies.planners import (
    SETTLED_LOGIT,
    Frontier,
    assigned_moves,
    passable,
    prior_logit,
)
from rl_mapping.policies.sweeps import (
    Sweep,
    fan_lanes,
    fan_sweep_patterns,
    lanes,
    sweep_lanes,
    sweep_patterns,
    turn_steps,
    turn_towards,
)


def test_fan_lanes_by_hand():
    assert fan_lanes(25, 6) == ([0, 6, 12, 18, 24], [21, 15, 9, 3])
    assert fan_lanes(25, 5) == ([0, 5, 10, 15, 20], [22, 17, 12, 7, 2])
    assert fan_lanes(10, 4) == ([0, 4, 8], [6, 2])  # 8 + 2 = 10 is off the map


def test_fan_patterns_face_the_unswept_side():
    assert fan_lanes(7, 4) == ([0, 4], [6, 2])
    cells, headings = fan_sweep_patterns(7, 4)
    assert cells.shape == headings.shape == (8, 4 * 7)
    # pattern 0 (rows, from the top, first lane left to right): row 0 → facing south (9)
    assert cells[0, :7].tolist() == list(range(7))
    assert headings[0, :14].tolist() == [9] * 14
    assert cells[0, 7:14].tolist() == [4 * 7 + c for c in reversed(range(7))]
    assert headings[0, 14:].tolist() == [3] * 14  # back up on rows 6 and 2, facing north
    assert cells[0, 14:21].tolist() == [6 * 7 + c for c in range(7)]
    assert cells[0, 21:].tolist() == [2 * 7 + c for c in reversed(range(7))]
    # mirrored (from the bottom): row 6 first, facing north; transposed: columns, east/west
    assert cells[2, 0].item() == 6 * 7 and headings[2, 0].item() == 3
    assert cells[4, :7].tolist() == [r * 7 for r in range(7)] and headings[4, 0].item() == 0
    for p in range(8):  # every pattern visits each lane cell once
        assert len(set(cells[p].tolist())) == cells.shape[1]


def test_turns_go_the_short_way():
    heading = torch.tensor([0, 0, 0, 9, 3])
    wanted = torch.tensor([3, 9, 6, 0, 3])
    assert turn_steps(heading, wanted).tolist() == [3, 3, 6, 3, 0]
    assert turn_towards(heading, wanted)[:4].tolist() == [4, 5, 4, 4]  # 4: +30°, 5: −30°


def test_lane_spacing_of_the_local_sweep():
    assert torch.equal(sweep_lanes(25, 1, 3), sweep_patterns(25, 1))  # the default, bit for bit
    assert lanes(25, 1, 4) == [1, 5, 9, 13, 17, 21, 24]


def range_env(poses, headings, maps=None, size=12, length=40):
    cfg = EnvConfig(size=size, sensor="range", num_actions=6, episode_length=length)
    env = MappingEnv(cfg, len(poses))
    if maps is None:
        maps = torch.zeros(len(poses), size, size, dtype=torch.bool)
    env.reset(seed=0, maps=maps, poses=torch.tensor(poses))
    env.heading = torch.tensor(headings)
    return env


def first_pattern_of(env):
    sweep = Sweep(lane_spacing=6)
    sweep.reset(env)
    return sweep.pattern.item()


def test_the_range_sweep_turns_to_its_lane_heading_then_runs_the_lane():
    # at the corner facing west: pattern 0 (row 0, facing south: 3 turns) is nearer than
    # pattern 4 (column 0, facing east: 6 turns); facing east it would take pattern 4
    assert first_pattern_of(range_env([[0, 0]], [0])) == 4
    env = range_env([[0, 0]], [6])
    sweep = Sweep(lane_spacing=6)
    sweep.reset(env)
    assert sweep.pattern.item() == 0
    actions = []
    for _ in range(6):
        a = sweep(env)
        actions.append(a.item())
        env.step(a)
    assert actions == [4, 4, 4, 2, 2, 2]  # three left turns to south, then along row 0
    assert env.heading.item() == 9 and env.pose.tolist() == [[0, 3]]


@pytest.mark.slow  # whole episodes on several maps: a planner's standing, not its mechanics
def test_the_range_sweep_gains_on_the_frontier_and_the_oracle_on_both():
    from rl_mapping.policies.evaluation import evaluate

    cfg = EnvConfig(sensor="range", num_actions=6)
    sweep = evaluate(Sweep(carry_on=True, lane_spacing=5), cfg, 12, seed=7, progress=False)
    front = evaluate(Frontier(), cfg, 12, seed=7, progress=False)
    oracle = evaluate(Sweep(True, True, lane_spacing=5), cfg, 12, seed=7, progress=False)
    assert sweep["mean"] > front["mean"] + 40  # ~376 against ~283 on 200 validation maps
    assert oracle["mean"] >= sweep["mean"]


def test_planners_read_the_maze_lattice_not_the_true_maze():
    cfg = EnvConfig(size=5, map="prims")
    logit = prior_logit(cfg)
    assert isinstance(logit, torch.Tensor) and logit.shape == (5, 5)
    assert logit[0, 0] == -SETTLED_LOGIT and logit[1, 1] == SETTLED_LOGIT
    assert abs(logit[0, 1].item() - math.log(0.5)) < 1e-9  # p = 1/3: log((1/3) / (2/3))
    # a lattice wall is impassable before any reading; a room is passable even after one
    # "occupied" reading (+1.39) and the own cell (−inf) stays finite-safe
    lo = torch.zeros(5, 5)
    lo[0, 2] = math.log(4)
    lo[0, 0] = -math.inf
    ok = passable(lo, logit, torch.zeros(5, 5, dtype=torch.bool))
    assert not ok[1, 1] and ok[0, 2] and ok[0, 0] and ok[0, 1]
    assert not torch.isnan(lo + logit).any()


def test_two_drones_do_not_chase_the_same_ground():
    # both drones at (4, 4) of a free 9×9 map; worth: 5 at (4, 7), 4 at (4, 6), 3 at (4, 1)
    size = 9
    env = MappingEnv(EnvConfig(size=size, num_agents=2, episode_length=30), 1)
    maps = torch.zeros(1, size, size, dtype=torch.bool)
    env.reset(seed=0, maps=maps, poses=torch.tensor([[4, 4], [4, 4]]))
    value = torch.zeros(1, size, size, dtype=torch.float64)
    value[0, 4, 7], value[0, 4, 6], value[0, 4, 1] = 5.0, 4.0, 3.0
    ok = torch.ones(1, size, size, dtype=torch.bool)
    # drone 0 takes (4, 7) (right: 2); with claim 0 drone 1 takes the next best, (4, 6), also
    # right; with claim 2 that cell is within 2 of a taken target: it goes left (3)
    assert assigned_moves(env, ok, value, 0.1, 0).tolist() == [2, 2]
    assert assigned_moves(env, ok, value, 0.1, 2).tolist() == [2, 3]


def test_two_drones_split_the_lanes_into_bands_nearest_first():
    from rl_mapping.policies.sweeps import team_lanes

    size = 7  # local lanes: rows 1, 4, 6 (and mirrored 5, 2, 0); bands of ⌈7/2⌉ = 4 rows
    patterns = sweep_patterns(size, 1)
    # drone 0 at the bottom-left corner, drone 1 at the top-left: each takes the band it is in
    pose = torch.tensor([[6, 0], [0, 0]])
    cells = team_lanes(patterns, pose, size, 2)
    assert cells.shape[0] == 2
    rows0, rows1 = set((cells[0] // size).tolist()), set((cells[1] // size).tolist())
    assert max(rows1) < 4 <= min(rows0)  # drone 1 the top band, drone 0 the bottom one
    # drone 1 starts on lane row 1 (top-down); drone 0 on lane row 5, the mirrored lanes'
    # first (1 step away, where the top-down band's row 4 is 2)
    assert cells[1, 0].item() == 1 * size + 0 and cells[0, 0].item() == 5 * size + 0
    # the bands cover every lane cell of the chosen direction between them
    pattern_cells = {c for p in (0, 2) for c in patterns[p].tolist()}
    assert set(cells.flatten().tolist()) <= pattern_cells


@pytest.mark.slow  # whole episodes on several maps: a planner's standing, not its mechanics
def test_a_team_sweep_beats_its_drones_alone():
    from rl_mapping.policies.evaluation import evaluate

    team = evaluate(Sweep(carry_on=True), EnvConfig(num_agents=2), 8, seed=5, progress=False)
    nearest = evaluate(Frontier(utility="nearest"), EnvConfig(num_agents=2), 8, seed=5)
    assert team["mean"] > nearest["mean"] + 10  # ~416 against ~392 on 200 validation maps


def test_in_lanes_says_which_drones_still_have_lane_cells_left():
    # a 6×6 team sweep, one row per drone: every drone on its lanes at the start, none by the
    # end (a 6×6 map's lanes take far fewer than 40 steps)
    env = MappingEnv(EnvConfig(size=6, episode_length=40, num_agents=2), 3)
    env.reset(seed=5)
    sweep = Sweep(lane_spacing=2)
    sweep.reset(env)
    phases = []
    for _ in range(40):
        env.step(sweep(env))
        phases.append(sweep.in_lanes.clone())
    assert phases[0].shape == (6,) and phases[0].all() and not phases[-1].any()


def fan_sweep(size: int, length: int, envs: int, seed: int, **options) -> tuple:
    """A range-sensor env of `envs` maps of `seed` and a sweep of `options` reset in it."""
    cfg = EnvConfig(size=size, episode_length=length, sensor="range", num_actions=6)
    env = MappingEnv(cfg, envs)
    env.reset(seed=seed)
    sweep = Sweep(**options)
    sweep.reset(env)
    return env, sweep


def test_in_first_pass_holds_on_a_fan_sweeps_first_pass_of_lanes_only():
    # a 10×10 fan sweep at lanes 4: down on rows 0, 4, 8, back on 6, 2 (fan_lanes), so its
    # first pass is the first 3 · 10 lane cells; on the way back it is on its lanes, not on
    # its first pass; a lane-less drone is on neither
    env, sweep = fan_sweep(10, 150, 3, 4, carry_on=True, lane_spacing=4)
    assert sweep.first_pass_cells == 30
    first, lanes = [], []
    for _ in range(env.episode_length):
        env.step(sweep(env))
        first.append(sweep.in_first_pass.clone())
        lanes.append(sweep.in_lanes.clone())
        assert torch.equal(sweep.in_first_pass, sweep.in_lanes & (sweep.next < 30))
    first, lanes = torch.stack(first), torch.stack(lanes)
    assert first[0].all() and (lanes & ~first).any() and not (first & ~lanes).any()
    assert not first[-1].any()


def test_a_local_sensors_sweep_has_one_pass_its_lanes():
    env = MappingEnv(EnvConfig(size=6, episode_length=40), 2)
    env.reset(seed=5)
    sweep = Sweep()
    sweep.reset(env)
    for _ in range(40):
        env.step(sweep(env))
        assert torch.equal(sweep.in_first_pass, sweep.in_lanes)


def slow_lane_view(env: MappingEnv, sweep: Sweep) -> torch.Tensor:
    """The nats in each lane cell's view, cell by cell: the sensor's offsets at the lane's
    heading, those on the map."""
    sensor, N = env.sensor, env.size
    entropy = env.cell_entropy
    view = torch.zeros(sweep.lane_cells.shape)
    for b in range(len(view)):
        for m, cell in enumerate(sweep.lane_cells[b].tolist()):
            h = int(sweep.lane_headings[b, m]) if sweep.headings is not None else 0
            for k in range(sensor.offsets.shape[1]):
                r, c = (
                    cell // N + int(sensor.offsets[h, k, 0]),
                    cell % N + int(sensor.offsets[h, k, 1]),
                )
                if sensor.valid[h, k] and 0 <= r < N and 0 <= c < N:
                    view[b, m] += float(entropy[b, r, c])
    return view


@pytest.mark.parametrize("sensor", ["range", "local"])
def test_a_lane_cells_view_sums_the_cells_its_sensor_covers_there(sensor):
    turning = sensor == "range"
    cfg = EnvConfig(size=9, episode_length=30, sensor=sensor, num_actions=6 if turning else 4)
    env = MappingEnv(cfg, 2)
    env.reset(seed=3)
    sweep = Sweep(carry_on=True, lane_spacing=3, skip_nats=0.5)
    sweep.reset(env)
    for _ in range(12):  # a belief read in places, so the views differ
        env.step(sweep(env))
    assert torch.allclose(sweep.lane_view(env), slow_lane_view(env, sweep), atol=1e-5)


def test_a_sweep_skips_the_lane_cells_with_too_little_in_view():
    # nothing is worth 1e9 nats: no lane cell is worth a visit, so it hands over at once; at
    # skip 0 it is the sweep, move for move
    env, sweep = fan_sweep(9, 20, 2, 3, carry_on=True, skip_nats=1e9)
    cfg = env.cfg
    sweep(env)
    assert not sweep.in_lanes.any()
    from rl_mapping.policies.evaluation import evaluate

    plain = evaluate(Sweep(carry_on=True), cfg, 3, seed=2, progress=False)
    at_zero = evaluate(Sweep(carry_on=True, skip_nats=0.0), cfg, 3, seed=2, progress=False)
    assert at_zero["returns"] == plain["returns"]
    with pytest.raises(ValueError, match="skip_nats"):
        Sweep(replan=True, skip_nats=1.0)
