import json
import math
from dataclasses import replace

import pytest
import torch

from rl_mapping import checkpoint
from rl_mapping.config import ArchConfig, EnvConfig, TrainApp, TrainConfig
from rl_mapping.learners.a2c import a2c_loss, nstep_returns, train
from rl_mapping.learners.learner import learning_rate, make_net
from tests.helpers import tiny_app


def test_nstep_returns_by_hand():
    rewards = torch.tensor([[1.0], [2.0], [3.0]])
    no_done = torch.zeros(3, 1, dtype=torch.bool)
    # R2 = 3 + .5·10 = 8, R1 = 2 + .5·8 = 6, R0 = 1 + .5·6 = 4
    got = nstep_returns(rewards, no_done, torch.tensor([10.0]), 0.5)
    assert got[:, 0].tolist() == [4.0, 6.0, 8.0]


def test_nstep_returns_across_an_episode_end():
    rewards = torch.tensor([[1.0, 1.0], [2.0, 2.0], [3.0, 3.0]])
    dones = torch.tensor([[False, False], [True, False], [False, False]])
    got = nstep_returns(rewards, dones, torch.tensor([10.0, 10.0]), 0.5)
    # env 0 ends after step 1: R1 = 2 (no bootstrap, no later reward), R0 = 1 + .5·2 = 2;
    # R2 = 3 + .5·10 = 8 belongs to the next episode.
    assert got[:, 0].tolist() == [2.0, 2.0, 8.0]
    assert got[:, 1].tolist() == [4.0, 6.0, 8.0]
    # a done at the last step drops the bootstrap: 300-step limit as terminal (paper)
    last = torch.tensor([[False], [False], [True]])
    assert nstep_returns(rewards[:, :1], last, torch.tensor([10.0]), 0.5)[:, 0].tolist() == [
        2.75,
        3.5,
        3.0,
    ]


def test_loss_terms_by_hand():
    logits = torch.log(torch.tensor([[0.25, 0.75]]))
    values = torch.tensor([1.0])
    loss, stats = a2c_loss(logits, values, torch.tensor([1]), torch.tensor([3.0]), 0.5, 0.1)
    entropy = -(0.25 * math.log(0.25) + 0.75 * math.log(0.75))
    assert stats["policy"].item() == pytest.approx(-math.log(0.75) * 2.0)
    assert stats["value"].item() == pytest.approx(4.0)
    assert stats["entropy"].item() == pytest.approx(entropy)
    assert loss.item() == pytest.approx(-math.log(0.75) * 2 + 0.5 * 4 - 0.1 * entropy)


def test_one_update_lowers_the_loss_on_a_fixed_batch():
    app = TrainApp(env=EnvConfig(size=5), arch=ArchConfig(name="mlp"))
    net = make_net(app, "cpu")
    gen = torch.Generator().manual_seed(0)
    obs = torch.rand(64, 2, 9, 9, generator=gen) * 2 - 1
    actions = torch.randint(4, (64,), generator=gen)
    returns = torch.rand(64, generator=gen) * 10
    optimizer = torch.optim.Adam(net.parameters(), lr=1e-3)

    def loss():
        return a2c_loss(*net(obs), actions, returns, 1.0, 0.001)[0]

    before = loss()
    optimizer.zero_grad()
    before.backward()
    optimizer.step()
    assert loss().item() < before.item()


def test_learning_rate_schedule():
    cfg = TrainConfig(lr=1e-4, lr_decay=0.5, lr_decay_every=5000)
    assert learning_rate(cfg, 0) == 1e-4
    assert learning_rate(cfg, 4999) == 1e-4
    assert learning_rate(cfg, 5000) == 5e-5
    assert learning_rate(cfg, 10000) == 2.5e-5


