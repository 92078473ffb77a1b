"""experiments/study.py: what a recipe's row counts."""

import json

import pytest

from rl_mapping.config import EnvConfig
from rl_mapping.experiments import study
from rl_mapping.experiments.study import inherited_seconds


def test_a_carried_on_run_counts_the_training_of_the_weights_it_started_from(tmp_path):
    """A run from `algo.init` (a carried-on recipe) adds the seconds its start recorded; a
    run from nothing adds none; a start without its record is refused by path."""
    start = tmp_path / "seed0"
    start.mkdir()
    (start / "eval.json").write_text(json.dumps({"train_seconds": 3900.5}))
    carried = {"train_seconds": 10.0, "config": {"algo": {"init": str(start)}}}
    assert inherited_seconds(carried) == 3900.5
    assert inherited_seconds({"train_seconds": 10.0, "config": {"algo": {"init": None}}}) == 0
    assert inherited_seconds({"train_seconds": 10.0}) == 0
    gone = {"config": {"algo": {"init": str(tmp_path / "nothing")}}}
    with pytest.raises(SystemExit, match="nothing/eval.json is missing"):
        inherited_seconds(gone)


def test_the_shipped_carried_on_recipe_starts_from_a_recorded_run():
    """conf/experiment/ppo_reward_v2_long.yaml starts from the shipped round-two weights,
    whose record holds their training time."""
    from rl_mapping.run.recipes import recipe

    app = recipe("ppo_reward_v2_long", "seed=1")
    run = {"config": {"algo": {"init": app.algo.init}}}
    assert app.algo.init == "models/ppo_reward_v2/seed1" and inherited_seconds(run) > 3000


def test_a_carried_on_curve_counts_its_episodes_and_seconds_from_nothing(tmp_path):
    from rl_mapping.experiments.study import whole_curve

    start = tmp_path / "seed0"
    start.mkdir()
    first = [{"episode": 100, "return": 1.0, "train_seconds": 50.0}]
    record = {"train_seconds": 60.0, "episodes_trained": 128, "evals": first}
    (start / "eval.json").write_text(json.dumps(record))
    run = {
        "config": {"algo": {"init": str(start)}},
        "evals": [{"episode": 64, "return": 2.0, "train_seconds": 5.0}],
    }
    carried = [{"episode": 192, "return": 2.0, "train_seconds": 65.0}]
    assert whole_curve(run) == carried
    assert whole_curve(run, with_start=True) == first + carried
    fresh = {"config": {"algo": {"init": None}}, "evals": run["evals"]}
    assert whole_curve(fresh) == whole_curve(fresh, with_start=True) == run["evals"]


def test_a_recipe_carried_on_twice_counts_both_starts(tmp_path):
    """models/a → models/b (started from a) → the run (started from b): the run's seconds and
    curve count a's and b's training, each once, in order."""
    from rl_mapping.experiments.study import lineage, whole_curve

    a, b = tmp_path / "a", tmp_path / "b"
    for folder, init, seconds, evals in (
        (a, None, 100.0, [{"episode": 10, "return": 1.0, "train_seconds": 90.0}]),
        (b, str(a), 40.0, [{"episode": 5, "return": 2.0, "train_seconds": 30.0}]),
    ):
        folder.mkdir()
        record = {"config": {"algo": {"init": init}}, "train_seconds": seconds}
        (folder / "eval.json").write_text(
            json.dumps({**record, "episodes_trained": 10, "evals": evals})
        )
    run = {
        "config": {"algo": {"init": str(b)}},
        "train_seconds": 7.0,
        "evals": [{"episode": 4, "return": 3.0, "train_seconds": 6.0}],
    }
    assert [r["train_seconds"] for r in lineage(run)] == [40.0, 100.0]
    assert inherited_seconds(run) == 140.0
    assert whole_curve(run) == [{"episode": 24, "return": 3.0, "train_seconds": 146.0}]
    assert [(e["episode"], e["train_seconds"]) for e in whole_curve(run, with_start=True)] == [
        (10, 90.0),
        (15, 130.0),
        (24, 146.0),
    ]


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
