"""PPO (Schulman et al. 2017) with GAE(λ) (Schulman et al. 2016): ours, beyond the paper.

Shares everything but the update with A2C (`onpolicy.train_many`: the rollouts of the lock-step
batch, the learning-rate schedule, checkpoints, resuming, held-out evaluations), so
`algo=ppo` is `algo=a2c` with `update` below in place of `a2c.update`.

Reads top to bottom: `gae` → `ppo_loss` → `update`, whose steps are
one pass of the net over the rollout without gradients (V and log π of the actions taken; or
those the acting forwards kept, `algo.rollout_values`) →
GAE advantages and λ-returns on rewards × `train.reward_scale` → `algo.epochs` passes over
the samples in `algo.minibatches` shuffled minibatches, each a clipped Adam step of the
clipped surrogate, advantages normalised per minibatch.

Fine-tuning: `algo.init=<checkpoint or run dir>` (e.g. `'algo.init=models/dagger/seed${seed}'`,
Hydra's interpolation) starts from trained weights, e.g. a DAgger imitator; for its first
`algo.warmup_updates` updates only the value head learns (the imitator's critic was never
trained, and a critic that is wrong pushes the policy away from what it imitated).
"""

from __future__ import annotations

import torch
from torch.distributions import Categorical

from rl_mapping.learners.acting import with_prior
from rl_mapping.learners.learner import Learner, Progress, Rollout, clipped_step


def gae(
    rewards: torch.Tensor,
    values: torch.Tensor,
    dones: torch.Tensor,
    bootstrap: torch.Tensor,
    gamma: float,
    lam: float,
) -> tuple[torch.Tensor, torch.Tensor]:
    """Generalised advantage estimates and λ-returns. rewards, values, dones `[n, B]`,
    bootstrap V(s_n) `[B]` → (advantages, returns), each `[n, B]`.

    δ_t = r_t + γ (1 − d_t) V(s_{t+1}) − V(s_t),  A_t = δ_t + γ λ (1 − d_t) A_{t+1},
    R_t = A_t + V(s_t). A done at t (the episode ended after r_t) cuts the bootstrap and the
    later advantages. λ = 1 gives the n-step returns of A2C, λ = 0 one-step TD.
    """
    advantages = torch.empty_like(rewards)
    running = torch.zeros_like(bootstrap)
    next_value = bootstrap
    for t in reversed(range(rewards.shape[0])):
        live = (~dones[t]).to(rewards.dtype)
        delta = rewards[t] + gamma * live * next_value - values[t]
        running = delta + gamma * lam * live * running
        advantages[t] = running
        next_value = values[t]
    return advantages, advantages + values


def ppo_loss(
    logits: torch.Tensor,
    values: torch.Tensor,
    actions: torch.Tensor,
    old_log_prob: torch.Tensor,
    advantages: torch.Tensor,
    returns: torch.Tensor,
    clip: float,
    value_coef: float,
    entropy_coef: float,
) -> tuple[torch.Tensor, dict[str, torch.Tensor]]:
    """The clipped surrogate. logits `[S, A]`; values, actions, old_log_prob, advantages,
    returns `[S]` (advantages already normalised).

    ρ = π(a|s) / π_old(a|s); policy = −mean min(ρ A, clip(ρ, 1 − ε, 1 + ε) A);
    value = mean (R − V)²; total = policy + value_coef·value − entropy_coef·H(π).
    """
    dist = Categorical(logits=logits, validate_args=False)
    log_ratio = dist.log_prob(actions) - old_log_prob
    ratio = log_ratio.exp()
    unclipped = ratio * advantages
    clipped = ratio.clamp(1 - clip, 1 + clip) * advantages
    policy = -torch.min(unclipped, clipped).mean()
    value = (returns - values).pow(2).mean()
    entropy = dist.entropy().mean()
    total = policy + value_coef * value - entropy_coef * entropy
    stats = {
        "policy": policy,
        "value": value,
        "entropy": entropy,
        "total": total,
        "approx_kl": ((ratio - 1) - log_ratio).mean(),  # ≥ 0, Schulman's k3 estimator
        "clip_fraction": ((ratio - 1).abs() > clip).float().mean(),
    }
    return total, {key: value.detach() for key, value in stats.items()}


def normalise(x: torch.Tensor) -> torch.Tensor:
    return (x - x.mean()) / (x.std() + 1e-8)


def update(learner: Learner, rollout: Rollout, run_dir, progress: Progress) -> dict:
    """`algo.epochs` × `algo.minibatches` clipped Adam steps of `ppo_loss` for one learner
    from its rows of the rollout; the minibatches are drawn from a generator seeded by the
    learner's seed and the update count (so a resumed run draws the same ones)."""
    app, rows = learner.app, learner.rows
    cfg, algo = app.train, app.algo
    n = cfg.n_steps
    obs = rollout.obs[:, rows]  # [n + 1, R, C, W, W]
    actions = rollout.actions[:, rows].flatten()
    prior, kappa = rollout.suggestions, rollout.prior_weights  # the planner prior's moves, κ
    suggestions = weights = None
    if prior is not None and kappa is not None:
        suggestions, weights = prior[:, rows].flatten(), kappa[:, rows].flatten()
    with torch.no_grad():
        if rollout.values is not None and rollout.log_probs is not None:  # the acting's own
            last = learner.forward(obs[n])[1]
            values = torch.cat([rollout.values[:, rows], last[None]])
            old_log_prob = rollout.log_probs[:, rows].flatten()
        else:  # one pass over the rollout
            logits, values = learner.forward(obs.flatten(0, 1))
            values = values.view(n + 1, -1)
            logits = logits[: actions.numel()]
            if suggestions is not None:
                logits = with_prior(logits, suggestions, weights)
            old_log_prob = Categorical(logits=logits).log_prob(actions)
    rewards = rollout.rewards[:, rows] * cfg.reward_scale
    advantages, returns = gae(
        rewards, values[:n], rollout.dones[:, rows], values[n], cfg.gamma, algo.gae_lambda
    )
    samples, advantages, returns = obs[:n].flatten(0, 1), advantages.flatten(), returns.flatten()
    warmup = progress.updates < algo.warmup_updates
    gen = torch.Generator().manual_seed(app.seed * 1_000_003 + progress.updates)
    stats: dict = {}
    for _ in range(algo.epochs):
        for index in torch.randperm(len(actions), generator=gen).chunk(algo.minibatches):
            index = index.to(samples.device)
            logits, values = learner.forward(samples[index])
            if suggestions is not None and weights is not None:
                logits = with_prior(logits, suggestions[index], weights[index])
            loss, stats = ppo_loss(
                logits,
                values,
                actions[index],
                old_log_prob[index],
                normalise(advantages[index]),
                returns[index],
                algo.clip,
                cfg.value_coef,
                cfg.entropy_coef,
            )
            if warmup:  # the value head alone: the imitated policy stays as it was
                loss = (returns[index] - values).pow(2).mean()
            # in the warm-up only the value head's weights move
            only = learner.net.value.parameters() if warmup else None
            stats["grad_norm"] = clipped_step(learner, loss, run_dir, progress, only)
    return stats
