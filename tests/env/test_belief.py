import math

import torch

from rl_mapping.env import belief
from tests.helpers import PAPER_C0


def test_paper_worked_example_centred_belief():
    """Paper, Architecture Design: a 3×3 belief of .5 with 0 at pose (0, 0)."""
    b0 = torch.full((1, 1, 3, 3), 0.5, dtype=torch.float64)
    b0[0, 0, 0, 0] = 0.0
    c0 = belief.centre(b0, torch.tensor([[0, 0]]), fill=(1.0,))[0, 0]
    expected = PAPER_C0
    assert torch.equal(c0, expected)
    h = belief.binary_entropy(c0)
    ln2 = math.log(2)
    expected_h = torch.where(expected == 0.5, torch.tensor(ln2, dtype=torch.float64), 0.0)
    assert torch.equal(h == 0, expected_h == 0)  # exactly 0 where certain
    assert torch.allclose(h, expected_h, rtol=0, atol=1e-15)
    assert torch.allclose(h[2, 3], torch.tensor(0.69, dtype=torch.float64), atol=0.005)


def test_centre_puts_robot_at_centre_and_keeps_whole_map():
    n = 4
    grid = torch.arange(n * n, dtype=torch.float32).view(1, 1, n, n).repeat(n * n, 1, 1, 1)
    poses = torch.tensor([[i, j] for i in range(n) for j in range(n)])
    out = belief.centre(grid, poses, fill=(-7.0,))
    for b, (i, j) in enumerate(poses.tolist()):
        assert out[b, 0, n - 1, n - 1] == grid[b, 0, i, j]
        window = out[b, 0, n - 1 - i : 2 * n - 1 - i, n - 1 - j : 2 * n - 1 - j]
        assert torch.equal(window, grid[b, 0])  # every cell of the map is in the window
        assert (out[b, 0] == -7).sum() == (2 * n - 1) ** 2 - n * n


def test_entropy_exactly_zero_at_certainty_no_nan():
    p = torch.tensor([0.0, 1.0, 0.5])
    h = belief.binary_entropy(p)
    assert h[0] == 0 and h[1] == 0 and torch.isclose(h[2], torch.tensor(math.log(2)))
    lo = torch.tensor([-math.inf, math.inf, 0.0, 200.0, -200.0])
    h = belief.entropy_from_logodds(lo)
    assert not torch.isnan(h).any()
    assert h[0] == 0 and h[1] == 0 and torch.isclose(h[2], torch.tensor(math.log(2)))
    assert h[3] >= 0 and h[3] < 1e-30
    assert torch.equal(belief.logodds_to_prob(lo[:2]), torch.tensor([0.0, 1.0]))


def test_entropy_from_logodds_matches_probability_form():
    lo = torch.linspace(-12, 12, 97, dtype=torch.float64)
    by_p = belief.binary_entropy(belief.logodds_to_prob(lo))
    assert torch.allclose(belief.entropy_from_logodds(lo), by_p, atol=1e-12)


def test_logodds_roundtrip_and_scaling_by_hand():
    p = torch.tensor([0.2, 0.5, 0.8], dtype=torch.float64)
    assert torch.allclose(belief.logodds_to_prob(belief.prob_to_logodds(p)), p)
    assert torch.allclose(belief.prob_to_logodds(p)[2], torch.tensor(math.log(4.0)).double())
    assert torch.equal(belief.scale_prob(torch.tensor([0.0, 0.5, 1.0])), torch.tensor([-1, 0, 1.0]))
    assert torch.allclose(
        belief.scale_entropy(torch.tensor([0.0, math.log(2)])), torch.tensor([-1.0, 1.0])
    )
    lo = torch.tensor([-math.inf, -2.0, 0.0, 3.0, math.inf])
    f = belief.cell_features(lo[None])[0]
    assert torch.allclose(f[0], belief.scale_prob(belief.logodds_to_prob(lo)), atol=1e-6)
    assert torch.allclose(f[1], belief.scale_entropy(belief.entropy_from_logodds(lo)))
    assert torch.allclose(belief.unscale_entropy(f[1]), belief.entropy_from_logodds(lo), atol=1e-7)
