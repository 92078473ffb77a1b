"""A trial for "search with a learned value" (results/beyond/README.md): one-step lookahead
with a reward-trained agent's own critic, in the belief model.

For each move a, K maps are drawn from the current belief (each cell occupied with its belief
probability, the drone's cell free), the move is made on each, and
    Q(a) = mean_k [ reward_scale · r_k + γ · V(s'_k) ]      (V = 0 after the last step).
The agent then acts by argmax Q, or samples from π(a|s) · exp((Q(a) − max Q) / τ).

    python -m research.lookahead_trial --seed 0 --maps 50      # validation maps (eval.seed 1)
    python -m research.lookahead_trial --recipe ppo_reward_v2_long --maps 100   # round two
"""

from __future__ import annotations

import argparse
import time

import torch

from rl_mapping.env.mapping_env import MappingEnv
from rl_mapping.learners.acting import agent_policy
from rl_mapping.learners.loading import load_agent
from rl_mapping.policies.baselines import sample
from rl_mapping.policies.evaluation import evaluate
from rl_mapping.run.recipes import recipe


def lookahead_policy(net, samples: int, gamma: float, scale: float, tau: float | None, seed: int):
    """`(env) -> actions [B]`: argmax Q (tau None) or π·exp(A/τ); draws from its own generator."""
    gen = torch.Generator().manual_seed(seed)
    models: dict[int, MappingEnv] = {}

    def policy(env: MappingEnv) -> torch.Tensor:
        st = env.state
        assert st is not None
        B, A, K = env.num_envs, env.num_actions, samples
        lanes = B * A * K  # lane b·A·K + a·K + k: env b, move a, drawn map k
        model = models.setdefault(lanes, MappingEnv(env.cfg, lanes))
        part = {
            k: v.repeat_interleave(A * K, 0) if torch.is_tensor(v) else v
            for k, v in env.state_dict().items()
        }
        model.load_state_dicts([part])
        assert model.state is not None
        drawn = torch.rand(part["logodds"].shape, generator=gen) < torch.sigmoid(part["logodds"])
        drawn[torch.arange(lanes), part["cell"]] = False  # the drone stands on a free cell
        model.state.occupied = drawn
        model.state.sensor_noise = torch.rand(part["sensor_noise"].shape, generator=gen)
        with torch.no_grad():
            reward, _ = model.step(torch.arange(A).repeat_interleave(K).repeat(B))
            last = st.t + 1 >= env.episode_length
            value = torch.zeros(lanes) if last else net(model.observe())[1]
            q = (scale * reward + gamma * value).view(B, A, K).mean(2)  # [B, A]
            if tau is None:
                return q.argmax(1)
            logits, _ = net(env.observe())
            mixed = torch.log_softmax(logits, 1) + (q - q.max(1, keepdim=True).values) / tau
        return sample(torch.softmax(mixed, 1), env.action_noise())

    return policy


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=0, help="models/<recipe>/seed<s>")
    parser.add_argument("--recipe", default="ppo_reward", help="a shipped reward recipe")
    parser.add_argument("--maps", type=int, default=50)
    parser.add_argument("--samples", type=int, default=8, help="maps drawn per move")
    args = parser.parse_args()
    torch.set_num_threads(1)
    app = recipe(args.recipe)
    net, _, _ = load_agent(f"models/{args.recipe}/seed{args.seed}", app.env, "cpu")
    gamma, scale = app.train.gamma, app.train.reward_scale
    trials = {
        "π (sampling)": agent_policy(net),
        "π (greedy)": agent_policy(net, greedy=True),
        "argmax Q": lookahead_policy(net, args.samples, gamma, scale, None, 0),
        "π·exp(A/0.05)": lookahead_policy(net, args.samples, gamma, scale, 0.05, 0),
    }
    for name, policy in trials.items():
        start = time.perf_counter()
        with torch.no_grad():
            result = evaluate(policy, app.env, args.maps, app.train.eval_seed, args.maps)
        print(f"{name}: {result['mean']:.2f} ({time.perf_counter() - start:.0f} s)", flush=True)


if __name__ == "__main__":
    main()
