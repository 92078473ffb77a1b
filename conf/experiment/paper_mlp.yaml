# @package _global_
# Table 1's MLP row as the paper trained it: A2C, one env, 20-step rollouts, 10,000 episodes
# (150,000 updates), lr 1e-4 halved every 5000 episodes (every default of conf/train/paper.yaml);
# ours only: a 200-map held-out evaluation every 500 episodes for the learning curve and the
# time to score (it reads the env and the net, so training is the same with or without it).
# make reproduce-table (PROFILE=paper) trains 3 seeds of it.
#   python train.py +experiment=paper_mlp seed=0
defaults:
  - override /arch: mlp

train:
  eval_every: 500
