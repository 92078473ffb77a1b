"""research/lookahead_trial.py: the lookahead simulates moves on maps drawn from the belief and
never touches the real episode."""

import torch

from research.lookahead_trial import lookahead_policy
from rl_mapping.config import EnvConfig
from rl_mapping.env.mapping_env import MappingEnv
from rl_mapping.learners.learner import make_net
from tests.helpers import tiny_app


def test_lookahead_leaves_the_episode_alone_and_picks_legal_moves():
    app = tiny_app(EnvConfig(size=6, episode_length=5))
    net = make_net(app, "cpu")
    env = MappingEnv(app.env, 3)
    env.reset(seed=4)
    for tau in (None, 0.05):
        policy = lookahead_policy(net, samples=2, gamma=0.99, scale=0.1, tau=tau, seed=0)
        for _ in range(app.env.episode_length):
            before = {
                k: v.clone() if torch.is_tensor(v) else v for k, v in env.state_dict().items()
            }
            actions = policy(env)
            after = env.state_dict()
            assert all(torch.equal(before[k], after[k]) for k in before if k != "t")
            assert actions.shape == (3,) and 0 <= actions.min() and actions.max() < 4
            env.step(actions)
        env.reset(seed=4)
