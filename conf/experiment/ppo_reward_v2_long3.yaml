# @package _global_
# Round two, carried on three times (ours; issue #51's lever 4, more experience): the carry-on
# stage of conf/experiment/ppo_reward_v2_long.yaml run once more, unchanged, from each seed's
# shipped weights of the second carry-on (models/ppo_reward_v2_long2/seed<s>, a fresh Adam):
# 8,960 episodes, the learning rate from 3e-5 annealed linearly to 0. Reward alone still.
# Choices on the validation maps of train.eval_seed; Table 1's maps (eval.seed=0) only for
# the final row.
#   python train.py +experiment=ppo_reward_v2_long3 seed=0
defaults:
  - ppo_reward_v2_long2
  - _self_

algo:
  init: models/ppo_reward_v2_long2/seed${seed}