def test_short_run_checkpoints_and_resume_continues_exactly(tmp_path):
    _, straight = train(tiny_app(), tmp_path / "a")
    assert straight["episodes_trained"] == 32 and straight["updates"] == 32 * 20 // (8 * 5)
    final = checkpoint.load(tmp_path / "a" / "checkpoints" / "final.pt")
    assert final["episode"] == 32 and len(final["history"]) == 32
    assert {"model", "optimizer", "scheduler", "rng", "config", "episode"} <= set(final)
    assert len(json.loads((tmp_path / "a" / "train_returns.json").read_text())["returns"]) == 32

    train(tiny_app(episodes=16), tmp_path / "b")
    _, resumed = train(tiny_app(resume=True), tmp_path / "b")
    assert resumed["episodes_trained"] == 32
    other = checkpoint.load(tmp_path / "b" / "checkpoints" / "final.pt")
    assert other["history"] == final["history"]
    for key, value in final["model"].items():
        assert torch.equal(value, other["model"][key]), key


def test_a_resumed_run_counts_the_training_seconds_of_every_process(tmp_path):
    train(tiny_app(episodes=16), tmp_path)
    first = checkpoint.load(tmp_path / "checkpoints" / "final.pt")["train_seconds"]
    _, resumed = train(tiny_app(resume=True), tmp_path)
    last = checkpoint.load(tmp_path / "checkpoints" / "final.pt")["train_seconds"]
    assert 0 < first < resumed["train_seconds"]
    assert last == pytest.approx(resumed["train_seconds"], abs=0.5)  # saved in the same finish


def test_held_out_evaluations_during_training_leave_the_training_unchanged(tmp_path):
    """The paper profile evaluates every 500 episodes: its learner must be the one trained
    without them (the evaluations use their own env and noise)."""
    plain, _ = train(tiny_app(episodes=16), tmp_path / "plain")
    watched, summary = train(tiny_app(episodes=16, eval_every=8, eval_maps=4), tmp_path / "w")
    assert [e["episode"] for e in summary["evals"]] == [8, 16]
    for (name, a), b in zip(plain.state_dict().items(), watched.state_dict().values(), strict=True):
        assert torch.equal(a, b), name


def test_resume_refuses_another_env(tmp_path):
    train(tiny_app(episodes=8), tmp_path)
    app = tiny_app(resume=True)
    app = replace(app, env=replace(app.env, size=7))
    with pytest.raises(checkpoint.CheckpointError, match=r"env\.size=6.*7"):
        train(app, tmp_path)


@pytest.mark.slow
def test_mlp_learns_to_beat_random_on_a_small_grid(tmp_path):
    """Passes only when learning works: 2000 episodes of an 8×8 map (about 15 s of CPU)."""
    from rl_mapping.learners.acting import agent_policy
    from rl_mapping.policies.evaluation import evaluate
    from rl_mapping.policies.registry import make_policy

    env = EnvConfig(size=8, episode_length=50)
    app = TrainApp(
        env=env,
        arch=ArchConfig(name="mlp"),
        train=TrainConfig(
            episodes=2000,
            num_envs=16,
            n_steps=10,
            lr=1e-3,
            lr_decay_every=10**6,
            eval_episodes=0,
            progress=False,
            checkpoint_every=10**6,
        ),
        seed=0,
        device="cpu",
    )
    net, _ = train(app, tmp_path)
    agent = evaluate(agent_policy(net), env, 500)
    rand = evaluate(make_policy("random"), env, 500)
    assert agent["ci95"][0] > rand["ci95"][1] + 3, (agent["mean"], rand["mean"])
    assert agent["mean"] > 1.3 * rand["mean"]


