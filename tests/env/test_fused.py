"""rl_mapping/env/fused.py: small batches of the default options step and observe through one
kernel built ahead of time, and the env gives the same numbers bit for bit as its eager path;
the choice of path, its errors, and a build that fails or a cache file that is bad."""

import shutil
import warnings
from pathlib import Path

import pytest
import torch

from rl_mapping.config import EnvConfig
from rl_mapping.env import fused
from rl_mapping.env.mapping_env import MappingEnv


def fused_or_skip(cfg: EnvConfig, batch: int) -> MappingEnv:
    env = MappingEnv(cfg, batch, kernel="fused")
    env.reset(seed=0)
    env.step(torch.zeros(batch, dtype=torch.long))
    if env.kernel != "fused":  # no C++ compiler here: the eager fallback (tested below)
        pytest.skip("the fused kernel could not be built on this machine")
    return env


@pytest.mark.parametrize(
    ("options", "batch"),
    [
        ({}, 1),
        ({}, 3),
        ({"size": 10, "sensor_radius": 2, "episode_length": 40}, 8),
        ({"size": 6, "sensor_accuracy": 1.0, "num_actions": 6, "episode_length": 25}, 2),
    ],
)
def test_the_fused_env_is_the_eager_env_bit_for_bit(options, batch):
    """Two episodes each: rewards, done, the observation into a slot and as a new tensor,
    the belief, its features, coverage and the drones' cells, at every step."""
    cfg = EnvConfig(**options)
    fused_or_skip(cfg, batch)
    eager, fast = MappingEnv(cfg, batch, kernel="eager"), MappingEnv(cfg, batch)
    assert fast.kernel == "fused" and eager.kernel == "eager"
    gen = torch.Generator().manual_seed(3)
    out, out_fast = (torch.empty(batch, 2, cfg.window, cfg.window) for _ in range(2))
    for seed in (5, 6):
        eager.reset(seed=seed)
        fast.reset(seed=seed)
        assert torch.equal(eager.observe(), fast.observe())  # after a reset: the observer's
        for _ in range(cfg.episode_length):
            actions = torch.randint(cfg.num_actions, (batch,), generator=gen)
            cell_before = fast.cell
            (reward, done), (reward_fast, done_fast) = eager.step(actions), fast.step(actions)
            assert torch.equal(reward, reward_fast) and torch.equal(done, done_fast)
            assert torch.equal(eager.observe(out), fast.observe(out_fast))
            new = fast.observe()
            assert torch.equal(new, out) and new.data_ptr() != fast._next_obs.data_ptr()
            for name in ("logodds", "features", "was_read", "cell"):
                assert torch.equal(getattr(eager, name), getattr(fast, name)), name
            assert cell_before is not fast.cell  # a cell read before a step keeps its value
        assert torch.equal(eager.coverage(), fast.coverage())


def test_a_resumed_episode_is_observed_afresh_and_continues_bit_for_bit():
    cfg = EnvConfig(episode_length=30)
    fused_or_skip(cfg, 2)
    run, resumed = MappingEnv(cfg, 2), MappingEnv(cfg, 2)
    run.reset(seed=1)
    actions = torch.randint(4, (30, 2), generator=torch.Generator().manual_seed(0))
    for t in range(10):
        run.step(actions[t])
    resumed.load_state_dicts([run.state_dict()])
    assert torch.equal(resumed.observe(), run.observe())  # the observer's, from the state
    for t in range(10, 30):
        assert torch.equal(run.step(actions[t])[0], resumed.step(actions[t])[0])
        assert torch.equal(run.observe(), resumed.observe())


def test_the_kernel_is_chosen_for_small_batches_of_the_default_options_only():
    assert MappingEnv(EnvConfig(), 1).kernel == "fused"
    assert MappingEnv(EnvConfig(), fused.FUSED_ROWS).kernel == "fused"
    assert MappingEnv(EnvConfig(), fused.FUSED_ROWS + 1).kernel == "eager"
    assert MappingEnv(EnvConfig(), 1, kernel="eager").kernel == "eager"
    for options in (
        {"time_channel": True},
        {"num_agents": 2},
        {"sensor": "range", "num_actions": 6},
    ):
        assert MappingEnv(EnvConfig(**options), 1).kernel == "eager"


def test_a_kernel_that_cannot_be_is_refused_naming_why():
    with pytest.raises(ValueError, match="kernel='fused'.*env.bump_channel"):
        MappingEnv(EnvConfig(bump_channel=True), 1, kernel="fused")
    with pytest.raises(ValueError, match="at most 8 envs, not 9"):
        MappingEnv(EnvConfig(), 9, kernel="fused")
    with pytest.raises(ValueError, match=r"kernel='jit' is not allowed: choose one of \('auto'"):
        MappingEnv(EnvConfig(), 1, kernel="jit")


def test_the_environment_variable_chooses_the_kernel_and_a_bad_value_is_named(monkeypatch):
    monkeypatch.setenv("RL_MAPPING_KERNEL", "eager")
    assert MappingEnv(EnvConfig(), 1).kernel == "eager"
    monkeypatch.setenv("RL_MAPPING_KERNEL", "fast")
    with pytest.raises(ValueError, match="RL_MAPPING_KERNEL='fast' is not allowed"):
        MappingEnv(EnvConfig(), 1)


