"""The trained agents shipped in models/ load and run (TRAIN=0 of make reproduce-table)."""

from pathlib import Path

import pytest

from rl_mapping.acting import agent_policy
from rl_mapping.config import EnvConfig
from rl_mapping.evaluation import evaluate, load_agent

MODELS = Path(__file__).resolve().parent.parent / "models"


def shipped(arch: str) -> list[Path]:
    """The folders TRAIN=0 evaluates for `arch`: one per training seed, or one."""
    return sorted((MODELS / arch).glob("seed*")) or [MODELS / arch]


@pytest.mark.parametrize("arch", ["mlp", "cnn"])
def test_shipped_checkpoints_evaluate_and_reproduce_their_runs(arch):
    """Every shipped seed loads and runs, far above random; one shipped with its run's
    eval.json gives, map for map, the returns that run recorded (its first 10 held-out maps)."""
    import json

    for folder in shipped(arch):
        net, app, file = load_agent(str(folder), EnvConfig(), "cpu")
        assert app.arch.name == arch and app.train.episodes == 10_000
        result = evaluate(agent_policy(net), EnvConfig(), episodes=10, batch_size=10)
        assert result["mean"] > 120  # a trained agent, far above random (92 on average)
        record = folder / "eval.json"
        if record.is_file():
            recorded = json.loads(record.read_text())["returns"][:10]
            assert result["returns"] == pytest.approx(recorded, abs=1e-4), folder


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
