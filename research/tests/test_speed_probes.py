"""research/speed_probes.py: the probes compute what the library does."""

import torch

from research import speed_probes
from rl_mapping.config import ArchConfig
from rl_mapping.learners.nets import build


def test_stacked_logits_are_each_nets_own():
    for arch in ("cnn", "mlp"):
        nets = [build(ArchConfig(name=arch), 49, 4) for _ in range(3)]
        obs = torch.randn(6, 2, 49, 49)
        layers, heads = speed_probes.restack(nets)
        with torch.no_grad():
            lone = torch.cat([net(obs[2 * s : 2 * s + 2])[0] for s, net in enumerate(nets)])
            stacked = speed_probes.stacked_logits(layers, heads, obs, 3)
        torch.testing.assert_close(stacked, lone, rtol=1e-5, atol=1e-5)
        assert not torch.equal(lone[:2], lone[2:4])  # three nets, not one
