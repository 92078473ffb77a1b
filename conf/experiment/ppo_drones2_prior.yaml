# @package _global_
# Reward with a planner prior, two drones sharing one belief (ours; issue #53): residual policy
# learning (Silver et al. 2018) on the setting's best planner. π ∝ exp(logits + κ · onehot(the
# team sweep's move)), κ = 3 (the maze's pilots: κ 3 beat κ 5): the sweep with its lanes split
# between the drones (sweeps.team_lanes) at the options its validation grid chose
# (results/tuning/drones2.json: lane_spacing 2, 416.33 on 200 validation maps), the best planner
# of the setting. The net's policy head starts near 0, so the team starts as the sweep with a few
# % of its moves elsewhere and learns by reward alone where to leave it; the sweep runs every
# step beside the net and is told the moves made. Otherwise the two-drone recipe
# (conf/experiment/ppo_drones2.yaml); the critic alone learns for the first 20 updates. 4,096
# episodes a seed: three inside issue #53's 5,400 s if a seed takes ≤ 1,800 s. Piloted (seed 0,
# 1,042 s; research/prior_trial.py, results/settings/drones2/prior_trial.json), not adopted: on
# 200 validation maps against the sweep, T 0.3 +0.05 ± 0.19, greedy −0.02 ± 0.02, T 0.6
# −0.04 ± 0.35, π −4.21 ± 0.37, none past the rule set before the pilot (one standard error).
#   python -m research.prior_trial ppo_drones2_prior     # the pilot (seed 0)
#   python train.py +experiment=ppo_drones2_prior seed=0
defaults:
  - ppo_drones2
  - _self_

algo:
  prior: sweep
  prior_weight: 3.0
  prior_options: {lane_spacing: 2}
  warmup_updates: 20
train:
  episodes: 4096
