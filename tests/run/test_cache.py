"""The run and evaluation cache's keys."""


def test_cache_keys_name_only_what_differs_from_the_defaults():
    """A key added later at its default must not rename a cached run or evaluation."""
    from rl_mapping.config import ArchConfig, EnvConfig, TrainApp
    from rl_mapping.run.cache import changed, run_key

    assert changed({"a": 1, "b": 2}, {"a": 1, "b": 3}) == {"b": 2}
    key = run_key(TrainApp(arch=ArchConfig(name="cnn"), seed=2, device="auto"))
    assert key["arch"] == {"name": "cnn"} and key["seed"] == 2 and key["train"] == {}
    assert key["device"] in ("cpu", "cuda")  # "auto" names the device it resolves to
    assert run_key(TrainApp(env=EnvConfig(time_channel=True)))["env"] == {"time_channel": True}
