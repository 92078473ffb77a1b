# @package _global_
# DAgger imitation of the receding-horizon planner (ours; the beyond table's recipe before
# DART): beta falls from 1 to 0 over 500 episodes; the egocentric net with the failed-move
# and time channels; 1500 episodes of 32 lock-step envs.
#   python train.py +experiment=dagger_horizon seed=0
defaults:
  - override /arch: egocentric
  - override /algo: dagger

env:
  bump_channel: true
  time_channel: true
train:
  episodes: 1500
  num_envs: 32
  eval_every: 250
  eval_maps: 200
algo:
  teacher: horizon
  beta_episodes: 500
