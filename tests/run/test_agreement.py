"""run/agreement.py: how often two policies choose the same move, and its refusals."""

import subprocess
import sys

import pytest
import torch

from rl_mapping.config import EnvConfig
from rl_mapping.policies.evaluation import evaluate
from rl_mapping.policies.registry import make_policy
from rl_mapping.run.agreement import agreement, main, parse_env
from tests.helpers import ROOT


class AlwaysRight(torch.nn.Module):
    """A 'student' whose most likely move is always right (2)."""

    def forward(self, obs):
        logits = torch.zeros(obs.shape[0], 4)
        logits[:, 2] = 1.0
        return logits, torch.zeros(obs.shape[0])


def run(*args):
    return subprocess.run(
        [sys.executable, *args], cwd=ROOT, capture_output=True, text=True, timeout=300
    )


def test_agreement_counts_steps_labels_and_the_flyers_return():
    env = EnvConfig(size=9, episode_length=30)
    result = agreement(AlwaysRight(), make_policy("sweep"), env, maps=8, flyer="teacher")
    steps = result["steps"]
    assert steps["all"][0] == 8 * 30
    # every step after the first 10 goes straight on or turns
    assert steps["first 10"][0] + steps["straight"][0] + steps["turn"][0] == steps["all"][0]
    confusion = torch.tensor(result["confusion"])
    assert int(confusion.sum()) == 8 * 30 and int(confusion[:, [0, 1, 3]].sum()) == 0
    assert steps["all"][1] == pytest.approx(float(confusion[2, 2]) / (8 * 30))
    # the teacher at the controls: its own return on the same held-out maps
    assert result["return"] == pytest.approx(evaluate(make_policy("sweep"), env, 8)["mean"])
    # the student at the controls (always right): the return of always going right
    flown = agreement(AlwaysRight(), make_policy("sweep"), env, maps=8, flyer="greedy")
    right = evaluate(lambda e: torch.full((e.num_envs,), 2), env, 8)["mean"]
    assert flown["return"] == pytest.approx(right)
    # going right only never lands on a cell twice: each move lands on a new cell or fails
    # (a building or the edge), at most 8 new ones on a 9-wide map
    moves = flown["moves"]
    assert moves["again"] == 0 and moves["new"] + moves["failed"] == pytest.approx(30)
    assert 0 < moves["new"] <= 8
    low, median = flown["returns_10_50"]
    assert low <= median
    # the sweep's moves add up to its steps too
    assert sum(result["moves"].values()) == pytest.approx(30)


def test_agreement_refuses_an_unknown_flyer_and_env_key():
    with pytest.raises(ValueError, match="flyer"):
        agreement(AlwaysRight(), make_policy("sweep"), EnvConfig(size=6), 2, flyer="pilot")
    assert parse_env(["visited_channel=true", "size=10"]) == EnvConfig(
        visited_channel=True, size=10
    )
    with pytest.raises(SystemExit, match="visited_channel"):  # not a bool: refused, not False
        parse_env(["visited_channel=flase"])
    with pytest.raises(SystemExit, match="env.prior"):
        parse_env(["prior=1.5"])
    with pytest.raises(SystemExit, match="visited_chanel"):
        main(["run", "sweep", "visited_chanel=true"])


@pytest.mark.slow
@pytest.mark.parametrize(
    ("args", "key"),
    [
        (["models/mlp/seed0", "nope"], "policy.name"),
        (["models/mlp/seed0", "myopic", "--maps", "0"], "--maps"),
        (["models/nothing", "myopic"], "models/nothing"),
        (["models/dart/seed0", "myopic"], "env.time_channel=true env.bump_channel=true"),
        (["models/mlp/seed0", "horizon", "--carry-on"], "policy.carry_on"),
        (["models/mlp/seed0", "myopic", "size=7"], "env.size"),
    ],
)
def test_agreement_refuses_in_one_line(args, key):
    proc = run("-m", "rl_mapping.run.agreement", *args)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr, proc.stderr
    assert key in proc.stderr.strip().splitlines()[-1]
