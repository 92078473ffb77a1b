"""env/render.py: the true map beside the belief, and two policies side by side."""

import numpy as np

from rl_mapping.config import EnvConfig
from rl_mapping.env.mapping_env import MappingEnv
from rl_mapping.env.render import episode_frames, frame, side_by_side
from rl_mapping.env.seeding import eval_episode
from rl_mapping.policies.registry import make_policy


def test_a_frame_is_the_map_and_the_belief_each_cell_scale_pixels_with_the_drone_pink():
    env = MappingEnv(EnvConfig(size=6, episode_length=5), 1, "cpu")
    env.reset(seed=0, episodes=[eval_episode(0)])
    image = frame(env, 0, scale=2, gap=1)
    assert image.shape == (12, 26, 3) and image.dtype == np.uint8  # 6 + 1 + 6 cells, ×2
    row, col = env.pose[0].tolist()
    assert (image[2 * row, 2 * col] == [255, 64, 200]).all()  # on the true map
    assert (image[2 * row, 2 * (col + 7)] == [255, 64, 200]).all()  # and on the belief


def test_side_by_side_titles_two_episodes_and_holds_the_shorter_ones_last_frame():
    env = EnvConfig(size=6, episode_length=6)
    a = episode_frames(make_policy("myopic"), "cpu", env_cfg=env)
    b = episode_frames(make_policy("random"), "cpu", env_cfg=env)[:3]
    both = side_by_side(a, b, ("learned", "planner"))
    assert len(both) == len(a) == 7
    h, w, _ = a[0].shape
    assert both[0].shape == (h + 16, 2 * w + 10, 3)
    assert (both[-1][16:, w + 10 :] == b[-1]).all() and (both[-1][16:, :w] == a[-1]).all()
