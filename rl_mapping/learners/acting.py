"""Acting is not learning: a trained net as a policy, for training rollouts and evaluation
alike (evaluating a checkpoint never imports a learner)."""

from __future__ import annotations

import torch
import torch.nn.functional as F

from rl_mapping.env.mapping_env import MappingEnv
from rl_mapping.eval_config import PolicyConfig
from rl_mapping.learners.nets import ActorCritic
from rl_mapping.policies.baselines import sample
from rl_mapping.policies.horizon import Horizon
from rl_mapping.policies.registry import make_policy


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
        logits = tempered(logits, temperature)
    return sample(torch.softmax(logits, dim=1), uniform)


def tempered(logits: torch.Tensor, temperature: float) -> torch.Tensor:
    """logits / T `[B, A]`, finite for every T > 0: a row that overflows float32 (T tiny
    beside its logits, e.g. 1e-300) is shifted by its max first, so that its best move gets
    logit 0 and the rest −inf: the draw is the argmax (exact ties shared), T → 0's limit.
    Rows that do not overflow are the plain quotient, bit for bit."""
    scaled = logits / temperature  # T below float32's range is 0 here: inf or NaN
    # in float64 (where T itself is representable), then back: 0 for the best, −inf else
    shifted = ((logits.double() - logits.amax(1, keepdim=True).double()) / temperature).float()
    return torch.where(torch.isfinite(scaled).all(1, keepdim=True), scaled, shifted)


def agent_policy(net: ActorCritic, greedy: bool = False, temperature: float = 1.0):
    """A trained net as a policy for the evaluation harness: `(env) -> actions [B]`; a net
    trained with a planner prior (`net.planner_prior`, set by make_net and load_agent) acts
    with it (`Prioritised`)."""
    prior = getattr(net, "planner_prior", None)
    if prior is not None:
        planner, lanes, held = prior_planner(prior), prior.prior_weight_lanes, prior.prior_held_on
        return Prioritised(net, planner, prior.prior_weight, greedy, temperature, lanes, held)

    def policy(env: MappingEnv) -> torch.Tensor:
        return act(net, env.observe(), env.action_noise(), greedy, temperature)

    return policy


def with_prior(logits: torch.Tensor, suggestion: torch.Tensor, weight) -> torch.Tensor:
    """logits `[B, A]` + weight · onehot(suggestion `[B]`): the planner prior's policy logits;
    `weight` κ, or one per row `[B]` (`prior_weights`)."""
    weight = weight[:, None] if isinstance(weight, torch.Tensor) else weight
    return logits + weight * F.one_hot(suggestion, logits.shape[1]).to(logits.dtype)


def prior_weights(planner, weight: float, lanes: float | None, held_on: str = "lanes"):
    """κ of each row this step `[B]`: `lanes` (algo.prior_weight_lanes) where the sweep prior's
    drone is still on its lanes (`Sweep.in_lanes`, set by its last move; with `held_on`
    "first_pass", algo.prior_held_on, on its first pass of lanes: `Sweep.in_first_pass`),
    `weight` after them, so that the agent can be held to the sweep's lanes and learn its end
    game alone; without `lanes`, the float `weight` for every row."""
    if lanes is None:
        return weight
    return torch.where(getattr(planner, f"in_{held_on}"), lanes, weight)


def prior_planner(algo):
    """A fresh planner of `algo.prior` (PPOConfig) with its `algo.prior_options`; the
    PolicyConfig refuses an option the planner does not read, naming it."""
    try:
        cfg = PolicyConfig(algo.prior, **dict(algo.prior_options))
    except TypeError as err:  # an unknown option
        raise ValueError(f"algo.prior_options: {err}") from None
    return make_policy(algo.prior, cfg)


class Prioritised:
    """A net acting with a planner prior (algo.prior; ours): on logits + κ · onehot(the
    planner's move) (κ = algo.prior_weight; `lanes`, algo.prior_weight_lanes, where set, on
    the sweep's lanes: `prior_weights`), tempered or argmaxed like `agent_policy`. The
    planner runs every step (its memory told the move made), so the agent is the planner
    where its logits are flat and leaves it where they say so."""

    def __init__(
        self, net, planner, weight: float, greedy=False, temperature=1.0, lanes=None, held="lanes"
    ):
        self.net, self.planner, self.weight, self.lanes = net, planner, weight, lanes
        self.greedy, self.temperature, self.held_on = greedy, temperature, held

    def reset(self, env: MappingEnv) -> None:
        if hasattr(self.planner, "reset"):
            self.planner.reset(env)

    def __call__(self, env: MappingEnv) -> torch.Tensor:
        suggestion = self.planner(env)
        weight = prior_weights(self.planner, self.weight, self.lanes, self.held_on)
        logits = with_prior(self.net(env.observe())[0], suggestion, weight)
        if self.greedy:
            actions = logits.argmax(1)
        else:
            logits = tempered(logits, self.temperature) if self.temperature != 1 else logits
            actions = sample(torch.softmax(logits, dim=1), env.action_noise())
        remember(self.planner, env, actions)
        return actions


