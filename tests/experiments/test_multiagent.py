"""Several drones sharing one belief (env.num_agents = D)."""

import math

import pytest
import torch

from rl_mapping.config import ConfigError, EnvConfig
from rl_mapping.env.mapping_env import MappingEnv
from rl_mapping.learners.a2c import train
from rl_mapping.policies.baselines import one_target_each
from rl_mapping.policies.evaluation import evaluate
from rl_mapping.policies.registry import make_policy
from tests.helpers import tiny_app

L4 = math.log(4.0)


def test_fused_update_with_one_drone_is_the_single_agent_step():
    """The fused path (scatter-add of readings, entropy drop divided by read counts) that
    D > 1 takes gives, for one drone, exactly the single-agent step (itself checked against
    tests/reference.py in test_env.py): same rewards, belief and observations, bit for bit."""
    cfg = EnvConfig(size=10, episode_length=30, num_actions=6)
    single, fused = MappingEnv(cfg, 4, kernel="eager"), MappingEnv(cfg, 4, kernel="eager")
    fused.repeats = True  # (the eager path: the kernel has no repeats)
    single.reset(seed=2)
    fused.reset(seed=2)
    assert single.rows == 4 and single.observe().shape == (4, 2, 19, 19)
    for _ in range(30):
        actions = (single.action_noise() * 6).long()
        reward_single, _ = single.step(actions)
        reward_fused, _ = fused.step(actions)
        assert torch.equal(reward_single, reward_fused)
        assert torch.equal(single.logodds, fused.logodds)
    assert torch.equal(single.observe(), fused.observe())


def two_drones(poses, maps=None, accuracy=0.8, size=6):
    env = MappingEnv(EnvConfig(size=size, num_agents=2, sensor_accuracy=accuracy), 1)
    maps = torch.zeros(1, size, size, dtype=torch.bool) if maps is None else maps
    env.reset(seed=0, maps=maps, poses=torch.tensor(poses))
    return env


def test_fused_readings_sum_the_drones_logodds():
    env = two_drones([[2, 2], [2, 3]], accuracy=0.8)
    noise = env.sensor_noise[0, 0]  # [D, K]
    h0 = env.total_entropy()
    reward, _ = env.step(torch.tensor([0, 0]))  # both move down: (3, 2) and (3, 3)
    expected = torch.zeros(6, 6, dtype=torch.float64)
    for d, (r0, c0) in enumerate([(3, 2), (3, 3)]):
        for k, (dr, dc) in enumerate(env.sensor.offsets[0].tolist()):
            r, c = r0 + dr, c0 + dc
            if 0 <= r < 6 and 0 <= c < 6:
                right = bool(noise[d, k] < 0.8)  # every cell is free
                expected[r, c] += -L4 if right else L4
    expected[3, 2] = expected[3, 3] = -math.inf  # both own cells
    assert torch.allclose(env.belief_logodds[0].double(), expected, atol=1e-6)
    # shared reward, counted once per cell, on both drones' rows
    assert reward.shape == (2,) and reward[0] == reward[1]
    assert reward[0].item() == pytest.approx((h0 - env.total_entropy()).item(), abs=1e-4)


def test_drones_may_share_a_cell_but_not_a_building():
    maps = torch.zeros(1, 6, 6, dtype=torch.bool)
    maps[0, 1, 2] = True
    env = two_drones([[2, 1], [2, 3]], maps=maps, accuracy=1.0)
    env.step(torch.tensor([2, 3]))  # right and left: both aim at (2, 2)
    assert env.pose.tolist() == [[2, 2], [2, 2]]  # documented: drones fly, they may share
    env.step(torch.tensor([1, 0]))  # up into the building, down
    assert env.pose.tolist() == [[2, 2], [3, 2]]
    assert env.belief_logodds[0, 1, 2] == math.inf  # read by the perfect sensor


