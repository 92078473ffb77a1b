# @package _global_
# Learning from reward alone (ours): PPO + GAE on A2C's lock-step rollouts (128 envs,
# minibatches of 320), the egocentric net, the failed-move / time / visited channels, the
# 300-step limit a truncation (so the time channel tells the critic how much is left),
# rewards scaled by 0.1. No teacher, no planner, no imitation weights. The agent is the
# weight mean of the run's last two saves (episodes 11008 and 12032: train.average_last);
# the table samples it at temperature 0.4 (policy.temperature, chosen there). Every choice
# was made on the validation maps of train.eval_seed (results/rl/README.md); Table 1's maps
# (eval.seed=0) only for the final row.
#   python train.py +experiment=ppo_reward seed=0
defaults:
  - override /arch: egocentric
  - override /train: lockstep
  - override /algo: ppo

algo:
  minibatches: 8
env:
  time_channel: true
  bump_channel: true
  visited_channel: true
train:
  episodes: 12000
  num_envs: 128
  reward_scale: 0.1
  bootstrap_at_time_limit: true
  eval_every: 640
  eval_maps: 100
  eval_seed: 1
  eval_episodes: 1000
  average_last: 2
