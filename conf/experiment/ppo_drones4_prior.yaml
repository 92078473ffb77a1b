# @package _global_
# Four drones' round eleven with the tuned team frontier as a prior (ours; issue #53): PPO from
# reward acting on logits + κ · onehot(the frontier's move for each drone), κ = 3 as the maze's
# headline (residual policy learning), the frontier at the point drones4's validation grid
# chose (results/tuning/drones4.json: distance cost 0.02, claim radius 0). A pilot's recipe,
# not a row of the table: `python -m research.prior_trial ppo_drones4_prior --episodes 1536`
# (1,536 episodes in 668 s, so ~1,800 s a seed for 4,096; on 200 validation maps greedy and
# T = 0.3 tie the frontier alone to the map, π 1.48 below: results/settings/README.md).
#   python train.py +experiment=ppo_drones4_prior seed=0
defaults:
  - ppo_drones4
  - _self_

algo:
  prior: frontier
  prior_weight: 3.0
  prior_options: {distance_cost: 0.02, claim_radius: 0}
  warmup_updates: 20
