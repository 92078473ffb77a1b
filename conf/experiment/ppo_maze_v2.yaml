# @package _global_
# Reward alone on Prim's mazes, round two (ours; issue #53): the round-two recipe
# (conf/experiment/ppo_reward_v2.yaml: the limit terminal, γ 0.999, 60-step rollouts, the
# egocentric net over 15×15 at 1, 3 and 7 cells, CleanRL's defaults, the learning rate
# annealed to 0) moved into the maze setting; no teacher, no planner, no imitation weights.
# Its length (10,240 episodes, ~1,400 s a seed two processes at a time on this 2-core CPU,
# from the round-two recipe's samples a second) keeps 3 seeds inside the issue's 5,400 s.
# Choices on the validation mazes of train.eval_seed; the test mazes (eval.seed=0) only for
# the final row.
#   python train.py +experiment=ppo_maze_v2 seed=0
defaults:
  - ppo_reward_v2
  - _self_

env:
  map: prims
train:
  episodes: 10240
