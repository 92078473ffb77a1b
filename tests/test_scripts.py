"""train.py and evaluate.py as a user runs them (Hydra, subprocess)."""

import json
import subprocess
import sys

import pytest

from tests.helpers import ROOT, TINY

TINY = [*TINY, "train.episodes=32", "train.image_every=8", "train.eval_episodes=20"]


TINY_ENV = ["env.size=6", "env.episode_length=20"]  # the tiny checkpoint's env (TINY's)


def run(script, *args, check=True):
    proc = subprocess.run(
        [sys.executable, str(ROOT / script), *args], cwd=ROOT, capture_output=True, text=True
    )
    if check and proc.returncode != 0:
        raise AssertionError(proc.stdout + proc.stderr)
    return proc


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    run_dir = tmp_path_factory.mktemp("train") / "run"
    proc = run("train.py", *TINY, f"hydra.run.dir={run_dir}")
    assert "last 32 training episodes" in proc.stdout  # not "100" after 32 episodes
    return run_dir


@pytest.mark.slow  # subprocess runs of train.py and evaluate.py
def test_train_writes_tensorboard_checkpoints_and_eval(trained):
    assert list(trained.glob("events.out.tfevents.*"))
    assert (trained / "checkpoints" / "final.pt").is_file()
    assert (trained / "checkpoints" / "episode_000000008.pt").is_file()
    result = json.loads((trained / "eval.json").read_text())
    assert result["episodes"] == 20 and len(result["returns"]) == 20
    assert result["config"]["env"]["size"] == 6 and "last100_mean" in result

    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    events = EventAccumulator(str(trained), size_guidance={"images": 0}).Reload()
    tags = events.Tags()
    for tag in (
        "charts/episode_return",
        "charts/sps",
        "charts/lr",
        "losses/policy",
        "losses/value",
        "losses/entropy",
    ):
        assert tag in tags["scalars"], tag
    assert "maps/truth_and_belief" in tags["images"]


@pytest.mark.slow  # subprocess runs of train.py and evaluate.py
def test_fresh_run_refuses_to_overwrite_and_resume_continues(trained):
    proc = run("train.py", *TINY, f"hydra.run.dir={trained}", check=False)
    assert proc.returncode == 2 and "train.resume=true" in proc.stderr
    proc = run(
        "train.py", *TINY, "train.episodes=40", "train.resume=true", f"hydra.run.dir={trained}"
    )
    assert "resumed from" in proc.stdout and "at episode 32" in proc.stdout
    assert json.loads((trained / "eval.json").read_text())["episodes_trained"] == 40


@pytest.mark.slow  # subprocess runs of train.py and evaluate.py
def test_evaluate_checkpoint_and_mismatch(trained, tmp_path):
    proc = run(
        "evaluate.py",
        "policy=checkpoint",
        f"policy.path={trained}",
        *TINY_ENV,
        "eval.episodes=10",
        f"hydra.run.dir={tmp_path}",
    )
    assert "mlp (sampled): " in proc.stdout
    assert json.loads((tmp_path / "eval.json").read_text())["episodes"] == 10
    proc = run(
        "evaluate.py",
        "policy=checkpoint",
        f"policy.path={trained}",
        f"hydra.run.dir={tmp_path}",
        check=False,
    )
    assert proc.returncode == 2
    assert "env.size=6" in proc.stderr and "env.size=25" in proc.stderr


@pytest.mark.slow  # subprocess runs of train.py and evaluate.py
def test_evaluate_baseline_and_bad_inputs(tmp_path):
    proc = run("evaluate.py", "policy=random", "eval.episodes=50", f"hydra.run.dir={tmp_path}")
    assert proc.stdout.startswith("random: ") and "over 50 maps" in proc.stdout
    data = json.loads((tmp_path / "eval.json").read_text())
    for key in (
        "policy",
        "episodes",
        "seed",
        "mean",
        "std",
        "sem",
        "ci95",
        "returns",
        "entropy_curve",
        "coverage",
        "map_accuracy",
        "seconds",
        "config",
        "git",
    ):
        assert key in data, key
    proc = run("evaluate.py", "policy=checkpoint", check=False)
    assert proc.returncode != 0 and "policy.path" in proc.stderr
    proc = run("train.py", "train.lr=-1", check=False)
    assert proc.returncode == 2 and "train.lr=-1.0 is not allowed" in proc.stderr
    proc = run("train.py", "arch=transformer", check=False)
    assert proc.returncode != 0 and "mlp" in proc.stderr and "resnet" in proc.stderr


