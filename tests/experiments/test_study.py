"""experiments/study.py: what a recipe's row counts."""

from rl_mapping.config import EnvConfig
from rl_mapping.experiments import study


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
