"""conf/experiment/*.yaml: every recipe composes and validates, and the shipped agents were
trained by the recipe that names them."""

import json
from dataclasses import asdict

import pytest

from rl_mapping.config import ALGOS, TrainApp
from rl_mapping.run.recipes import names, recipe
from tests.helpers import ROOT

SHIPPED = {
    "dart": "models/dart/seed0",
    "dagger_horizon": "models/dagger/seed0",
    "paper_mlp": "models/mlp/seed0",
    "paper_cnn": "models/cnn/seed0",
    "ppo_reward": "models/ppo_reward/seed0",
    "ppo_maze": "models/ppo_maze/seed0",
    "ppo_range": "models/ppo_range/seed0",
}


@pytest.mark.parametrize("name", names())
def test_every_recipe_composes_into_a_valid_config(name):
    app = recipe(name, "train.episodes=2", "seed=3")
    assert app.train.episodes == 2 and app.seed == 3


@pytest.mark.parametrize(("name", "folder"), SHIPPED.items())
def test_a_shipped_agent_was_trained_by_its_recipe(name, folder):
    trained = json.loads((ROOT / folder / "eval.json").read_text())["config"]
    wanted = asdict(recipe(name, "seed=0"))
    ignore = {"resume", "progress", "eval_seed"}  # how it ran, not what it computed
    defaults = asdict(TrainApp())
    defaults["algo"] = asdict(ALGOS[wanted["algo"]["name"]]())
    for group in ("env", "arch", "algo", "train"):
        # a key added since it was trained must be at its default in the recipe, as it was then
        ran = {k: trained[group].get(k, defaults[group].get(k)) for k in wanted[group]}
        same = {k: v for k, v in wanted[group].items() if k not in ignore}
        assert {k: ran[k] for k in same} == same, group


@pytest.mark.parametrize("arch", ["mlp", "cnn", "resnet"])
def test_the_paper_profile_trains_its_recipes_unchanged(arch):
    """PROFILE=paper reads its budgets from conf/experiment/paper_<arch>.yaml, and the run it
    trains is the recipe's own config (so its cache key, and the shipped agents, stay)."""
    from dataclasses import replace

    from rl_mapping.experiments.reproduce import budget_app, profile_budgets

    budget = profile_budgets("paper", "cuda")[arch]
    assert budget_app(arch, 2, budget, "cpu") == replace(
        recipe(f"paper_{arch}", "seed=2"), device="cpu"
    )
    assert profile_budgets("paper", "cpu")["mlp"] == profile_budgets("paper", "cuda")["mlp"]
