"""env/inputs.py: `MappingEnv.reset`'s inputs checked, each bad value named."""

import numpy as np
import pytest
import torch

from rl_mapping.env.inputs import checked_episodes, checked_maps, checked_poses


def test_episodes_default_to_a_range_and_bad_ones_are_named():
    assert checked_episodes(None, 3).tolist() == [0, 1, 2]
    assert checked_episodes([5, 6], 2).dtype == torch.long
    with pytest.raises(ValueError, match="dtype torch.float32: expected integers"):
        checked_episodes(torch.zeros(2), 2)
    with pytest.raises(ValueError, match=r"shape \(3,\): expected \(2,\)"):
        checked_episodes([1, 2, 3], 2)
    with pytest.raises(ValueError, match=r"\[0, 2\*\*32\)"):
        checked_episodes([-1, 0], 2)


def test_maps_must_be_bool_and_of_the_envs_shape():
    maps = np.zeros((2, 4, 4), dtype=bool)
    assert checked_maps(maps, 2, 4).shape == (2, 4, 4)  # numpy arrays are taken too
    with pytest.raises(ValueError, match=r"shape \(2, 4, 4\): expected \(2, 5, 5\)"):
        checked_maps(maps, 2, 5)
    with pytest.raises(ValueError, match="dtype torch.uint8: expected torch.bool"):
        checked_maps(torch.zeros(2, 4, 4, dtype=torch.uint8), 2, 4)


def test_poses_are_one_free_cell_per_drone():
    maps = torch.zeros(1, 4, 4, dtype=torch.bool)
    maps[0, 1, 1] = True
    assert checked_poses([[0, 0], [3, 3]], maps, 1, 2, 4).tolist() == [[0, 0], [3, 3]]
    with pytest.raises(ValueError, match=r"expected \(2, 2\), one per drone"):
        checked_poses([[0, 0]], maps, 1, 2, 4)
    with pytest.raises(ValueError, match=r"must lie in \[0, 3\]"):
        checked_poses([[0, 0], [4, 0]], maps, 1, 2, 4)
    with pytest.raises(ValueError, match=r"poses\[1\]=\[1, 1\] is on an occupied cell"):
        checked_poses([[0, 0], [1, 1]], maps, 1, 2, 4)
    with pytest.raises(ValueError, match="without maps"):
        checked_poses([[0, 0], [3, 3]], None, 1, 2, 4)