def test_reward_counts_a_cell_read_twice_once():
    env = two_drones([[2, 2], [2, 2]], accuracy=1.0)
    h0 = env.total_entropy()
    reward, _ = env.step(torch.tensor([0, 0]))  # same cell, same window
    assert reward[0].item() == pytest.approx(9 * math.log(2), abs=1e-5)
    assert reward[0].item() == pytest.approx((h0 - env.total_entropy()).item(), abs=1e-5)


def test_others_channel_marks_the_other_drones():
    env = MappingEnv(EnvConfig(size=6, num_agents=3), 1)
    env.reset(seed=0, maps=torch.zeros(1, 6, 6, dtype=torch.bool),
              poses=torch.tensor([[0, 0], [2, 3], [5, 5]]))  # fmt: skip
    obs = env.observe()
    assert obs.shape == (3, 3, 11, 11)
    centre = 5
    for d, (r, c) in enumerate([(0, 0), (2, 3), (5, 5)]):
        marked = {tuple(x) for x in (obs[d, 2] == 1.0).nonzero().tolist()}
        others = [(r2, c2) for e, (r2, c2) in enumerate([(0, 0), (2, 3), (5, 5)]) if e != d]
        assert marked == {(centre + r2 - r, centre + c2 - c) for r2, c2 in others}
    # belief channels as for one drone, centred on each
    single = MappingEnv(EnvConfig(size=6), 1)
    single.reset(seed=0, maps=torch.zeros(1, 6, 6, dtype=torch.bool), poses=torch.tensor([[2, 3]]))
    assert torch.equal(obs[1, :2], single.observe()[0])


def test_greedy_baselines_give_each_drone_its_own_target():
    env = two_drones([[2, 2], [2, 2]])
    scores = torch.tensor([[5.0, 1.0, 1.0, 1.0], [5.0, 4.0, 1.0, 1.0]])
    assert one_target_each(env, scores).tolist() == [0, 1]  # drone 1's best is taken
    env.step(torch.tensor([0, 1]))
    for name in ("myopic", "infogain"):
        actions = make_policy(name)(env)
        targets = env.cell + env.move_offsets[actions]
        assert targets[0] != targets[1], name


def test_more_drones_map_more_in_the_same_steps():
    returns = {}
    for k in (1, 2, 4):
        cfg = EnvConfig(size=10, episode_length=40, num_agents=k)
        returns[k] = {
            name: evaluate(make_policy(name), cfg, episodes=30, batch_size=30)["mean"]
            for name in ("myopic", "random")
        }
    for name in ("myopic", "random"):
        assert returns[1][name] < returns[2][name] < returns[4][name], name


def test_a2c_trains_two_drones(tmp_path):
    app = tiny_app(EnvConfig(size=6, episode_length=20, num_agents=2), episodes=16)
    net, result = train(app, tmp_path)
    assert result["episodes_trained"] == 16 and result["updates"] == 8
    assert net.trunk[1].in_features == 3 * 11 * 11  # + the others channel


def test_bad_num_agents_and_gym_refuses_several():
    with pytest.raises(ConfigError, match=r"env\.num_agents=0"):
        EnvConfig(num_agents=0)
    from rl_mapping.env.gym import DisasterMappingEnv

    with pytest.raises(ValueError, match="num_agents=2 is not allowed"):
        DisasterMappingEnv(num_agents=2)


def test_a_planners_only_table_says_it_has_no_learned_rows():
    from rl_mapping.experiments.multiagent import table_markdown

    meta = {"sensor_note": "Range sensor.", "maps": 10, "steps": 300, "episodes": 0}
    meta |= {"device": "cpu", "git": "0" * 40, "date": "today", "agents": [1, 2]}
    cell = {"mean": 250.0, "std": 1.0, "coverage": 0.5}
    md = table_markdown({"meta": meta, "rows": {"myopic": [cell, cell]}, "snapshots": {}})
    assert "No learned rows" in md and "Training time" not in md and "| Myopic |" in md