@pytest.mark.slow
@pytest.mark.parametrize("option", [{"autocast": "bf16"}, {"compile": True}])
def test_speed_options_train_the_same_net(tmp_path, option):
    """train.autocast=bf16 and train.compile run the same learner. compile only fuses: its
    weights match the default run's to float rounding. bf16 rounds the forward pass: its
    weights move from the start, stay finite, and its logits stay within bf16 precision."""
    plain, _ = train(tiny_app(episodes=8), tmp_path / "plain")
    fast, _ = train(tiny_app(episodes=8, **option), tmp_path / "fast")
    start = make_net(tiny_app(), "cpu")
    for (name, a), b, s in zip(
        plain.state_dict().items(),
        fast.state_dict().values(),
        start.state_dict().values(),
        strict=True,
    ):
        assert torch.isfinite(b).all() and not torch.equal(b, s), name
        if "compile" in option:
            assert torch.allclose(a, b, atol=1e-5), name
    obs = torch.rand(8, 2, 11, 11) * 2 - 1
    with torch.no_grad(), torch.autocast("cpu", torch.bfloat16):
        low = start(obs)[0].float()
    assert torch.allclose(low, start(obs)[0], atol=0.05)


@pytest.fixture
def one_thread():
    """torch on one thread for this test, restored after."""
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(threads)


@pytest.mark.parametrize("arch", ["mlp", "cnn"])
def test_learners_trained_together_equal_each_trained_alone(tmp_path, arch, one_thread):
    """S learners in one batch (one env of S·num_envs rows) are bit for bit S lone runs, on
    one thread. With two, the MLP's weights differed in the last bits on a 2-core AMD EPYC
    (2026-12-20; not on the Intel Xeons before). A threaded kernel may split a reduction
    by its operands' shape or layout, and the batch's rows are slices of a bigger tensor."""
    from rl_mapping.learners.a2c import train_many

    env = EnvConfig(size=19, episode_length=12) if arch == "cnn" else None
    base = tiny_app(env, episodes=4, num_envs=1, n_steps=5, checkpoint_every=2)
    base = replace(base, arch=ArchConfig(name=arch, hidden=32))
    apps = [replace(base, seed=s) for s in (3, 5, 8)]
    together = train_many(apps, [tmp_path / f"together{s}" for s in range(3)])
    for s, app in enumerate(apps):
        alone_net, alone = train(app, tmp_path / f"alone{s}")
        assert alone["updates"] == together[s][1]["updates"] > 5
        weights = alone_net.state_dict().items(), together[s][0].state_dict().values()
        for (name, a), b in zip(*weights, strict=True):
            assert torch.equal(a, b), (s, name)
        returns = [
            json.loads((tmp_path / f"{kind}{s}" / "train_returns.json").read_text())["returns"]
            for kind in ("alone", "together")
        ]
        assert returns[0] == returns[1]
    assert len({tuple(net.policy.bias.tolist()) for net, _ in together}) == 3  # own seeds
    with pytest.raises(ValueError, match="seed only"):
        train_many([apps[0], replace(apps[1], train=replace(base.train, lr=1e-3))], [tmp_path] * 2)


def test_the_paper_profile_trains_what_the_paper_trained():
    """conf/train/paper.yaml resolved equals the paper's Training Details (docs/SPEC.md)."""
    from hydra import compose, initialize_config_dir

    from rl_mapping.compose import validate
    from rl_mapping.experiments.reproduce import profile_budgets
    from tests.helpers import ROOT

    with initialize_config_dir(str(ROOT / "conf"), version_base="1.3"):
        app = validate(compose("config"), TrainApp)
    t = app.train
    assert (t.num_envs, t.n_steps, t.gamma, t.lr, t.lr_decay, t.lr_decay_every) == (
        1,
        20,
        0.99,
        1e-4,
        0.5,
        5000,
    )
    assert (t.max_grad_norm, t.entropy_coef, t.value_coef, t.episodes) == (50.0, 0.001, 1.0, 10_000)
    assert not t.bootstrap_at_time_limit and app.algo.name == "a2c"
    # one env, 300-step episodes, 20-step rollouts: 150,000 updates of 20 samples
    assert t.episodes * app.env.episode_length // (t.n_steps * t.num_envs) == 150_000
    for arch in ("mlp", "cnn"):
        assert profile_budgets("paper", "cpu")[arch].num_envs == 1
    assert profile_budgets("quick", "cpu")["mlp"].num_envs == 16  # ours, labelled so


