"""The range sensor with a heading (env.sensor=range): fans, rays and occlusion by hand, and
the env against a slow per-cell reference."""

import math

import pytest
import torch

from rl_mapping.config import ConfigError, EnvConfig
from rl_mapping.env.mapping_env import MappingEnv
from rl_mapping.env.sensors import NUM_HEADINGS, RangeSensor, fan, line_of_sight
from rl_mapping.policies.evaluation import evaluate
from rl_mapping.policies.registry import make_policy

L4 = math.log(4.0)


def corridor_env(accuracy=1.0, heading_before=11):
    """A 7×7 map, one building at (3, 4); the drone at (3, 1), turned to face east."""
    cfg = EnvConfig(
        size=7, sensor="range", num_actions=6, sensor_range=4, sensor_fov=90.0,
        sensor_accuracy=accuracy, episode_length=5,
    )  # fmt: skip
    env = MappingEnv(cfg, 1)
    maps = torch.zeros(1, 7, 7, dtype=torch.bool)
    maps[0, 3, 4] = True
    env.reset(seed=0, maps=maps, poses=torch.tensor([[3, 1]]))
    env.heading[:] = heading_before
    return env


def reference_step(occupied, logodds, pose, heading, action, noise, sensor, accuracy):
    """One step of the range-sensor env on plain Python lists (one drone, float64)."""
    n = len(occupied)
    moves = ((1, 0), (-1, 0), (0, 1), (0, -1), (0, 0), (0, 0))
    r, c = pose[0] + moves[action][0], pose[1] + moves[action][1]
    if 0 <= r < n and 0 <= c < n and not occupied[r][c]:
        pose = (r, c)
    heading = (heading + (0, 0, 0, 0, 1, -1)[action]) % NUM_HEADINGS
    step = math.log(accuracy / (1 - accuracy))
    cells = fan(sensor.max_range, sensor.fov, heading)
    for k, (dr, dc) in enumerate(cells):
        r, c = pose[0] + dr, pose[1] + dc
        if not (0 <= r < n and 0 <= c < n):
            continue
        blocked = False
        for br, bc in line_of_sight(dr, dc):  # walk the ray from the drone
            rr, cc = pose[0] + br, pose[1] + bc
            if not (0 <= rr < n and 0 <= cc < n) or occupied[rr][cc]:
                blocked = True
        if blocked or math.isinf(logodds[r][c]):
            continue
        right = noise[k] < accuracy
        logodds[r][c] += step if (occupied[r][c] == right) else -step
    logodds[pose[0]][pose[1]] = -math.inf
    return pose, heading


def test_fan_by_hand():
    # East (heading 0), range 2, 90°: every cell centre within 2 and within 45° of +col
    # ((±1, 2) lie at √5 > 2).
    assert fan(2, 90.0, 0) == [(0, 0), (0, 1), (-1, 1), (1, 1), (0, 2)]
    # North (heading 3, 90° counter-clockwise): rows decrease.
    assert fan(2, 90.0, 3) == [(0, 0), (-1, 0), (-1, -1), (-1, 1), (-2, 0)]
    # Heading 1 (30°), range 3, 60°: bearings 0° to 60° ((-2, 1) is at 63.4°, (-1, 3) at √10).
    assert fan(3, 60.0, 1) == [(0, 0), (0, 1), (-1, 1), (0, 2), (-1, 2), (-2, 2), (0, 3)]
    # A 360° fan of range 1: the 4-neighbourhood (diagonals lie at √2 > 1).
    assert sorted(fan(1, 360.0, 0)) == [(-1, 0), (0, -1), (0, 0), (0, 1), (1, 0)]


def test_line_of_sight_by_hand():
    assert line_of_sight(0, 1) == []  # a neighbour is always in sight
    assert line_of_sight(0, 3) == [(0, 1), (0, 2)]
    assert line_of_sight(-3, 0) == [(-1, 0), (-2, 0)]
    assert sorted(line_of_sight(1, 2)) == [(0, 1), (1, 1)]
    # Through cell corners: both cells beside the corner count (no sight through a diagonal gap).
    assert sorted(line_of_sight(2, 2)) == [(0, 1), (1, 0), (1, 1), (1, 2), (2, 1)]


def test_tables_are_padded_with_the_own_cell():
    sensor = RangeSensor(max_range=3, fov=90.0)
    assert sensor.offsets.shape[0] == NUM_HEADINGS and sensor.reach == 3
    for h in range(NUM_HEADINGS):
        cells = fan(3, 90.0, h)
        assert int(sensor.valid[h].sum()) == len(cells)
        assert sensor.offsets[h, : len(cells)].tolist() == [list(c) for c in cells]
        assert (sensor.offsets[h, len(cells) :] == 0).all()  # padding: (0, 0)


def test_a_ray_stops_at_the_first_building():
    env = corridor_env()
    env.step(torch.tensor([4]))  # turn left: 11 → 0, east
    assert env.heading.tolist() == [0] and env.pose.tolist() == [[3, 1]]
    l = env.belief_logodds[0]
    assert l[3, 1] == -math.inf  # own cell
    assert l[3, 2] == -math.inf and l[3, 3] == -math.inf  # free before the hit
    assert l[3, 4] == math.inf  # the hit
    assert l[3, 5] == 0.0  # behind it: not read (range 4 would reach it)
    assert l[2, 4] == -math.inf and l[4, 4] == -math.inf  # rays beside the building go on
    assert l[3, 0] == 0.0 and l[1, 1] == 0.0  # behind the drone, and outside the 90° fan
    seen = int(torch.isinf(l).sum())
    assert env.coverage().item() == pytest.approx(seen / 49)