def remember(planner, env: MappingEnv, actions: torch.Tensor) -> None:
    """Tell a planner with memory (collision memory, a sweep's progress) the move made."""
    memory = getattr(planner, "bumps", None)
    if memory is not None:
        memory.record(env, actions)


class Searched:
    """A trained net that plans ahead with the belief model (`policy.search_weight` = β > 0;
    ours): it acts on logits / T + β · the receding-horizon planner's score of each first move
    (`Horizon.move_scores`: the exact expected entropy drop of the best H-move sequence that
    starts with it, minus the best move's, in nats). β = 0 is the net alone; a large β, the
    planner. The net's policy is the prior, the search its correction: a move that π rates
    e^β times likelier per nat of planned gain. One draw per drone and step from the episode's
    own stream (env.action_noise), as `agent_policy`. The planner's failed-move memory records
    the move made. With `weight_final`, β grows (or falls) linearly in t from `weight` at the
    first step to `weight_final` at the last; `pull` and `truncate` are the planner's
    (`Horizon`)."""

    def __init__(
        self,
        net,
        weight: float,
        horizon: int = 3,
        distance_cost: float = 0.1,
        greedy: bool = False,
        temperature: float = 1.0,
        weight_final: float | None = None,
        pull: str = "nearest",
        truncate: bool = False,
    ):
        self.net, self.weight, self.greedy, self.temperature = net, weight, greedy, temperature
        self.weight_final = weight_final
        self.planner = Horizon(horizon, distance_cost, pull, truncate)

    @classmethod
    def from_config(cls, net, cfg) -> Searched:
        """The search of evaluate.py's `policy` group (a PolicyConfig with search_weight > 0)."""
        return cls(
            net,
            cfg.search_weight,
            cfg.horizon,
            cfg.distance_cost,
            cfg.greedy,
            cfg.temperature,
            cfg.search_weight_final,
            cfg.pull,
            cfg.truncate,
        )

    def weight_at(self, env: MappingEnv) -> float:
        """β at this step: `weight`, or on the line from it (t = 0) to `weight_final` (t = T)."""
        if self.weight_final is None:
            return self.weight
        return (self.weight_final - self.weight) / env.episode_length * env.t + self.weight

    def working_bytes(self, cfg, batch: int) -> int:
        """The search's buffers (`Horizon.working_bytes`)."""
        return self.planner.working_bytes(cfg, batch)

    @property
    def bumps(self):
        """The planner's failed-move memory: a DAgger teacher or `Mistaken` records the move
        actually made in it."""
        return self.planner.bumps

    def reset(self, env: MappingEnv) -> None:
        self.planner.reset(env)

    def __call__(self, env: MappingEnv) -> torch.Tensor:
        self.planner.bumps.update(env)
        logits, _ = self.net(env.observe())
        logits = tempered(logits, self.temperature) if self.temperature != 1 else logits
        logits = logits + self.weight_at(env) * self.planner.move_scores(env)
        if self.greedy:
            actions = logits.argmax(1)
        else:
            actions = sample(torch.softmax(logits, dim=1), env.action_noise())
        self.planner.bumps.record(env, actions)
        return actions


def acting_options(temperature: float) -> dict[str, str]:
    """How an agent acts at `temperature` (1: sampling from π, 0: greedy): the name, the
    suffix of its cached records and its row, and its evaluate.py override."""
    if temperature == 1:
        return {"mode": "sampled", "suffix": "", "override": ""}
    if temperature == 0:
        return {"mode": "greedy", "suffix": "_greedy", "override": "policy.greedy=true"}
    return {
        "mode": f"sampled at T={temperature:g}",
        "suffix": f"_t{temperature:g}",
        "override": f"policy.temperature={temperature:g}",
    }


def acting_policy(net, temperature: float):
    """`net` as a policy acting at `temperature` (1: sampling from π, 0: greedy)."""
    greedy = temperature == 0
    return agent_policy(net, greedy=greedy, temperature=1.0 if greedy else temperature)
