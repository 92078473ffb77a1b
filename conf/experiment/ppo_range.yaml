# @package _global_
# Learning from reward alone with the range sensor (ours): the reward-only recipe
# (conf/experiment/ppo_reward.yaml) with the occluded 5-cell, 90° range sensor that turns
# (6 actions: 4 moves, turn left / right by 30°), on the paper's prior; the egocentric net
# gets the footprint channel of the current heading. Choices made on the validation maps of
# train.eval_seed (results/settings/README.md); the test maps (eval.seed=0) only for the
# final row.
#   python train.py +experiment=ppo_range seed=0
defaults:
  - ppo_reward

# 32 lock-step envs and minibatches of 160: the reward-only recipe when these were chosen
# (it moved to 128 envs after them: results/rl/README.md item 9)
algo:
  minibatches: 4
env:
  sensor: range
  num_actions: 6
train:
  num_envs: 32
  # 3840 episodes, the learning rate halved at 2560 (not 5000): the reward-only seeds'
  # validation curves rose after the halving, which a run this short would never reach;
  # six runs (two settings × 3 seeds) share the 4-hour budget
  episodes: 3840
  lr_decay_every: 2560
