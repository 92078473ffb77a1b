"""Ensembles (nets.Ensemble, evaluation.load_agent on a dir with an ensemble.json): the mean
of the members' logits by hand, one member's ensemble is that member map for map, and bad
ensemble files are refused naming what is wrong."""

import json
from dataclasses import replace
from pathlib import Path

import pytest
import torch

from rl_mapping import checkpoint
from rl_mapping.checkpoint import CheckpointError
from rl_mapping.config import EnvConfig, PPOConfig, TrainApp
from rl_mapping.learners.acting import agent_policy
from rl_mapping.learners.loading import load_agent, write_ensemble
from rl_mapping.learners.nets import Ensemble
from rl_mapping.policies.evaluation import evaluate
from tests.helpers import ROOT

MODELS = Path(__file__).resolve().parents[2] / "models"


class Constant(torch.nn.Module):
    def __init__(self, logits, value):
        super().__init__()
        self.logits, self.value = torch.tensor(logits), torch.tensor(value)

    def forward(self, obs):
        B = obs.shape[0]
        return self.logits.expand(B, -1), self.value.expand(B)


def test_the_ensemble_averages_its_members_logits_and_values():
    ensemble = Ensemble([Constant([0.0, 2.0, 4.0], 1.0), Constant([2.0, 0.0, -4.0], 3.0)])
    logits, value = ensemble(torch.zeros(5, 2, 3, 3))
    assert logits.shape == (5, 3) and value.shape == (5,)
    assert torch.equal(logits[0], torch.tensor([1.0, 1.0, 0.0]))  # (0+2)/2, (2+0)/2, (4−4)/2
    assert torch.equal(value, torch.full((5,), 2.0))
    # π ∝ the geometric mean of the members' policies: softmax of the mean logits
    p = torch.softmax(torch.tensor([[0.0, 2.0, 4.0], [2.0, 0.0, -4.0]]), 1)
    geometric = (p[0] * p[1]).sqrt()
    assert torch.allclose(torch.softmax(logits[0], 0), geometric / geometric.sum())


def test_an_ensemble_dir_loads_its_members_and_one_member_acts_as_itself(tmp_path):
    from rl_mapping.experiments.beyond import RECIPE

    member = MODELS / "dart" / "seed0"
    write_ensemble(tmp_path / "one", [member])
    text = json.loads((tmp_path / "one" / "ensemble.json").read_text())
    assert not Path(text["members"][0]).is_absolute()  # relative: the folders move together
    alone, app, _ = load_agent(str(member), RECIPE.env, "cpu")
    one, app_one, file = load_agent(str(tmp_path / "one"), RECIPE.env, "cpu")
    assert isinstance(one, Ensemble) and file.name == "ensemble.json" and app_one == app
    a = evaluate(agent_policy(alone), RECIPE.env, episodes=8, batch_size=8)
    b = evaluate(agent_policy(one), RECIPE.env, episodes=8, batch_size=8)
    assert a["returns"] == pytest.approx(b["returns"], abs=1e-4)
    two, _, _ = load_agent(
        str(write_ensemble(tmp_path / "two", [member, member]).parent), RECIPE.env, "cpu"
    )
    assert len(two.members) == 2


def test_bad_ensembles_are_refused_naming_the_file_or_the_difference(tmp_path):
    from rl_mapping.experiments.beyond import RECIPE

    (tmp_path / "bad").mkdir()
    (tmp_path / "bad" / "ensemble.json").write_text('{"members": []}')
    with pytest.raises(CheckpointError, match="is not an ensemble file"):
        load_agent(str(tmp_path / "bad"), RECIPE.env, "cpu")
    (tmp_path / "bad" / "ensemble.json").write_text("{not json")
    with pytest.raises(CheckpointError, match="is not an ensemble file"):
        load_agent(str(tmp_path / "bad"), RECIPE.env, "cpu")
    write_ensemble(tmp_path / "gone", [tmp_path / "no_such_run"])
    with pytest.raises(CheckpointError, match="no_such_run"):
        load_agent(str(tmp_path / "gone"), RECIPE.env, "cpu")
    # members must face the same env: the paper's MLP reads two channels, not the recipe's five
    write_ensemble(tmp_path / "mixed", [MODELS / "dart" / "seed0", MODELS / "mlp" / "seed0"])
    with pytest.raises(CheckpointError, match="env"):
        load_agent(str(tmp_path / "mixed"), RECIPE.env, "cpu")


def test_fine_tuning_from_an_ensemble_is_refused(tmp_path):
    from dataclasses import replace
    from types import SimpleNamespace

    from rl_mapping.config import PPOConfig
    from rl_mapping.experiments.beyond import RECIPE
    from rl_mapping.learners.resuming import start_from

    folder = write_ensemble(tmp_path / "ens", [MODELS / "dart" / "seed0"]).parent
    app = replace(RECIPE, algo=PPOConfig(init=str(folder)))
    with pytest.raises(CheckpointError, match="is an ensemble: start from one of its members"):
        start_from(SimpleNamespace(app=app, net=None), "cpu")


def test_ensembles_that_nest_or_grow_without_bound_are_refused(tmp_path):
    member = ROOT / "models" / "mlp" / "seed0"
    (tmp_path / "self").mkdir()
    (tmp_path / "self" / "ensemble.json").write_text(json.dumps({"members": ["."]}))
    write_ensemble(tmp_path / "a", [member])
    (tmp_path / "b").mkdir()
    (tmp_path / "b" / "ensemble.json").write_text(json.dumps({"members": ["../a"]}))
    for folder in ("self", "b"):
        with pytest.raises(checkpoint.CheckpointError, match="is an ensemble itself"):
            load_agent(str(tmp_path / folder), EnvConfig(), "cpu")
    many = {"members": [str(member)] * 33}
    (tmp_path / "many").mkdir()
    (tmp_path / "many" / "ensemble.json").write_text(json.dumps(many))
    with pytest.raises(checkpoint.CheckpointError, match="at most 32"):
        load_agent(str(tmp_path / "many"), EnvConfig(), "cpu")


def test_an_init_of_another_env_names_every_key_and_no_evaluate_option(tmp_path):
    app = TrainApp(algo=PPOConfig(init=str(ROOT / "models" / "dart" / "seed0")))
    app = replace(app, arch=replace(app.arch, name="egocentric"), device="cpu")
    from rl_mapping.learners.resuming import init_weights

    with pytest.raises(checkpoint.CheckpointError) as err:
        init_weights(app, "cpu")
    message = str(err.value)
    assert message.startswith("algo.init")
    assert "env.time_channel=true env.bump_channel=true env.visited_channel=true" in message
    assert "policy.transfer" not in message


def test_an_ensemble_of_agents_with_a_planner_prior_is_refused(tmp_path):
    from dataclasses import replace

    from rl_mapping.config import PPOConfig
    from rl_mapping.learners.a2c import train_many
    from rl_mapping.learners.ppo import update
    from tests.helpers import tiny_app

    app = replace(tiny_app(episodes=8), algo=PPOConfig(prior="sweep"))
    train_many([app], [tmp_path / "run"], update_fn=update)
    write_ensemble(tmp_path / "team", [tmp_path / "run"])
    with pytest.raises(CheckpointError, match="planner prior"):
        load_agent(str(tmp_path / "team"), app.env, "cpu")
