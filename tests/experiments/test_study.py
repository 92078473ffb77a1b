"""experiments/study.py: what a recipe's row counts."""

from rl_mapping.experiments import study


def test_time_to_reads_the_first_point_at_the_mark():
    evals = [{"return": 200, "train_seconds": 1}, {"return": 320, "train_seconds": 5}]
    assert study.time_to(evals, 317.06) == 5 and study.time_to(evals, 400) is None
