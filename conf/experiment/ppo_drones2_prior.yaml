# @package _global_
# Reward with a planner prior, two drones sharing one belief (ours; issue #53): residual policy
# learning (Silver et al. 2018) on the setting's best planner. π ∝ exp(logits + κ · onehot(the
# team sweep's move)), κ = 5: the sweep with its lanes split between the drones
# (sweeps.team_lanes) at its defaults, the best planner of the setting on its validation maps. The
# net's policy head starts near 0, so the team starts as the sweep with a few % of its moves
# elsewhere and learns by reward alone where to leave it; the sweep runs every step beside the net
# and is told the moves made. Otherwise the two-drone recipe (conf/experiment/ppo_drones2.yaml);
# the critic alone learns for the first 20 updates. Not run: the tuned team sweep is already above
# the oracle sweep at its defaults (results/settings/README.md, round three). Its length is
# untimed (the team sweep beside the net is slower than the range sweep or the maze's frontier):
# time a pilot before any full run.
#   python train.py +experiment=ppo_drones2_prior seed=0
defaults:
  - ppo_drones2
  - _self_

algo:
  prior: sweep
  prior_weight: 5.0
  warmup_updates: 20
train:
  episodes: 3072
