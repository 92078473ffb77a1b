# @package _global_
# The base of `make ablations` (results/ablations.md): the paper's A2C and hyper-parameters
# with 16 lock-step envs (the quick profile's setting) and a constant learning rate; each
# variant (rl_mapping/experiments/ablations.py VARIANTS) changes one key of it, as a train.py override.
#   python train.py +experiment=ablation_base train.episodes=1000 seed=0 [train.lr=1.6e-3]
train:
  num_envs: 16
  eval_episodes: 1000
  lr_decay_every: 1000000000