def fresh_cache(monkeypatch, folder) -> None:
    """An empty cache folder `folder`, and no library loaded or checked in this process."""
    monkeypatch.setenv("RL_MAPPING_CACHE", str(folder))
    monkeypatch.setattr(fused, "_LOADED", {})
    monkeypatch.setattr(fused, "_CHECKED", {})


def stepped(batch: int = 1) -> MappingEnv:
    env = MappingEnv(EnvConfig(episode_length=5), batch)
    env.reset(seed=0)
    env.step(torch.zeros(batch, dtype=torch.long))
    return env


def test_a_build_that_fails_leaves_the_env_eager_with_a_warning(tmp_path, monkeypatch):
    fresh_cache(monkeypatch, tmp_path)

    def no_compiler(env, path):
        raise RuntimeError("no C++ compiler")

    monkeypatch.setattr(fused, "build", no_compiler)
    with pytest.warns(UserWarning, match="could not be built.*no C.. compiler.*runs eagerly"):
        env = stepped()
    assert env.kernel == "eager" and env.observe().shape == (1, 2, 49, 49)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # once a process: the next env falls back quietly
        assert stepped().kernel == "eager"


def test_a_corrupt_cache_file_is_built_again(tmp_path, monkeypatch):
    fused_or_skip(EnvConfig(), 1)
    library = fused.library_path()  # the one the suite built
    fresh_cache(monkeypatch, tmp_path)
    corrupt = fused.library_path()
    corrupt.parent.mkdir(parents=True)
    corrupt.write_bytes(b"not a library")
    built = []
    monkeypatch.setattr(fused, "build", lambda env, path: built.append(shutil.copy(library, path)))
    assert stepped().kernel == "fused" and built == [corrupt]


def test_a_kernel_that_differs_from_the_eager_env_is_not_used(monkeypatch):
    fused_or_skip(EnvConfig(), 1)
    monkeypatch.setattr(fused, "_CHECKED", {})
    monkeypatch.setattr(fused, "check", lambda kernel, env: "the reward at step 0")
    with pytest.warns(UserWarning, match="differs from the eager env .the reward at step 0"):
        env = stepped(2)
    assert env.kernel == "eager"


def test_a_cache_folder_that_cannot_be_written_leaves_the_env_eager(tmp_path, monkeypatch):
    blocked = tmp_path / "a file"
    blocked.write_text("not a folder")
    fresh_cache(monkeypatch, blocked)
    with pytest.warns(UserWarning, match="cannot be used.*RL_MAPPING_CACHE"):
        assert stepped().kernel == "eager"


# ---------------------------------------------------------------- reliability, round four
def test_a_requested_kernel_is_checked_from_the_config_before_a_run(monkeypatch):
    from rl_mapping.config import ConfigError

    monkeypatch.setenv("RL_MAPPING_KERNEL", "bogus")
    with pytest.raises(ConfigError, match="RL_MAPPING_KERNEL='bogus' is not allowed"):
        fused.check_request(EnvConfig(), 1)
    monkeypatch.setenv("RL_MAPPING_KERNEL", "fused")
    with pytest.raises(ConfigError, match="at most 8 envs, not 16"):
        fused.check_request(EnvConfig(), 16, what="train.num_envs")
    with pytest.raises(ConfigError, match="env.bump_channel"):
        fused.check_request(EnvConfig(bump_channel=True), 1)
    fused.check_request(EnvConfig(), 8)  # what the kernel runs passes
    monkeypatch.setenv("RL_MAPPING_KERNEL", "auto")
    fused.check_request(EnvConfig(bump_channel=True), 1000)  # auto: eager where it must


def test_an_empty_cache_variable_is_unset_not_the_current_directory(monkeypatch):
    monkeypatch.setenv("RL_MAPPING_CACHE", "")
    monkeypatch.setenv("XDG_CACHE_HOME", " ")
    assert fused.cache_folder() == Path.home() / ".cache" / "rl_mapping" / "kernels"


def test_a_foreign_library_that_loads_but_fails_to_run_leaves_the_env_eager(monkeypatch):
    fresh_cache(monkeypatch, fused.cache_folder().parent)  # keep the suite's library

    def foreign(kernel, env):
        raise RuntimeError("expected 10 inputs, got 9")

    monkeypatch.setattr(fused, "check", foreign)
    with pytest.warns(UserWarning, match="failed to run.*RuntimeError.*runs eagerly"):
        env = stepped()
    assert env.kernel == "eager"


def test_a_demanded_kernel_that_cannot_load_is_an_error_not_a_silent_fallback(monkeypatch):
    from rl_mapping.config import ConfigError

    monkeypatch.setattr(fused, "load", lambda env: None)
    env = MappingEnv(EnvConfig(episode_length=5), 1, kernel="fused")
    env.reset(seed=0)
    with pytest.raises(ConfigError, match="kernel='fused'.*could not be built, loaded or checked"):
        env.step(torch.zeros(1, dtype=torch.long))
    auto = MappingEnv(EnvConfig(episode_length=5), 1)  # auto: eager
    auto.reset(seed=0)
    auto.step(torch.zeros(1, dtype=torch.long))
    assert auto.kernel == "eager"


def test_actions_on_another_device_are_refused_before_any_kernel():
    env = MappingEnv(EnvConfig(episode_length=5), 1)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="actions is on meta: expected the env's device, cpu"):
        env.step(torch.zeros(1, dtype=torch.long, device="meta"))