@pytest.mark.slow  # subprocess runs of train.py and evaluate.py
def test_two_drones_train_and_evaluate_at_other_team_sizes(tmp_path):
    """`python train.py env.num_agents=2` trains; evaluate.py runs the agent with 2 and 4
    drones (policy.transfer) and refuses 1 drone, whose observation lacks a channel."""
    run_dir = tmp_path / "k2"
    run("train.py", *TINY, "env.num_agents=2", "train.episodes=16", f"hydra.run.dir={run_dir}")
    means = {}
    for k in (2, 4):
        out = tmp_path / f"eval{k}"
        args = [f"env.num_agents={k}", "env.size=6", "env.episode_length=20", "eval.episodes=10"]
        transfer = ["policy.transfer=true"] if k != 2 else []
        proc = run("evaluate.py", "policy=checkpoint", f"policy.path={run_dir}", *args,
                   *transfer, f"hydra.run.dir={out}")  # fmt: skip
        data = json.loads((out / "eval.json").read_text())
        assert data["config"]["env"]["num_agents"] == k and "mlp (sampled): " in proc.stdout
        means[k] = data["mean"]
    proc = run("evaluate.py", "policy=checkpoint", f"policy.path={run_dir}", "env.size=6",
               "env.episode_length=20", "policy.transfer=true", check=False)  # fmt: skip
    assert proc.returncode == 2 and "observation channels" in proc.stderr
    proc = run("evaluate.py", "policy=myopic", "env.num_agents=4", "eval.episodes=5",
               f"hydra.run.dir={tmp_path / 'myopic'}")  # fmt: skip
    assert proc.stdout.startswith("myopic: ")


@pytest.mark.slow  # subprocess runs of train.py and evaluate.py
def test_multiagent_table_smoke(tmp_path):
    proc = subprocess.run(
        [sys.executable, "-m", "rl_mapping.experiments.multiagent", "--agents", "1", "2",
         "--episodes", "8",
         "--maps", "10", "--snapshot-maps", "5", "--out", str(tmp_path),
         "--root", str(tmp_path / "runs")],
        cwd=ROOT, capture_output=True, text=True,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    table = json.loads((tmp_path / "multiagent.json").read_text())
    assert table["meta"]["agents"] == [1, 2] and (tmp_path / "multiagent.png").is_file()
    myopic = table["rows"]["myopic"]
    assert myopic[0]["mean"] < myopic[1]["mean"]  # two drones map more than one
    assert "| Myopic |" in (tmp_path / "multiagent.md").read_text()


@pytest.mark.slow  # subprocess runs of train.py and evaluate.py
def test_evaluate_a_checkpoint_with_the_timed_search(trained, tmp_path):
    """The beyond table's first row's overrides, as a user types them (a tiny checkpoint)."""
    proc = run(
        "evaluate.py",
        "policy=checkpoint",
        f"policy.path={trained}",
        *TINY_ENV,
        "eval.episodes=5",
        "policy.search_weight=1",
        "policy.search_weight_final=4",
        "policy.horizon=2",
        "policy.distance_cost=0.3",
        "policy.pull=richest",
        "policy.truncate=true",
        f"hydra.run.dir={tmp_path}",
    )
    assert "horizon-2 search at weight 1 to 4 (richest pull, truncated)" in proc.stdout
    proc = run("evaluate.py", "policy=horizon", "policy.pull=far", check=False)
    assert proc.returncode != 0 and "policy.pull" in proc.stderr and "richest" in proc.stderr


@pytest.mark.slow
def test_evaluate_writes_an_annotated_gif_of_the_chosen_map(tmp_path):
    gif = tmp_path / "sweep.gif"
    proc = run(
        "evaluate.py",
        "policy=sweep",
        "env.size=8",
        "env.episode_length=20",
        "eval.episodes=4",
        "eval.progress=false",
        f"render.gif={gif}",
        "render.episode=2",
        f"hydra.run.dir={tmp_path}",
    )
    from PIL import Image

    image = Image.open(gif)
    assert image.n_frames == 11  # the start, then every second step
    returns = json.loads((tmp_path / "eval.json").read_text())["returns"]
    assert f"(return {returns[2]:.2f})" in proc.stdout  # the GIF's episode is eval.json's
