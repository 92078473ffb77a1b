"""Acting is not learning: a trained net as a policy, for training rollouts and evaluation
alike (evaluating a checkpoint never imports a learner)."""

from __future__ import annotations

import torch

from rl_mapping.env.mapping_env import MappingEnv
from rl_mapping.learners.nets import ActorCritic
from rl_mapping.policies.baselines import sample


def act(
    net, obs: torch.Tensor, uniform: torch.Tensor, greedy: bool = False, temperature: float = 1.0
):
    """Actions `[B]` from π(·|obs): argmax, or a draw by inverse CDF at `uniform` `[B]` from
    softmax(logits / `temperature`) (1: π itself; below 1 nearer the argmax, its limit at 0).
    `net`: the ActorCritic, or any callable obs → (logits, value)."""
    logits, _ = net(obs)
    if greedy:
        return logits.argmax(1)
    if temperature != 1.0:  # π's own draws stay bit for bit those of before the option
        logits = logits / temperature
    return sample(torch.softmax(logits, dim=1), uniform)


def agent_policy(net: ActorCritic, greedy: bool = False, temperature: float = 1.0):
    """A trained net as a policy for the evaluation harness: `(env) -> actions [B]`."""

    def policy(env: MappingEnv) -> torch.Tensor:
        return act(net, env.observe(), env.action_noise(), greedy, temperature)

    return policy
