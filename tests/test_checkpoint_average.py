"""Tail averaging (`train.average_last`): the mean of a run's last saves is its agent."""

from dataclasses import replace

import pytest
import torch

from rl_mapping import checkpoint
from rl_mapping.config import ConfigError, EnvConfig, TrainConfig
from rl_mapping.experiments.runs import train_run
from rl_mapping.learners.loading import load_agent
from tests.helpers import tiny_app


def _save(path, weight, steps, config=None, episode=1):
    config = config or {"seed": 0, "device": "cpu", "train": {"episodes": 9, "lr": 1e-4}}
    state = {"w": torch.tensor(weight), "steps": torch.tensor(steps)}
    checkpoint.save(path, {"config": config, "model": state, "episode": episode})
    return path


def test_the_average_is_the_mean_weight_by_weight_worked_by_hand(tmp_path):
    a = _save(tmp_path / "a.pt", [1.0, 2.0], 3, episode=4)
    b = _save(tmp_path / "b.pt", [3.0, 6.0], 3, episode=8)
    state = checkpoint.load(checkpoint.average([a, b], tmp_path / "avg.pt"))
    assert state["model"]["w"].tolist() == [2.0, 4.0]
    assert state["model"]["steps"].item() == 3  # equal integer buffers kept as they are
    assert state["averaged"] == [4, 8] and state["episode"] == 8


def test_saves_of_another_run_or_with_differing_integer_buffers_are_refused(tmp_path):
    a = _save(tmp_path / "a.pt", [1.0], 3)
    other = {"seed": 0, "device": "cpu", "train": {"episodes": 9, "lr": 3e-4}}
    with pytest.raises(checkpoint.CheckpointError, match="cannot average with .*train.lr"):
        checkpoint.average([a, _save(tmp_path / "b.pt", [1.0], 3, other)], tmp_path / "x.pt")
    with pytest.raises(checkpoint.CheckpointError, match="differ in steps"):
        checkpoint.average([a, _save(tmp_path / "c.pt", [1.0], 4)], tmp_path / "x.pt")
    carried_on = {"seed": 0, "device": "auto", "train": {"episodes": 18, "lr": 1e-4}}
    checkpoint.average([a, _save(tmp_path / "d.pt", [1.0], 3, carried_on)], tmp_path / "x.pt")


@pytest.mark.parametrize(
    "train, allowed",
    [(dict(average_last=1), r"0 \(the final weights\)"), (dict(average_last=5), "at most")],
)
def test_average_counts_that_cannot_be_met_are_refused_by_name(train, allowed):
    with pytest.raises(ConfigError, match=f"train.average_last.*{allowed}"):
        TrainConfig(keep_checkpoints=3, **train)


def test_a_run_with_average_last_is_evaluated_and_loaded_as_its_saves_mean(tmp_path):
    app = tiny_app(episodes=24, keep_checkpoints=0, eval_episodes=4, average_last=3)
    result = train_run(app, tmp_path / "run")
    folder = tmp_path / "run" / checkpoint.CHECKPOINT_DIR
    assert result["averaged"] == [8, 16, 24]
    saves = [
        checkpoint.load(folder / name)["model"]
        for name in ("episode_000000008.pt", "episode_000000016.pt", checkpoint.FINAL)
    ]
    net, _, file = load_agent(str(tmp_path / "run"), app.env, "cpu")
    assert file.name == checkpoint.AVERAGED
    for key, value in net.state_dict().items():
        if value.is_floating_point():
            torch.testing.assert_close(value, sum(s[key] for s in saves) / 3)
    # resumed at its end with the averaging off: the run's agent is its final weights again
    off = replace(app, train=replace(app.train, average_last=0, resume=True))
    assert "averaged" not in train_run(off, tmp_path / "run")
    assert not (folder / checkpoint.AVERAGED).exists()
    assert (
        load_agent(str(tmp_path / "run"), EnvConfig(size=6, episode_length=20), "cpu")[2].name
        == checkpoint.FINAL
    )


def test_a_run_too_short_to_save_twice_warns_and_keeps_its_final_weights(tmp_path, capsys):
    app = tiny_app(episodes=8, eval_episodes=2, average_last=3)
    result = train_run(app, tmp_path / "run")
    assert "averaged" not in result and "saved 1 time(s)" in capsys.readouterr().out
    assert not (tmp_path / "run" / checkpoint.CHECKPOINT_DIR / checkpoint.AVERAGED).exists()
