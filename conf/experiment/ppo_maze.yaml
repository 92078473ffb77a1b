# @package _global_
# Learning from reward alone where hand-design is hard (ours): the reward-only recipe
# (conf/experiment/ppo_reward.yaml: PPO + GAE, the egocentric net, the failed-move / time /
# visited channels) trained on Prim's mazes. Choices made on the validation mazes of
# train.eval_seed (results/settings/README.md); the test mazes (eval.seed=0) only for the
# final row.
#   python train.py +experiment=ppo_maze seed=0
defaults:
  - ppo_reward

# 32 lock-step envs and minibatches of 160: the reward-only recipe when these were chosen
# (it moved to 128 envs after them: results/rl/README.md item 9)
algo:
  minibatches: 4
env:
  map: prims
train:
  num_envs: 32
  # 3840 episodes, the learning rate halved at 2560 (not 5000): the reward-only seeds'
  # validation curves rose after the halving, which a run this short would never reach;
  # six runs (two settings × 3 seeds) share the 4-hour budget
  episodes: 3840
  lr_decay_every: 2560
