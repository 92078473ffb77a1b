# @package _global_
# Learning from reward alone, round two (ours; issue #51): the reward-only recipe
# (conf/experiment/ppo_reward.yaml: PPO + GAE, 128 lock-step envs, the failed-move / time /
# visited channels, rewards × 0.1; no teacher, no planner, no imitation weights) trained for
# the score it is judged on, with a net that sees the whole window:
# - the objective: the 300-step limit is terminal (no bootstrap past it: the score stops
#   there and the time channel says so), γ 0.999, λ 0.95, 60-step rollouts (5 an episode);
# - the net: the egocentric MLP over three scales, 15×15 cells at 1, 3 and 7 cells a square
#   (the 3-cell level covers 45 of the window's 49 cells), computed once a step by the env
#   (env.observation=multiscale) instead of in every epoch;
# - CleanRL's defaults: value weight 0.5, gradient norm clipped at 0.5, orthogonal init with
#   a 0.01 policy head, Adam ε 1e-5, the learning rate annealed linearly to 0;
# - minibatches of 320 samples, as the first recipe's (24 of a 7,680-sample rollout).
# Its length fills the issue's budget (3 seeds in ≤ 3 h on 2 cores). Choices on the
# validation maps of train.eval_seed; Table 1's maps (eval.seed=0) only for the final row.
#   python train.py +experiment=ppo_reward_v2 seed=0
defaults:
  - ppo_reward
  - _self_

arch:
  init: orthogonal
algo:
  minibatches: 24
  gae_lambda: 0.95
env:
  observation: multiscale
  levels: 15x1,15x3,7x7
train:
  episodes: 20480
  n_steps: 60
  gamma: 0.999
  lr: 1.0e-4
  lr_schedule: linear
  adam_eps: 1.0e-5
  value_coef: 0.5
  max_grad_norm: 0.5
  bootstrap_at_time_limit: false
  average_last: 0
  checkpoint_every: 1024
  eval_every: 1280
