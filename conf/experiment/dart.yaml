# @package _global_
# One student of the beyond table's best learned agent (ours): DART imitation (Laskey et al.
# 2017) of the carry-on sweep, the teacher at the controls every step (beta stays 1), a tenth
# of its moves made at random with its labels kept; the egocentric net with the failed-move,
# time and visited channels; 1500 episodes of 32 lock-step envs (~7 min on 2 cores). Five
# such students acting as one are the row (make reproduce-table PROFILE=beyond).
#   python train.py +experiment=dart seed=0
defaults:
  - override /arch: egocentric
  - override /algo: dagger

env:
  bump_channel: true
  time_channel: true
  visited_channel: true
train:
  episodes: 1500
  num_envs: 32
  eval_every: 250
  eval_maps: 200
algo:
  teacher: sweep
  teacher_carry_on: true
  teacher_noise: 0.1
  beta_episodes: 100000
