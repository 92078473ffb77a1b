import math

import pytest
import torch

from rl_mapping.config import ConfigError, EnvConfig
from rl_mapping.env import belief
from rl_mapping.env.mapping_env import MappingEnv
from rl_mapping.env.sensors import LocalSensor
from tests.reference import ReferenceEnv, prob


def random_actions(steps: int, batch: int, num_actions: int = 4, seed: int = 0) -> torch.Tensor:
    return torch.randint(num_actions, (steps, batch), generator=torch.Generator().manual_seed(seed))


@pytest.mark.parametrize(
    "cfg",
    [
        EnvConfig(size=7, episode_length=80),
        EnvConfig(size=25, episode_length=40, prior=0.3),
        EnvConfig(size=6, episode_length=50, num_actions=6, sensor_radius=2),
        EnvConfig(size=5, episode_length=30, sensor_accuracy=1.0),
    ],
    ids=["small", "paper-size", "6-actions-radius-2", "perfect-sensor"],
)
def test_matches_reference_env_step_by_step(cfg):
    batch = 4
    env = MappingEnv(cfg, batch)
    env.reset(seed=3)
    refs = [
        ReferenceEnv(
            env.maps[b].tolist(),
            tuple(env.pose[b].tolist()),
            cfg.sensor_accuracy,
            cfg.sensor_radius,
        )
        for b in range(batch)
    ]
    actions = random_actions(cfg.episode_length, batch, cfg.num_actions)
    for t in range(cfg.episode_length):
        noise = env.sensor_noise[:, t, 0].tolist()  # drone 0 (the only one)
        reward, done = env.step(actions[t])
        for b, ref in enumerate(refs):
            ref_reward = ref.step(int(actions[t, b]), noise[b])
            assert tuple(env.pose[b].tolist()) == ref.pose
            assert reward[b].item() == pytest.approx(ref_reward, abs=2e-4)
            ref_belief = torch.tensor([[prob(v) for v in row] for row in ref.logodds])
            assert torch.allclose(env.belief[b].double(), ref_belief.double(), atol=1e-6)
        assert bool(done.all()) == (t == cfg.episode_length - 1)


def test_returns_sum_to_entropy_drop():
    cfg = EnvConfig(episode_length=300)
    env = MappingEnv(cfg, 16)
    env.reset(seed=1)
    h0 = env.total_entropy()
    assert torch.allclose(h0, torch.full((16,), 25 * 25 * math.log(2)))
    total = torch.zeros(16, dtype=torch.float64)
    for a in random_actions(300, 16):
        reward, _ = env.step(a)
        total += reward.double()
    assert torch.allclose(total, (h0 - env.total_entropy()).double(), atol=1e-3)
    assert (total <= 25 * 25 * math.log(2)).all()


def test_robot_stays_on_free_cells_inside_the_grid_and_own_cell_known_free():
    cfg = EnvConfig(size=10, prior=0.3, episode_length=200, num_actions=6)
    env = MappingEnv(cfg, 32)
    env.reset(seed=5)
    rows = torch.arange(32)
    for a in random_actions(200, 32, 6):
        before = env.pose.clone()
        env.step(a)
        pose = env.pose
        assert ((pose >= 0) & (pose < 10)).all()
        assert not env.maps[rows, pose[:, 0], pose[:, 1]].any()
        assert ((pose - before).abs().sum(1) <= 1).all()
        assert (env.belief[rows, pose[:, 0], pose[:, 1]] == 0).all()
        assert (env.cell_entropy[rows, pose[:, 0], pose[:, 1]] == 0).all()


def test_blocked_move_keeps_pose_and_still_reads():
    maps = torch.zeros(1, 3, 3, dtype=torch.bool)
    maps[0, 1, 0] = True  # building below the robot at (0, 0)
    env = MappingEnv(EnvConfig(size=3, episode_length=5), 1)
    env.reset(seed=0, maps=maps, poses=torch.tensor([[0, 0]]))
    reward, _ = env.step(torch.tensor([0]))  # down: blocked
    assert env.pose.tolist() == [[0, 0]] and reward.item() > 0
    env.step(torch.tensor([1]))  # up: off the grid
    env.step(torch.tensor([3]))  # left: off the grid
    assert env.pose.tolist() == [[0, 0]]
    env.step(torch.tensor([2]))  # right: free
    assert env.pose.tolist() == [[0, 1]]
    assert env.t == 4


