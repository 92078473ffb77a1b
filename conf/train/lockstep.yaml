# Ours, not the paper's: 16 lock-step envs, the loss averaged over 16 × 20 samples, so
# 10000 episodes are 625 batches and 9,375 updates (16× fewer than the paper's). Fast.
defaults:
  - paper
  - _self_

num_envs: 16
