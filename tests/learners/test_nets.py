"""nets.py: each architecture's shapes and sizes, the released CNN by hand, CleanRL's
initialisation, the egocentric net on windows and on the multi-scale view."""

from dataclasses import replace

import pytest
import torch

from rl_mapping.config import ArchConfig, EnvConfig, TrainApp
from rl_mapping.env.mapping_env import MappingEnv
from rl_mapping.learners.learner import make_learner
from rl_mapping.learners.nets import ARCHS, build, num_parameters
from tests.helpers import tiny_app


def expected_parameters(name: str, n: int, actions: int = 4) -> int:
    """Counted by hand from the paper's layer list (weights + biases)."""
    w = 2 * n - 1
    heads = 256 * actions + actions + 256 + 1
    if name == "mlp":
        return 2 * w * w * 256 + 256 + heads
    if name == "cnn":
        side = ((w - 3) // 2 + 1 - 4) // 2 + 1 - 8 + 1
        convs = (2 * 32 * 9 + 32) + (32 * 32 * 16 + 32) + (32 * 32 * 64 + 32)
        return convs + 32 * side * side * 256 + 256 + heads
    if name == "resnet":
        conv = 64 * 64 * 9 + 64
        return (2 * 64 * 9 + 64) + 12 * conv + 64 * w * w * 256 + 256 + heads
    raise KeyError(name)


@pytest.mark.parametrize("name", ["mlp", "cnn", "resnet"])
@pytest.mark.parametrize("n", [25, 20])
def test_shapes_and_parameter_counts(name, n):
    w = 2 * n - 1
    net = build(ArchConfig(name=name), w, 4)
    logits, value = net(torch.zeros(3, 2, w, w))
    assert logits.shape == (3, 4) and value.shape == (3,)
    assert num_parameters(net) == expected_parameters(name, n)


def test_paper_sizes_at_n25():
    assert num_parameters(build(ArchConfig(name="mlp"), 49, 4)) == 1_230_853
    assert num_parameters(build(ArchConfig(name="cnn"), 49, 4)) == 215_205
    assert num_parameters(build(ArchConfig(name="resnet"), 49, 4)) == 39_783_877


def test_small_grid_and_six_actions():
    net = build(ArchConfig(name="mlp"), 15, 6)
    assert net(torch.zeros(2, 2, 15, 15))[0].shape == (2, 6)
    assert build(ArchConfig(name="resnet32"), 15, 4)(torch.zeros(1, 2, 15, 15))[1].shape == (1,)


def test_cnn_too_small_a_window_says_so():
    with pytest.raises(ValueError, match="env.size >= 19"):
        build(ArchConfig(name="cnn"), 15, 4)


def test_registry():
    assert {"mlp", "cnn", "resnet"} <= set(ARCHS)


def test_the_released_cnn_by_hand():
    """8×8/2 32 → 4×4/2 64 → 3×3/1 32 → flatten (32·7·7) + the 5×5 belief → FC 64."""
    net = build(ArchConfig(name="cnn_released", hidden=64), 49, 6)
    convs = (2 * 32 * 64 + 32) + (32 * 64 * 16 + 64) + (64 * 32 * 9 + 32)
    fc = (32 * 7 * 7 + 25) * 64 + 64
    heads = 64 * 6 + 6 + 64 + 1
    assert num_parameters(net) == convs + fc + heads
    obs = torch.zeros(2, 2, 49, 49)
    obs[1, 0, 22:27, 22:27] = 1.0  # only the 5×5 belief around the robot differs
    logits, value = net(obs)
    assert logits.shape == (2, 6) and not torch.equal(logits[0], logits[1])


def test_the_released_training_profile():
    from hydra import compose, initialize_config_dir

    from rl_mapping.compose import validate
    from tests.helpers import ROOT

    with initialize_config_dir(str(ROOT / "conf"), version_base="1.3"):
        app = validate(compose("config", ["train=released", "arch=cnn_released"]), TrainApp)
    assert (app.train.lr, app.train.episodes, app.train.num_envs) == (3e-4, 20_000, 1)
    assert (app.arch.name, app.arch.hidden) == ("cnn_released", 64)


def test_orthogonal_init_and_adam_eps_as_cleanrl():
    app = replace(tiny_app(), arch=ArchConfig(name="mlp", init="orthogonal"))
    app = replace(app, train=replace(app.train, adam_eps=1e-5))
    learner = make_learner(app, None, slice(0, 8), torch.device("cpu"))
    net = learner.net
    hidden = net.trunk[1].weight  # [256, 2·11²]: orthonormal columns (the fewer) times √2
    gram = hidden.T @ hidden
    assert torch.allclose(gram, 2 * torch.eye(gram.shape[0]), atol=1e-4)
    policy = net.policy.weight  # [A, 256], gain 0.01
    assert torch.allclose(policy @ policy.T, 1e-4 * torch.eye(4), atol=1e-8)
    assert torch.allclose(net.value.weight.norm(), torch.tensor(1.0))
    assert all(
        float(m.bias.detach().abs().max()) == 0 for m in (net.trunk[1], net.policy, net.value)
    )
    assert learner.optimizer.param_groups[0]["eps"] == 1e-5


def test_the_egocentric_net_reads_the_window_or_the_envs_multiscale_view():
    cfg = EnvConfig(observation="multiscale", levels="15x1,15x3,7x7")
    window_env, multi_env = MappingEnv(replace(cfg, observation="window"), 2), MappingEnv(cfg, 2)
    for env in (window_env, multi_env):
        env.reset(3)
    net = build(ArchConfig(name="egocentric"), 49, 4, 2, cfg.levels)
    assert net.trunk.mlp[0].in_features == 2 * (225 + 225 + 49)
    for a, b in zip(net(window_env.observe()), net(multi_env.observe()), strict=True):
        assert torch.equal(a, b)  # the same pooling op on the same windows
    default = build(ArchConfig(name="egocentric"), 49, 4, 2)  # the shipped agents' path
    multi_default = MappingEnv(EnvConfig(observation="multiscale"), 2)
    multi_default.reset(3)
    logits, _ = default(window_env.observe())
    assert torch.allclose(logits, default(multi_default.observe())[0], atol=1e-6)