def test_episode_maps_depend_only_on_seed_and_index():
    cfg = EnvConfig()
    big = MappingEnv(cfg, 10)
    big.reset(seed=7, episodes=range(100, 110))
    small = MappingEnv(cfg, 3)
    small.reset(seed=7, episodes=[103, 108, 109])
    pick = torch.tensor([3, 8, 9])
    assert torch.equal(small.maps, big.maps[pick])
    assert torch.equal(small.pose, big.pose[pick])
    assert torch.equal(small.sensor_noise, big.sensor_noise[pick])
    assert torch.equal(small.policy_noise, big.policy_noise[pick])
    other = MappingEnv(cfg, 3)
    other.reset(seed=8, episodes=[103, 108, 109])
    assert not torch.equal(other.maps, small.maps)


def test_start_cell_is_free_and_prior_rate():
    env = MappingEnv(EnvConfig(), 400)
    env.reset(seed=0)
    pose = env.pose
    assert not env.maps[torch.arange(400), pose[:, 0], pose[:, 1]].any()
    assert env.maps.float().mean().item() == pytest.approx(0.1, abs=0.005)


@pytest.mark.parametrize("accuracy", [0.8, 0.7, 0.9])
def test_sensor_is_right_with_its_accuracy(accuracy):
    """Stay in place (6-action set) and read: the sign of each log-odds change is the reading."""
    cfg = EnvConfig(num_actions=6, prior=0.5, sensor_accuracy=accuracy, episode_length=200)
    env = MappingEnv(cfg, 64)
    env.reset(seed=11)
    right = total = 0
    stay = torch.full((64,), 4)
    for _ in range(200):
        before = env.belief_logodds.clone()
        env.step(stay)
        change = env.belief_logodds - before
        read = change.isfinite() & (change != 0)
        right += ((change > 0) == env.maps)[read].sum().item()
        total += read.sum().item()
    assert total > 50_000
    # 4 standard errors at 100k readings is under 0.006: a rate of 0.7 or 0.9 fails for 0.8.
    assert right / total == pytest.approx(accuracy, abs=0.006)
    assert all(abs(right / total - other) > 0.09 for other in {0.7, 0.8, 0.9} - {accuracy})


def test_perfect_sensor_makes_read_cells_certain():
    env = MappingEnv(EnvConfig(size=8, sensor_accuracy=1.0, episode_length=20), 8)
    env.reset(seed=0)
    for a in random_actions(20, 8):
        env.step(a)
    read = env.grid.interior(env.was_read)
    assert ((env.belief == 0) | (env.belief == 1))[read].all()
    assert torch.equal(env.belief[read] == 1, env.maps[read])
    assert not torch.isnan(env.belief).any()


def test_observation_shape_scaling_and_centring():
    cfg = EnvConfig(size=5, episode_length=10)
    env = MappingEnv(cfg, 3)
    env.reset(seed=2)
    obs0 = env.observe()
    assert obs0.shape == (3, 2, 9, 9) and obs0.dtype == torch.float32
    for a in random_actions(6, 3):
        env.step(a)
    obs = env.observe()
    # Build it the slow way from the public belief: pad with 1 (p) / 0 (H), crop, scale.
    for b in range(3):
        i, j = env.pose[b].tolist()
        p = torch.ones(13, 13)
        p[4:9, 4:9] = env.belief[b]
        c = p[i : i + 9, j : j + 9]
        assert torch.allclose(obs[b, 0], 2 * c - 1, atol=1e-6)
        h = belief.binary_entropy(c.double()).float()
        assert torch.allclose(obs[b, 1], 2 * h / math.log(2) - 1, atol=1e-5)
        assert obs[b, 0, 4, 4] == -1.0  # own cell: probability 0
    assert obs.min() >= -1 and obs.max() <= 1
    # the windowed view equals the fill-and-scatter definition, bit for bit
    reference = belief.centre(env.grid.interior(env.features), env.pose, belief.OUTSIDE_FEATURES)
    assert torch.equal(obs, reference)
    out = torch.empty(3, 2, 9, 9)
    assert env.observe(out) is out and torch.equal(out, obs)


