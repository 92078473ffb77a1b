# @package _global_
# Round two, carried on (ours; issue #51's lever 4, more experience): each seed of the
# round-two recipe (conf/experiment/ppo_reward_v2.yaml) trained 8,960 episodes more from its
# shipped final weights (models/ppo_reward_v2/seed<s>, a fresh Adam), the learning rate from
# 3e-5 annealed linearly to 0 again; everything else the recipe's. Reward alone still: the
# weights it starts from were trained by reward alone. Choices on the validation maps of
# train.eval_seed; Table 1's maps (eval.seed=0) only for the final row.
#   python train.py +experiment=ppo_reward_v2_long seed=0
defaults:
  - ppo_reward_v2
  - _self_

algo:
  init: models/ppo_reward_v2/seed${seed}
train:
  episodes: 8960
  lr: 3.0e-5
  eval_every: 1280
