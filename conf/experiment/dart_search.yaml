# @package _global_
# Expert iteration (ours): one student of the beyond table's first row fine-tuned by DART
# towards its own ensemble searching (the five students of models/dart_ensemble/seed<e> acting
# on their logits + 2 × the horizon-4 planner's score of each first move, as evaluate.py's
# policy.search_weight=2 policy.horizon=4 policy.distance_cost=0.3), from its own weights;
# 320 more episodes of 32 lock-step envs on fresh training maps (~2 min on 2 cores). Student
# s belongs to ensemble e = s // 5 (algo.teacher_path below):
#   python train.py +experiment=dart_search seed=7
defaults:
  - override /arch: egocentric
  - override /algo: dagger

env:
  bump_channel: true
  time_channel: true
  visited_channel: true
train:
  episodes: 320
  num_envs: 32
  eval_every: 160
  eval_seed: 1  # the curve on validation maps
  eval_maps: 200
algo:
  teacher: checkpoint
  teacher_path: models/dart_ensemble/seed${floordiv:${seed},5}
  teacher_search_weight: 2.0
  teacher_horizon: 4
  teacher_distance_cost: 0.3
  teacher_noise: 0.1
  beta_episodes: 100000
  lr: 3e-4
  init: models/dart/seed${seed}