CHANNELS = {"time_channel": True, "bump_channel": True, "visited_channel": True}


@pytest.mark.parametrize(
    "options",
    [CHANNELS, {**CHANNELS, "sensor": "range", "num_actions": 6}, {**CHANNELS, "num_agents": 3}],
    ids=["local", "range", "3-drones"],
)
def test_gathered_and_scattered_windows_agree_bit_for_bit(options, monkeypatch):
    # Small batches centre by gathering through the border, large ones by fill and scatter
    # (observation.GATHER_ROWS); both must write the same observation.
    import rl_mapping.env.observation as observation

    env = MappingEnv(EnvConfig(coord_channels=True, **options), 2)
    env.reset(seed=0)
    for actions in random_actions(40, env.rows, env.num_actions):
        env.step(actions)
        monkeypatch.setattr(observation, "GATHER_ROWS", 10**6)
        gathered = env.observe()
        monkeypatch.setattr(observation, "GATHER_ROWS", 0)
        assert torch.equal(gathered, env.observe())


def test_initial_belief_and_first_reading_on_first_step():
    env = MappingEnv(EnvConfig(), 2)
    env.reset(seed=0)
    assert (env.belief == 0.5).all()  # no reading at reset, own cell included
    obs = env.observe()
    assert ((obs[:, 1] == 1).sum((1, 2)) == 25 * 25).all()  # full entropy on every map cell


@pytest.mark.parametrize(
    ("kwargs", "key"),
    [
        ({"size": 1}, "env.size"),
        ({"prior": -0.1}, "env.prior"),
        ({"prior": 1.5}, "env.prior"),
        ({"sensor_accuracy": 0.5}, "env.sensor_accuracy"),
        ({"sensor_accuracy": 1.01}, "env.sensor_accuracy"),
        ({"episode_length": 0}, "env.episode_length"),
        ({"num_actions": 5}, "env.num_actions"),
        ({"map": "nope"}, "env.map"),
        ({"sensor": "nope"}, "env.sensor"),
    ],
)
def test_bad_config_names_the_key(kwargs, key):
    with pytest.raises(ConfigError, match=key.replace(".", r"\.")) as err:
        EnvConfig(**kwargs)
    assert isinstance(err.value, ValueError)
    assert "allowed" in str(err.value)


def test_bad_step_and_reset_inputs():
    env = MappingEnv(EnvConfig(size=4), 2)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="shape"):
        env.step(torch.zeros(3, dtype=torch.long))
    with pytest.raises(ValueError, match=r"\[0, 3\]"):
        env.step(torch.tensor([0, 4]))
    with pytest.raises(ValueError, match=r"\[0, 3\]"):
        env.step(torch.tensor([-1, 0]))
    with pytest.raises(ValueError, match="dtype"):
        env.step(torch.tensor([0.0, 1.0]))
    with pytest.raises(ValueError, match="maps has shape"):
        env.reset(seed=0, maps=torch.zeros(2, 5, 5, dtype=torch.bool))
    maps = torch.zeros(2, 4, 4, dtype=torch.bool)
    with pytest.raises(ValueError, match="poses has shape"):
        env.reset(seed=0, maps=maps, poses=torch.zeros(2, 3, dtype=torch.long))
    with pytest.raises(ValueError, match="poses must lie"):
        env.reset(seed=0, maps=maps, poses=torch.tensor([[0, 0], [0, 4]]))
    maps[1, 2, 3] = True
    with pytest.raises(ValueError, match=r"poses\[1\].*occupied"):
        env.reset(seed=0, maps=maps, poses=torch.tensor([[0, 0], [2, 3]]))
    with pytest.raises(ValueError, match="seed"):
        env.reset(seed=-1)
    with pytest.raises(ValueError, match="num_envs"):
        MappingEnv(EnvConfig(), 0)


def test_step_after_the_episode_ends_asks_for_reset():
    env = MappingEnv(EnvConfig(size=3, episode_length=2), 1)
    env.reset(seed=0)
    env.step(torch.tensor([0]))
    _, done = env.step(torch.tensor([0]))
    assert done.all()
    with pytest.raises(RuntimeError, match="reset"):
        env.step(torch.tensor([0]))


