"""How a trained net acts: sampling from π, greedy, or at a sampling temperature."""

import math

import pytest
import torch

from rl_mapping.config import ConfigError
from rl_mapping.eval_config import PolicyConfig
from rl_mapping.learners.acting import act


def fixed(logits):
    """A net that returns `logits` `[B, A]` whatever it sees."""
    return lambda obs: (logits, torch.zeros(len(logits)))


def test_temperature_sharpens_pi_as_worked_by_hand():
    # logits (0, ln 2): π = (1/3, 2/3); at T = 1/2 the logits double: (1/5, 4/5).
    # A draw at u = 0.25 falls below π's first CDF step (1/3), above the cooled one (1/5).
    net = fixed(torch.tensor([[0.0, math.log(2.0)]]))
    u = torch.tensor([0.25])
    assert act(net, None, u).item() == 0
    assert act(net, None, u, temperature=0.5).item() == 1
    assert act(net, None, torch.tensor([0.19]), temperature=0.5).item() == 0


def test_temperature_one_is_pi_bit_for_bit_and_a_cold_one_is_greedy():
    g = torch.Generator().manual_seed(0)
    logits, u = torch.randn(500, 4, generator=g), torch.rand(500, generator=g)
    net = fixed(logits)
    cdf = torch.softmax(logits, 1).cumsum(1)
    reference = (u[:, None] >= cdf).sum(1).clamp(max=3)
    assert torch.equal(act(net, None, u, temperature=1.0), reference)
    assert torch.equal(act(net, None, u, temperature=1e-3), act(net, None, u, greedy=True))


@pytest.mark.parametrize("value", [0.0, -1.0, math.inf, math.nan])
def test_a_temperature_outside_zero_to_infinity_names_the_key(value):
    with pytest.raises(ConfigError, match=r"policy\.temperature.*> 0"):
        PolicyConfig(name="checkpoint", path="x", temperature=value)


def test_a_temperature_needs_a_sampling_agent():
    with pytest.raises(ConfigError, match=r"policy\.temperature.*checkpoint"):
        PolicyConfig(name="myopic", temperature=0.5)
    with pytest.raises(ConfigError, match=r"policy\.temperature.*greedy"):
        PolicyConfig(name="checkpoint", path="x", greedy=True, temperature=0.5)
    assert PolicyConfig(name="checkpoint", path="x", temperature=0.5).temperature == 0.5
