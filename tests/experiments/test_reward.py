"""PROFILE=rl (rl_mapping.experiments.reward): the recipe read from conf/experiment, every row's
figures its runs' own, the test and validation map sets kept apart."""

import json
from argparse import Namespace
from pathlib import Path

import numpy as np
import pytest

from rl_mapping.config import ConfigError, EnvConfig
from rl_mapping.experiments import reward, study
from rl_mapping.run.recipes import names, recipe

TINY = (
    "env.size=6",
    "env.episode_length=20",
    "train.num_envs=4",
    "train.episodes=8",
    "train.n_steps=5",
    "train.eval_every=4",
    "train.eval_maps=3",
    "train.eval_episodes=4",
    "train.checkpoint_every=4",
    "train.progress=false",
)


def test_recipe_is_the_experiment_file():
    app = recipe("ppo_reward", "seed=2")
    assert app.seed == 2 and app.algo.name == "ppo" and app.arch.name == "egocentric"
    assert app.env.visited_channel and app.train.bootstrap_at_time_limit
    assert app.train.eval_seed != reward.TEST_SEED  # choices read off validation maps
    assert "ppo_reward" in names()
    with pytest.raises(ConfigError, match="experiment='nope'"):
        recipe("nope")


@pytest.mark.parametrize("lever", sorted(reward.LEVERS))
def test_every_lever_changes_only_the_keys_it_names(lever):
    """A lever changes only what it names: its run is the recipe's with its overrides."""
    from dataclasses import asdict

    base = asdict(recipe("ppo_reward", "seed=1"))
    changed = asdict(recipe("ppo_reward", "seed=1", *reward.LEVERS[lever]))
    named = {o.split("=")[0] for o in reward.LEVERS[lever]}
    differ = {
        f"{group}.{key}"
        for group in ("env", "arch", "algo", "train")
        for key in base[group]
        if base[group][key] != changed[group][key]
    }
    assert differ and differ <= named


def test_evaluate_command_names_every_changed_env_key():
    env = EnvConfig(time_channel=True, bump_channel=True)
    cmd = study.evaluate_command("models/x/seed0", env, temperature=0.0)
    assert cmd == (
        "python evaluate.py policy=checkpoint policy.path=models/x/seed0 "
        "env.time_channel=true env.bump_channel=true policy.greedy=true"
    )
    cooled = study.evaluate_command("models/x/seed0", env, temperature=0.6)
    assert cooled.endswith("env.bump_channel=true policy.temperature=0.6")
    assert study.evaluate_command("models/x/seed0", env) == cmd.removesuffix(" policy.greedy=true")


def test_time_to_reads_the_first_point_at_the_mark():
    evals = [{"return": 200, "train_seconds": 1}, {"return": 320, "train_seconds": 5}]
    assert study.time_to(evals, 317.06) == 5 and study.time_to(evals, 400) is None