def test_local_sensor_inverse_model_by_hand():
    sensor = LocalSensor(radius=1, accuracy=0.8)
    assert sensor.offsets.shape == (1, 9, 2) and [0, 0] in sensor.offsets[0].tolist()
    occupied = torch.tensor([[True, True, False, False]])
    noise = torch.tensor([[0.1, 0.9, 0.1, 0.9]])  # right, wrong, right, wrong
    delta = sensor.read(occupied, noise)
    step = math.log(0.8 / 0.2)
    assert torch.allclose(delta, torch.tensor([[step, -step, -step, step]]))


def test_observation_is_the_papers_worked_example():
    """Paper, Architecture Design: a 3×3 map, belief 0.5 with 0 at the pose (0, 0); the env's
    windowed view gives the printed 5×5 C_0 (scaled 2p − 1) and its entropy (scaled)."""
    from tests.helpers import PAPER_C0, set_belief

    env = MappingEnv(EnvConfig(size=3), 1)
    env.reset(seed=0, maps=torch.zeros(1, 3, 3, dtype=torch.bool), poses=torch.tensor([[0, 0]]))
    logodds = torch.zeros(1, 3, 3)
    logodds[0, 0, 0] = -math.inf
    set_belief(env, logodds)
    c0 = PAPER_C0.float()
    obs = env.observe()[0]
    assert torch.equal(obs[0], 2 * c0 - 1)
    assert torch.equal(obs[1], torch.where(c0 == 0.5, 1.0, -1.0))  # H = ln 2 → 1, H = 0 → −1


def test_inputs_of_the_wrong_kind_are_refused_before_reset_too():
    env = MappingEnv(EnvConfig(size=6), 2)
    with pytest.raises(RuntimeError, match="reset"):
        env.observe()
    with pytest.raises(ValueError, match="num_envs=2.5"):
        MappingEnv(EnvConfig(size=6), 2.5)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="episodes has dtype"):
        env.reset(seed=0, episodes=torch.tensor([0.5, 1.0]))
    with pytest.raises(ValueError, match="seed has 3 entries"):
        env.reset(seed=[1, 2, 3])
    env.reset(seed=[1, 2])  # one seed per env
    with pytest.raises(ValueError, match="torch.Tensor"):
        env.step([0, 1])  # type: ignore[arg-type]
    maps = torch.zeros(2, 6, 6, dtype=torch.bool)
    with pytest.raises(ValueError, match="poses has dtype"):
        env.reset(seed=0, maps=maps, poses=torch.tensor([[0.5, 1.0], [1.0, 1.0]]))


def test_time_channel_counts_down_from_one_to_minus_one():
    env = MappingEnv(EnvConfig(size=4, episode_length=4, time_channel=True), 2)
    env.reset(0)
    seen = []
    for _ in range(4):
        obs = env.observe()
        assert obs.shape[1] == 3 and bool((obs[:, 2] == obs[0, 2, 0, 0]).all())
        seen.append(obs[0, 2, 0, 0].item())
        env.step(torch.zeros(2, dtype=torch.long))
    assert seen == [1.0, 0.5, 0.0, -0.5]  # 1 − 2t/T at t = 0..3


def test_bump_channel_marks_the_building_a_move_failed_to_enter():
    env = MappingEnv(EnvConfig(size=3, episode_length=5, bump_channel=True), 1)
    maps = torch.zeros(1, 3, 3, dtype=torch.bool)
    maps[0, 1, 2] = True  # a building right of the centre
    env.reset(0, maps=maps, poses=torch.tensor([[1, 1]]))
    assert bool((env.observe()[0, 2] == -1).all())
    env.step(torch.tensor([2]))  # right: blocked by the building
    channel = env.observe()[0, 2]
    expected = torch.full((5, 5), -1.0)
    expected[2, 3] = 1.0  # the window is centred on the drone at (2, 2)
    assert torch.equal(channel, expected)
    env.step(torch.tensor([3]))  # left: moves; the memory stays, centred on the new pose
    channel = env.observe()[0, 2]
    expected = torch.full((5, 5), -1.0)
    expected[2, 4] = 1.0
    assert torch.equal(channel, expected)
    env.step(torch.tensor([3]))  # left again: the map's edge, not remembered (outside is −1)
    assert int((env.observe()[0, 2] == 1).sum()) == 1


