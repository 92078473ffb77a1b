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


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_shipped_dagger_agents_reproduce_their_rows(seed):
    """models/dagger/seed<s> gives, map for map, the returns its run recorded (the first 20
    of the 1000 held-out maps behind results/beyond/table.json)."""
    import json

    from rl_mapping.beyond import RECIPE

    net, app, _ = load_agent(str(MODELS / "dagger" / f"seed{seed}"), RECIPE.env, "cpu")
    assert app.algo.name == "dagger" and app.arch.name == "egocentric" and app.seed == seed
    recorded = json.loads(
        (MODELS.parent / "results" / "beyond" / "runs" / f"seed{seed}" / "eval.json").read_text()
    )
    result = evaluate(agent_policy(net), RECIPE.env, episodes=20, batch_size=20)
    assert result["returns"] == pytest.approx(recorded["returns"][:20], abs=1e-4)
