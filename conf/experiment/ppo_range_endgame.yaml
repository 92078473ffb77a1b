# @package _global_
# Reward with the sweep as a prior, held to its first pass (ours; issue #53): residual policy
# learning on the range sensor's carry-on fan sweep (conf/experiment/ppo_range_prior.yaml, lanes
# 5), at κ 3 where it comes back on the lanes between, but κ 30 on its first pass of lanes
# (algo.prior_weight_lanes, algo.prior_held_on: first_pass; π of any other move ≤ e^−30), so
# that the agent flies the sweep's first pass and learns by reward alone only on its way back.
# Why, measured before this recipe (100 validation maps, eval.seed 1; `python -m
# research.range_sweep_steps`, results/settings/README.md): the sweep never finishes its lanes
# (84% of its lane cells in 300 steps) and leaves 56.2 nats, 24.5 of them in 35.4 cells no
# reading touched (shadows of buildings); its gain per step falls from 1.7 nats in the first
# 150 steps (all on the first pass then) to 0.5 in the last 100 (the way back, lanes mostly read).
# The κ 3 prior pilot (whole episode) lost 12.79 from π, 0.08 at T 0.3: its sampling cost was
# spread over the first pass too, where the sweep reads ground nobody has read.
# 5,120 episodes a seed (the range prior pilots': 935 and 1,123 s): three inside issue #53's
# 5,400 s. Rule set before the pilot (as for every prior pilot): adopted only if a way of
# acting beats the sweep, paired on 200 validation maps, by more than its standard error.
#   python -m research.prior_trial ppo_range_endgame     # the pilot (seed 0)
#   python train.py +experiment=ppo_range_endgame seed=0
defaults:
  - ppo_range_prior
  - _self_

algo:
  prior_weight: 3.0
  prior_weight_lanes: 30.0
  prior_held_on: first_pass
train:
  episodes: 5120