def test_noisy_readings_move_seen_cells_by_log4_and_leave_hidden_ones():
    env = corridor_env(accuracy=0.8)
    noise = env.sensor_noise[0, 0, 0]  # this step's draws, one per fan cell
    env.step(torch.tensor([4]))
    l = env.belief_logodds[0]
    offsets = env.sensor.offsets[0].tolist()
    for k, (dr, dc) in enumerate(offsets[: int(env.sensor.valid[0].sum())]):
        r, c = 3 + dr, 1 + dc
        if not (0 <= r < 7 and 0 <= c < 7) or (dr, dc) == (0, 0):
            continue
        hidden = (r, c) == (3, 5) or (r, c) == (3, 6)  # behind the building
        if hidden:
            assert l[r, c] == 0.0
        else:
            right = bool(noise[k] < 0.8)
            says_occupied = ((r, c) == (3, 4)) == right
            assert l[r, c].item() == pytest.approx(L4 if says_occupied else -L4)


@pytest.mark.parametrize("prior", [0.1, 0.3])
def test_matches_a_slow_reference_step_by_step(prior):
    cfg = EnvConfig(
        size=9, prior=prior, sensor="range", num_actions=6, sensor_range=3, sensor_fov=120.0,
        episode_length=60,
    )  # fmt: skip
    env = MappingEnv(cfg, 3)
    env.reset(seed=5)
    actions = torch.randint(6, (60, 3), generator=torch.Generator().manual_seed(2))
    state = [
        (env.maps[b].tolist(), [[0.0] * 9 for _ in range(9)], tuple(env.pose[b].tolist()),
         int(env.heading[b]))
        for b in range(3)
    ]  # fmt: skip
    for t in range(60):
        noise = env.sensor_noise[:, t, 0].tolist()
        env.step(actions[t])
        for b, (occupied, logodds, pose, heading) in enumerate(state):
            pose, heading = reference_step(
                occupied, logodds, pose, heading, int(actions[t, b]), noise[b], env.sensor, 0.8
            )
            state[b] = (occupied, logodds, pose, heading)
            assert env.pose[b].tolist() == list(pose) and int(env.heading[b]) == heading
            expected = torch.tensor(logodds, dtype=torch.float64)
            assert torch.allclose(env.belief_logodds[b].double(), expected, atol=1e-5)


def test_returns_sum_to_entropy_drop_with_padded_fans():
    cfg = EnvConfig(size=12, sensor="range", num_actions=6, episode_length=100)
    env = MappingEnv(cfg, 8)
    env.reset(seed=1)
    h0, total = env.total_entropy(), torch.zeros(8)
    for _ in range(100):
        reward, _ = env.step((env.action_noise() * 6).long())
        total += reward
    assert torch.allclose(total, h0 - env.total_entropy(), atol=1e-3)


def test_footprint_channel_shows_the_heading():
    env = corridor_env()
    env.step(torch.tensor([4]))  # heading 0: east
    obs = env.observe()
    assert obs.shape == (1, 3, 13, 13)
    footprint = {(6 + dr, 6 + dc) for dr, dc in fan(4, 90.0, 0)}
    on = {tuple(rc) for rc in (obs[0, 2] == 1.0).nonzero().tolist()}
    assert on == footprint and bool(((obs[0, 2] == 1.0) | (obs[0, 2] == -1.0)).all())


def test_range_sensor_needs_the_turn_actions():
    with pytest.raises(ConfigError, match=r"env\.num_actions=4.*6 with env\.sensor=range"):
        EnvConfig(sensor="range")
    with pytest.raises(ConfigError, match=r"env\.sensor_fov"):
        EnvConfig(sensor="range", num_actions=6, sensor_fov=0.0)
    with pytest.raises(ConfigError, match=r"env\.sensor_range"):
        EnvConfig(sensor="range", num_actions=6, sensor_range=0)


@pytest.mark.slow
def test_baselines_with_the_range_sensor_beat_random():
    cfg = EnvConfig(size=12, sensor="range", num_actions=6, episode_length=100)
    returns = {
        name: evaluate(make_policy(name), cfg, episodes=40, batch_size=40)["mean"]
        for name in ("myopic", "frontier", "random")
    }
    assert returns["myopic"] > returns["random"] and returns["frontier"] > returns["random"]
    with pytest.raises(ValueError, match="infogain needs env.sensor=local"):
        evaluate(make_policy("infogain"), cfg, episodes=2, batch_size=2)


def test_a_reach_beyond_the_map_fits():
    cfg = EnvConfig(size=4, sensor="range", num_actions=6, sensor_range=6, episode_length=20)
    env = MappingEnv(cfg, 2)
    env.reset(seed=0)
    for _ in range(20):
        env.step((env.action_noise() * 6).long())
        obs = env.observe()
    assert obs.shape == (2, 3, 7, 7) and not torch.isnan(obs).any()


def test_the_range_sensors_reach_is_bounded():
    with pytest.raises(ConfigError, match="env.sensor_range"):
        EnvConfig(size=30, sensor="range", num_actions=6, sensor_range=50)
    EnvConfig(size=30, sensor="range", num_actions=6, sensor_range=32)