def test_visited_channel_marks_the_cells_the_drone_stood_on():
    env = MappingEnv(EnvConfig(size=3, episode_length=5, visited_channel=True), 1)
    env.reset(0, maps=torch.zeros(1, 3, 3, dtype=torch.bool), poses=torch.tensor([[0, 0]]))
    env.step(torch.tensor([2]))  # right, to (0, 1)
    env.step(torch.tensor([0]))  # down, to (1, 1): the drone is at the window's centre (2, 2)
    channel = env.observe()[0, 2]
    expected = torch.full((5, 5), -1.0)
    # (0, 1) and (1, 1); not the start cell (0, 0): no reading at reset, so the belief never
    # learned it for certain (SPEC), and the channel shows the belief's knowledge
    expected[1, 2] = expected[2, 2] = 1.0
    assert torch.equal(channel, expected)
    # the same cells as the belief's known-free ones, whatever the sensor read
    assert torch.equal(env.belief_logodds[0].eq(-torch.inf), expected[1:4, 1:4].eq(1))


def test_coord_channels_hold_each_window_cells_map_row_and_column():
    env = MappingEnv(EnvConfig(size=3, episode_length=5, coord_channels=True), 1)
    env.reset(0, maps=torch.zeros(1, 3, 3, dtype=torch.bool), poses=torch.tensor([[0, 2]]))
    rows, cols = env.observe()[0, 2:]
    # the drone at map (0, 2) sits at window (2, 2): window (i, j) is map (i − 2, j), scaled
    # 2·row/(N − 1) − 1 = row − 1 at N = 3 (the map's cells −1, 0, 1; beyond them the edge's)
    assert torch.equal(rows, torch.tensor([-1.0, -1, -1, 0, 1])[:, None].expand(5, 5))
    assert torch.equal(cols, torch.tensor([-1.0, 0, 1, 1, 1])[None, :].expand(5, 5))
    env.step(torch.tensor([0]))  # down, to (1, 2): the map's rows sit one window row higher
    assert torch.equal(env.observe()[0, 2], torch.tensor([-1.0, -1, 0, 1, 1])[:, None].expand(5, 5))


def test_extra_channels_leave_the_papers_channels_and_returns_unchanged():
    plain = MappingEnv(EnvConfig(size=6, episode_length=10), 3)
    extra = MappingEnv(
        EnvConfig(
            size=6,
            episode_length=10,
            time_channel=True,
            bump_channel=True,
            visited_channel=True,
            coord_channels=True,
        ),
        3,
    )
    plain.reset(5)
    extra.reset(5)
    gen = torch.Generator().manual_seed(0)
    for _ in range(10):
        assert torch.equal(plain.observe(), extra.observe()[:, :2])
        actions = torch.randint(4, (3,), generator=gen)
        assert torch.equal(plain.step(actions)[0], extra.step(actions)[0])


def test_episode_draws_are_a_pure_function_of_seed_and_episode():
    from rl_mapping.env.seeding import draw_episodes

    cfg = EnvConfig(size=7, episode_length=5, num_agents=2)
    both = draw_episodes(cfg, [3, 4], [10, 11], 9, turning=False)
    alone = draw_episodes(cfg, [4], [11], 9, turning=False)  # row 1 drawn alone
    assert torch.equal(both.maps[1:], alone.maps) and torch.equal(
        both.start_cells[1:], alone.start_cells
    )
    assert torch.equal(both.sensor_noise[1:], alone.sensor_noise)
    assert both.sensor_noise.shape == (2, 5, 2, 9) and both.policy_noise.shape == (2, 5, 2)
    assert not torch.equal(both.maps[0], both.maps[1])  # another seed and episode
    given = draw_episodes(cfg, [4], [11], 9, turning=False, draw_maps=False, draw_poses=False)
    assert given.maps is None and given.start_cells is None
    assert torch.equal(given.sensor_noise, alone.sensor_noise)  # the noise streams stay