def test_the_notebook_window_is_training_episodes_12400_to_12500():
    from rl_mapping.experiments.tables import notebook_window
    from rl_mapping.learners.learner import notebook_window_mean

    history = [0.0] * 12_400 + [1.0] * 100 + [5.0] * 7_500  # a released run's 20k episodes
    assert notebook_window_mean(history) == 1.0
    assert notebook_window_mean(history[:12_499]) is None  # too short: not reported
    assert notebook_window([{"notebook_window_mean": 1.0}, {"notebook_window_mean": 3.0}]) == 2.0
    assert notebook_window([{"notebook_window_mean": 1.0}, {}]) is None


@pytest.mark.parametrize("channel", ["time_channel", "visited_channel", "coord_channels"])
def test_an_agent_with_extra_channels_asks_for_them_when_evaluated(tmp_path, channel):
    from rl_mapping.learners.loading import load_agent

    env = EnvConfig(size=6, episode_length=20, **{channel: True})
    train(tiny_app(env, episodes=8), tmp_path)
    with pytest.raises(checkpoint.CheckpointError, match=rf"add env\.{channel}=true"):
        load_agent(str(tmp_path), EnvConfig(size=6, episode_length=20), "cpu")
    net, _, _ = load_agent(str(tmp_path), env, "cpu")
    channels = 4 if channel == "coord_channels" else 3  # coordinates take two channels
    assert net.trunk[1].in_features == channels * 11 * 11


def test_seeds_trained_in_one_batch_count_its_wall_time_once():
    from rl_mapping.experiments.tables import by_arch_minutes, train_seconds

    batch = [{"train_seconds": 600.0, "learners_in_batch": 3}] * 3  # one batch of 3 seeds
    assert train_seconds(batch) == 600.0
    assert train_seconds([{"train_seconds": 60.0}, {"train_seconds": 30.0}]) == 90.0  # in turn
    assert by_arch_minutes({"train_minutes_by_arch": {"mlp": 10.0, "cnn": 0.0}}) == ": MLP 10 min"


def test_a_learned_row_times_its_held_out_curve_to_the_marks():
    from rl_mapping.experiments.tables import curve, curve_line

    evals = [{"return": 200.0, "train_seconds": 60.0}, {"return": 260.0, "train_seconds": 120.0}]
    got = curve([{"evals": evals}, {"evals": evals[:1]}])
    assert got["time_to"] == {"myopic": [120.0, None], "frontier_classic": [None, None]}
    assert got["best_eval"] == [260.0, 200.0]
    line = curve_line({"approach": "mlp", **got})
    assert line is not None and "myopic (251): 2 min, never" in line and "best point 260.0" in line
    assert curve([{"evals": evals}, {}]) == {}  # a seed without a curve: no line


def test_tensorboard_steps_carry_on_across_a_resume_for_every_tag(tmp_path):
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    from rl_mapping.learners.tb import Logger

    def steps(folder) -> dict[str, list[int]]:
        acc = EventAccumulator(str(folder)).Reload()
        return {tag: [e.step for e in acc.Scalars(tag)] for tag in acc.Tags()["scalars"]}

    straight = Logger(tmp_path / "a", {})
    train(tiny_app(episodes=64), tmp_path / "a", straight)
    straight.close()
    first, second = Logger(tmp_path / "b" / "first", {}), Logger(tmp_path / "b" / "second", {})
    train(tiny_app(episodes=32), tmp_path / "b", first)
    first.close()
    train(tiny_app(episodes=64, resume=True), tmp_path / "b", second)
    second.close()
    whole, before, after = (
        steps(tmp_path / "a"),
        steps(tmp_path / "b/first"),
        steps(tmp_path / "b/second"),
    )
    assert {"charts/sps", "charts/lr", "charts/grad_norm", "charts/episode_return"} <= set(whole)
    assert any(tag.startswith("losses/") for tag in whole)
    for tag, all_steps in whole.items():
        assert before[tag] + after[tag] == all_steps, tag  # the resumed curve goes on
        assert min(after[tag]) > max(before[tag]), tag
