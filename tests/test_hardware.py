"""hardware.py: the device a run asks for and the memory its buffers need, refused in one line
that names the key."""

import pytest
import torch

from rl_mapping.config import ConfigError
from rl_mapping.hardware import check_memory, checked_device, resolve_device


def test_a_buffer_larger_than_the_machine_is_refused_naming_its_key():
    check_memory(2**20, "train.num_envs", "the rollout")  # a MiB fits anywhere
    with pytest.raises(ConfigError, match=r"^train\.num_envs: the rollout would need .* GiB"):
        check_memory(2.0**60, "train.num_envs", "the rollout")


def test_devices_resolve_to_what_this_machine_has():
    assert resolve_device("cpu") == "cpu"
    assert resolve_device("auto") == ("cuda" if torch.cuda.is_available() else "cpu")
    assert checked_device("cpu") == torch.device("cpu")
    with pytest.raises(ValueError, match="'mps' is not allowed: cpu, cuda or cuda:<index>"):
        checked_device("mps")
    with pytest.raises(ValueError, match="is not allowed"):
        checked_device("gpu0")
    if not torch.cuda.is_available():
        with pytest.raises(ConfigError, match="device='cuda': this torch .* sees no CUDA GPU"):
            resolve_device("cuda")
        with pytest.raises(ValueError, match="no such CUDA GPU"):
            checked_device("cuda:0")