def test_the_team_run_is_the_paper_profile_run_it_was_so_cached_runs_are_found():
    """multiagent.team_app is the app reproduce's budget made for these rows when multiagent
    borrowed it (same config, same cache key), without importing that profile."""
    from argparse import Namespace

    from rl_mapping.config import EnvConfig
    from rl_mapping.experiments.multiagent import team_app
    from rl_mapping.experiments.reproduce import Budget, budget_app

    env, args = EnvConfig(num_agents=2), Namespace(episodes=48, maps=30, num_envs=16)
    budget = Budget(args.episodes, args.maps, num_envs=args.num_envs)
    assert team_app(env, args, "cpu") == budget_app("mlp", 0, budget, "cpu", env)


def test_the_round_two_cells_are_the_selected_learned_rows_of_each_settings_table(tmp_path):
    """D = 1 reads results/rl/table.json, D = 2 the settings table's drones2 rows: the first
    learned row of the setting (the selected one), never a planner's; no table, no cell."""
    import json

    from rl_mapping.experiments.multiagent import round_two_cells

    def row(setting, approach, signal, mean):
        return {
            "setting": setting,
            "approach": approach,
            "signal": signal,
            "mean": mean,
            "std": 1.0,
            "ci95": [mean - 1, mean + 1],
            "coverage": 0.9,
            "seeds": 3,
            "maps": 1000,
        }

    (tmp_path / "settings").mkdir()
    rows = [
        row("maze", "ppo_maze_v2", "reward", 150.0),
        row("drones2", "sweep_carry_on", "hand-made", 415.0),
        row("drones2", "ppo_drones2_t0.6", "reward", 400.0),
        row("drones2", "ppo_drones2", "reward", 399.0),
    ]
    (tmp_path / "settings" / "table.json").write_text(json.dumps({"rows": rows}))
    one, two, four = round_two_cells([1, 2, 4], tmp_path)
    assert one is None and four is None  # no rl table here; no setting with 4 drones
    assert two["approach"] == "ppo_drones2_t0.6" and two["mean"] == 400.0
    assert two["table"] == "results/settings/table.json"


def test_the_committed_page_holds_the_round_two_rows_its_tables_select_now():
    """results/multiagent.json's round-two cells are re-read from the rl and settings tables:
    one of them made again after the page (a carry-on, a new recipe) shows here as a stale cell
    (re-draw: multiagent --episodes 0 --keep-learned results/multiagent.json --keep-planners)."""
    from rl_mapping.experiments.multiagent import round_two_cells
    from rl_mapping.runinfo import REPO, read_json

    record = read_json(REPO / "results" / "multiagent.json")
    assert record["rows"]["ppo_round_two"] == round_two_cells(record["meta"]["agents"])


def test_the_committed_page_is_its_record_with_each_planner_re_make_named():
    """results/multiagent.md is the record rendered; a planner re-made since the kept record
    (--remake) is named with where and when, beside any earlier re-make."""
    from rl_mapping.experiments.multiagent import remade_planners, table_markdown
    from rl_mapping.runinfo import REPO, read_json

    record = read_json(REPO / "results" / "multiagent.json")
    page = table_markdown(record)
    assert page == (REPO / "results" / "multiagent.md").read_text()
    assert "re-made at their tuned options since: Sweep, carrying on past" in page
    earlier = record["meta"]["remade_planners"]
    assert remade_planners(record, [], "cpu") == earlier  # nothing re-made: the record's list
    again = remade_planners(record, ["frontier"], "cpu")
    assert again[:-1] == earlier and again[-1]["rows"] == ["frontier"] and "git" in again[-1]
    assert remade_planners(None, [], "cpu") == []


def test_a_planner_for_one_drone_has_no_cell_where_there_are_more(tmp_path):
    """The handover plans for one drone: with D = 2 its cell is None ("–"), not a run."""
    from argparse import Namespace

    from rl_mapping.experiments.multiagent import SENSOR_ENVS, run_counts

    args = Namespace(agents=[2], sensor="local", keep_planners=False, remake=[], maps=1)
    rows, curves, _, _ = run_counts(args, ["handover"], None, "cpu", tmp_path, SENSOR_ENVS["local"])
    assert rows == {"handover": [None]} and curves == {"handover": [None]}
    assert not any(tmp_path.iterdir())  # nothing ran
