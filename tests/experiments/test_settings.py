"""PROFILE=settings (rl_mapping.experiments.settings): each setting's recipe is its env, its
rows its runs' own, and a planner that cannot run in a setting says why in its row."""

import json
from argparse import Namespace

import pytest

from rl_mapping.eval_config import PolicyConfig
from rl_mapping.experiments import reward, settings
from rl_mapping.run.recipes import recipe

from .test_reward import TINY


def test_each_setting_recipe_is_the_reward_recipe_moved_into_its_setting():
    # the reward recipe as it was when the settings were chosen: 32 envs, minibatches of 160
    base = recipe("ppo_reward", *reward.LEVERS["envs32"][:2])
    maze, ranged = recipe("ppo_maze"), recipe("ppo_range")
    assert maze.env.map == "prims" and maze.env.sensor == "local"
    assert ranged.env.sensor == "range" and ranged.env.num_actions == 6
    for app in (maze, ranged):
        assert app.algo == base.algo and app.arch == base.arch
        assert app.train.num_envs == base.train.num_envs
        assert app.train.eval_seed == base.train.eval_seed != settings.TEST_SEED
        assert app.env.visited_channel and app.env.bump_channel and app.env.time_channel


def test_marks_are_the_settings_own_planners():
    planners = [
        {"approach": "oracle_sweep", "signal": "hand-made", "mean": 9.0, "validation_mean": 9.0},
        {"approach": "myopic", "signal": "hand-made", "mean": 2.0, "validation_mean": 2.5},
        {"approach": "frontier", "signal": "hand-made", "mean": 3.0, "validation_mean": 3.5},
        {"approach": "sweep", "signal": "hand-made", "cannot_run": "local sensor only"},
    ]
    study = settings.with_marks(settings.SETTINGS["range"], planners)
    assert study.marks == {"myopic": 2.5, "frontier": 3.5}  # the oracle is not a mark


@pytest.mark.slow
def test_profile_rows_per_setting_with_refusals_as_rows(tmp_path, monkeypatch):
    planners = {
        "myopic": PolicyConfig(name="myopic"),
        "sweep": PolicyConfig(name="sweep"),
        "infogain": PolicyConfig(name="infogain"),
    }
    for name, study in settings.SETTINGS.items():
        monkeypatch.setitem(settings.SETTINGS, name, settings.replace(study, planners=planners))
    args = Namespace(train=1, seeds=1, out=str(tmp_path / "r"), root=str(tmp_path / "o"))
    small_levels = ("env.levels='5x1,3x3'", "algo.minibatches=2")  # round two, 6×6 world
    settings.main(args, "cpu", overrides=TINY + small_levels, maps=4)
    table = json.loads((tmp_path / "r" / "table.json").read_text())
    by = {(r["setting"], r["approach"]): r for r in table["rows"]}
    assert "env.sensor=local" in by["range", "infogain"]["cannot_run"]
    assert "mean" in by["maze", "sweep"] and "mean" in by["range", "sweep"]  # the fan sweep
    for name in ("maze", "range"):
        learned = [r for r in table["rows"] if r["setting"] == name][0]
        assert learned["selected"] and learned["signal"] == "reward" and learned["maps"] == 4
        assert learned["selected_on"] == table["meta"]["validation_seed"] != 0
        assert (tmp_path / "r" / f"learning_curves_{name}.png").stat().st_size > 0
        assert (tmp_path / "r" / f"rollout_{name}.gif").stat().st_size > 0
        records = tmp_path / "r" / name / settings.SETTINGS[name].recipe / "runs"
        assert (records / "seed0" / "eval.json").is_file()  # the headline's, in its folder
    assert "cannot run" in (tmp_path / "r" / "table.md").read_text()


def test_each_setting_round_two_recipe_is_the_round_two_recipe_moved_into_its_setting():
    """ppo_maze_v2 / ppo_range_v2 / ppo_drones2 are conf/experiment/ppo_reward_v2.yaml with the
    setting's env (and its own length); each heads its setting."""
    base = recipe("ppo_reward_v2")
    maze, ranged, team = recipe("ppo_maze_v2"), recipe("ppo_range_v2"), recipe("ppo_drones2")
    assert maze.env == settings.replace(base.env, map="prims")
    assert ranged.env == settings.replace(base.env, sensor="range", num_actions=6)
    assert team.env == settings.replace(base.env, num_agents=2)
    for app in (maze, ranged, team):
        assert app.algo == base.algo and app.arch == base.arch
        assert settings.replace(app.train, episodes=base.train.episodes) == base.train
    assert [[s.recipe for s in v] for v in settings.STUDIES.values()] == [
        ["ppo_maze_v2"],
        ["ppo_range_v2"],
        ["ppo_drones2"],
    ]
    assert settings.SETTINGS["maze"].committed == settings.COMMITTED / "maze" / "ppo_maze_v2"
