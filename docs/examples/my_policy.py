"""A policy of your own in one file, outside the package:

    python evaluate.py policy=python policy.target=docs/examples/my_policy.py:Nearest

(any `module:attr` on the path works too). A policy is a callable `(env) -> actions [B·D]`;
an optional `reset(env)` is called after every `env.reset`. A class is built with no arguments.
"""

import torch

from rl_mapping.policies.baselines import at_targets, bfs, first_best


class Nearest:
    """Step towards the nearest cell no reading has settled, through cells believed free."""

    def reset(self, env) -> None:  # a fresh batch of episodes: nothing to forget here
        pass

    def __call__(self, env) -> torch.Tensor:
        logodds = env.belief_logodds  # [B, N, N]; 0: unknown, −inf: visited
        dist = bfs(logodds.abs() < 1.0, logodds <= 0)  # steps to the nearest unsettled cell
        to_go = at_targets(env, dist, torch.inf, 4)  # [B·D, 4]: after each move
        return first_best(-to_go.clamp(max=1e9))  # the shortest, ties to the lowest action
