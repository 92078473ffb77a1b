"""rl_mapping/checkpoint.py: which checkpoint a run dir means, and a broken one said aloud."""

import os
import pickle
import subprocess
import sys
from dataclasses import replace

import pytest
import torch

from rl_mapping import checkpoint
from rl_mapping.config import ConfigError, EnvConfig, TrainConfig
from rl_mapping.hardware import resolve_device
from rl_mapping.learners import a2c
from rl_mapping.learners.loading import load_agent
from rl_mapping.run.runs import train_run
from tests.helpers import ROOT, tiny_app


def save_at(folder, name: str, episode: int) -> None:
    checkpoint.save(folder / checkpoint.CHECKPOINT_DIR / name, {"episode": episode, "update": 0})


def _save(path, weight, steps, config=None, episode=1):
    config = config or {"seed": 0, "device": "cpu", "train": {"episodes": 9, "lr": 1e-4}}
    state = {"w": torch.tensor(weight), "steps": torch.tensor(steps)}
    checkpoint.save(path, {"config": config, "model": state, "episode": episode})
    return path


class Exploit:
    def __reduce__(self):
        return (os.system, (f"touch {self.marker}",))


def run(*args, check=True):
    proc = subprocess.run(
        [sys.executable, *args], cwd=ROOT, capture_output=True, text=True, timeout=300
    )
    assert not check or proc.returncode == 0, proc.stderr
    return proc


def test_a_run_dir_means_its_final_checkpoint(tmp_path):
    (tmp_path / checkpoint.CHECKPOINT_DIR).mkdir()
    save_at(tmp_path, "episode_000000008.pt", 8)
    save_at(tmp_path, checkpoint.FINAL, 16)
    assert checkpoint.resolve(tmp_path).name == checkpoint.FINAL


def test_a_truncated_final_checkpoint_is_an_error_not_an_older_one_in_silence(tmp_path):
    (tmp_path / checkpoint.CHECKPOINT_DIR).mkdir()
    save_at(tmp_path, "episode_000000008.pt", 8)
    save_at(tmp_path, checkpoint.FINAL, 16)
    final = tmp_path / checkpoint.CHECKPOINT_DIR / checkpoint.FINAL
    final.write_bytes(final.read_bytes()[:40])  # cut short, as by a full disk
    with pytest.raises(checkpoint.CheckpointError, match=r"final.pt is unreadable.*episode_0+8"):
        checkpoint.resolve(tmp_path)
    older = tmp_path / checkpoint.CHECKPOINT_DIR / "episode_000000008.pt"
    assert checkpoint.resolve(older) == older  # named by its path, it is used
    assert torch.load(older)["episode"] == 8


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


def test_corrupt_and_truncated_checkpoints_name_the_file_and_resume_falls_back(tmp_path):
    a2c.train(tiny_app(episodes=16), tmp_path)
    good = checkpoint.episode_path(tmp_path, 8)
    assert good.is_file()
    final = tmp_path / "checkpoints" / "final.pt"
    data = final.read_bytes()
    final.write_bytes(data[: len(data) // 2])  # truncated
    with pytest.raises(checkpoint.CheckpointError, match="final.pt cannot be read"):
        checkpoint.load(final)
    junk = tmp_path / "junk.pt"
    junk.write_bytes(os.urandom(1000))
    with pytest.raises(checkpoint.CheckpointError, match="junk.pt"):
        checkpoint.load(junk)
    path, state = checkpoint.load_latest(tmp_path)
    assert path == good and state["episode"] == 8
    plain = tmp_path / "plain.pt"
    torch.save({"model": {}}, plain)
    with pytest.raises(checkpoint.CheckpointError, match="not an rl-mapping checkpoint"):
        checkpoint.load(plain)


@pytest.mark.filterwarnings("ignore:Detected pickle protocol")
def test_a_pickle_that_would_run_code_is_refused(tmp_path):
    marker = tmp_path / "pwned"
    Exploit.marker = marker
    evil = tmp_path / "evil.pt"
    evil.write_bytes(pickle.dumps({"format": checkpoint.FORMAT, "model": Exploit()}))
    with pytest.raises(checkpoint.CheckpointError, match="evil.pt"):
        checkpoint.load(evil)
    assert not marker.exists()


def test_the_newest_checkpoint_wins_whatever_its_name(tmp_path):
    app = tiny_app(episodes=16, checkpoint_every=8, keep_checkpoints=0)
    a2c.train(app, tmp_path)  # final.pt at episode 16, episode_000000008.pt
    resumed = replace(app, train=replace(app.train, episodes=40, resume=True))
    state = checkpoint.load(tmp_path / "checkpoints" / "final.pt")
    # the resumed run writes episode_24/32 and a new final at 40; fake an interrupted one
    # at 32 by removing the new final: episode_32 must win over an older final
    a2c.train(resumed, tmp_path)
    (tmp_path / "checkpoints" / "final.pt").unlink()
    checkpoint.save(tmp_path / "checkpoints" / "final.pt", state)  # the old final (16)
    order = [p.name for p in checkpoint.candidates(tmp_path)]
    assert order[0] == "episode_000000032.pt" and order.index("final.pt") > 0
    assert checkpoint.resolve(tmp_path).name == "episode_000000032.pt"


def test_only_the_newest_episode_checkpoints_are_kept(tmp_path):
    a2c.train(tiny_app(episodes=48, checkpoint_every=8, keep_checkpoints=2), tmp_path)
    names = sorted(p.name for p in (tmp_path / "checkpoints").iterdir())
    assert names == ["episode_000000032.pt", "episode_000000040.pt", "final.pt"]


@pytest.mark.slow
def test_checkpoints_without_their_parts_and_cuda_on_a_cpu_build_are_one_line(tmp_path):
    checkpoint.save(tmp_path / "bare.pt", {"model": {}})
    with pytest.raises(checkpoint.CheckpointError, match="lacks config, episode"):
        checkpoint.load(tmp_path / "bare.pt")
    if not torch.cuda.is_available():
        with pytest.raises(ConfigError, match="sees no CUDA GPU"):
            resolve_device("cuda:0")
        proc = run("evaluate.py", "policy=random", "eval.device=cuda", check=False)
        assert proc.returncode == 2 and len(proc.stderr.strip().splitlines()) == 1
    with pytest.raises(ConfigError, match="device"):
        from rl_mapping.config import check_device

        check_device("cuda:abc")


def test_checkpoint_paths_that_are_not_files_and_bad_configs_name_the_file(tmp_path):
    loop = tmp_path / "loop.pt"
    loop.symlink_to(loop)
    with pytest.raises(checkpoint.CheckpointError, match="symlink loop"):
        checkpoint.load(loop)
    with pytest.raises(checkpoint.CheckpointError, match="does not exist"):
        checkpoint.load(tmp_path / "none.pt")
    bad = tmp_path / "bad.pt"
    checkpoint.save(bad, {"config": {"env": {"size": -3}}, "model": {}, "episode": 0})
    with pytest.raises(checkpoint.CheckpointError, match=f"{bad} holds a bad config: env.size"):
        load_agent(str(bad), EnvConfig(), "cpu")
