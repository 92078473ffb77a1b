"""The trained agents shipped in models/ load and run (TRAIN=0 of make reproduce-table)."""

from pathlib import Path

import pytest

from rl_mapping.acting import agent_policy
from rl_mapping.config import EnvConfig
from rl_mapping.evaluation import evaluate, load_agent

MODELS = Path(__file__).resolve().parent.parent / "models"


@pytest.mark.parametrize("arch", ["mlp", "cnn"])
def test_shipped_checkpoint_evaluates(arch):
    net, app, file = load_agent(str(MODELS / arch), EnvConfig(), "cpu")
    assert app.arch.name == arch and app.train.episodes == 10_000
    result = evaluate(agent_policy(net), EnvConfig(), episodes=10, batch_size=10)
    assert result["mean"] > 120  # a trained agent, far above random (92 on average)