@pytest.mark.slow
def test_profile_rows_are_the_runs_own_on_two_map_sets(tmp_path, monkeypatch):
    args = Namespace(train=1, seeds=2, out=str(tmp_path / "results"), root=str(tmp_path / "o"))
    monkeypatch.setattr(reward, "PLANNERS", {"myopic": reward.PLANNERS["myopic"]})
    reward.main(args, "cpu", overrides=TINY, maps=5, recipes=("ppo_reward",))
    table = json.loads((tmp_path / "results" / "table.json").read_text())
    rows = {r["approach"]: r for r in table["rows"]}
    learned, greedy, myopic = rows["ppo_reward"], rows["ppo_reward_greedy"], rows["myopic"]
    assert table["rows"][0].get("selected") and not table["rows"][1].get("selected")
    assert table["rows"][0]["validation_mean"] >= table["rows"][1]["validation_mean"]
    assert learned["signal"] == "reward" and learned["seeds"] == 2 and learned["maps"] == 5
    assert learned["selected_on"] == table["meta"]["validation_seed"] != 0
    tests = [json.loads(open(f"{d}/eval_test.json").read()) for d in learned["run_dirs"]]
    assert learned["mean"] == pytest.approx(np.mean([t["returns"] for t in tests]))
    valid = [json.loads(open(f"{d}/eval.json").read()) for d in learned["run_dirs"]]
    assert all(v["eval_seed"] == learned["selected_on"] for v in valid)
    assert learned["validation_mean"] == pytest.approx(np.mean([v["mean"] for v in valid]))
    assert valid[0]["returns"] != tests[0]["returns"]  # other maps
    assert len(valid[0]["evals"]) == 2
    greedy_valid = [
        json.loads(open(f"{d}/eval_validation_greedy.json").read()) for d in learned["run_dirs"]
    ]
    assert greedy["validation_mean"] == pytest.approx(np.mean([v["mean"] for v in greedy_valid]))
    # Of the sampling temperatures only the best on the validation maps is read on the test maps
    options = table["rows"][0]["acting_validation"]
    best = max(reward.TEMPERATURES, key=lambda t: np.mean(options[f"sampled at T={t:g}"]))
    cooled = rows[f"ppo_reward_t{best:g}"]
    assert cooled["temperature"] == best and f"policy.temperature={best:g}" in cooled["evaluate"]
    for d in learned["run_dirs"]:
        assert [p.name for p in Path(d).glob("eval_test_t*.json")] == [f"eval_test_t{best:g}.json"]
        assert len(list(Path(d).glob("eval_validation_t*.json"))) == len(reward.TEMPERATURES)
    assert "how the agent acts" in (tmp_path / "results" / "levers.md").read_text()
    assert myopic["validation_mean"] != myopic["mean"]
    end = table["meta"]["end_game"]  # entropy removed by step t, agent and planner, same maps
    assert end["planner"] == "myopic" and end["eval_seed"] == learned["selected_on"]
    assert [len(c) for c in end["removed"].values()] == [21, 21]  # T + 1 = 21 steps of TINY
    assert all(c[0] == 0 for c in end["removed"].values())
    for name in ("table.md", "levers.md", "learning_curves.png", "rollout.gif", "end_game.png"):
        assert (tmp_path / "results" / name).stat().st_size > 0
    assert "validation" in (tmp_path / "results" / "table.md").read_text()


def test_the_averaging_options_line_reads_its_record(tmp_path):
    from rl_mapping.experiments.reward import averaging_line

    assert averaging_line(tmp_path / "none.json") == []
    record = {"maps": 1000, "seed_means": {"final weights": [1.0, 2.0], "last 2": [3.0, 5.0]}}
    (tmp_path / "a.json").write_text(json.dumps(record))
    (line,) = averaging_line(tmp_path / "a.json")
    assert "1000 maps" in line and "final weights 1.00 / 2.00 (mean 1.50)" in line
    assert "last 2 3.00 / 5.00 (mean 4.00)" in line
    assert "runs of lever envs32, 1000 maps" in averaging_line(tmp_path / "a.json", "envs32")[0]


def test_a_finished_lever_line_gives_its_final_agent_beside_the_recipe(tmp_path):
    from rl_mapping.experiments.reward import lever_lines

    folder = tmp_path / "lr3e-4" / "seed1"
    folder.mkdir(parents=True)
    curve = {"evals": [{"episode": 640, "return": 250.0}]}
    (folder / "train_returns.json").write_text(json.dumps(curve))
    runs = [{"config": {"seed": 1}, "evals": [{"episode": 640, "return": 260.0}], "mean": 316.5}]
    (line,) = lever_lines(runs, tmp_path)[:1]
    assert "640: 250.0 (260.0)" in line and "final" not in line  # stopped early
    final = {"mean": 317.25, "episodes": 1000, "train_seconds": 2400.4}
    (folder / "eval.json").write_text(json.dumps(final))
    (line,) = lever_lines(runs, tmp_path)[:1]
    assert "final agent 317.25 on 1000 maps (recipe 316.50), trained in 2400 s" in line


def test_a_finished_lever_keeps_its_records_for_levers_md(tmp_path, monkeypatch):
    monkeypatch.setitem(reward.LEVERS, "tiny", TINY)
    monkeypatch.setattr(reward, "COMMITTED", tmp_path / "rl")
    run = reward.train_seed(1, root=str(tmp_path / "o"), lever="tiny")
    kept = tmp_path / "rl" / "levers" / "tiny" / "seed1"
    assert sorted(p.name for p in kept.iterdir()) == ["eval.json", "train_returns.json"]
    assert json.loads((kept / "eval.json").read_text())["mean"] == run["mean"]
