# @package _global_
# DAgger(horizon) + PPO fine-tuning (ours; a lever of the beyond table): each seed of
# conf/experiment/dagger_horizon.yaml fine-tuned by PPO from its weights (algo.init, set per
# seed by the table: its cached run's dir), the critic warmed up for 50 updates first; 1024
# episodes of 32 lock-step envs, 60-step rollouts (an update ends every episode).
#   python train.py +experiment=dagger_ppo seed=0 'algo.init=<a dagger_horizon run dir>'
defaults:
  - override /arch: egocentric
  - override /algo: ppo

env:  # dagger_horizon's: the failed-move and time channels
  bump_channel: true
  time_channel: true
train:
  episodes: 1024
  num_envs: 32
  n_steps: 60
  lr: 1.0e-4
  lr_decay_every: 1000000000
  max_grad_norm: 0.5
  value_coef: 0.5
  reward_scale: 0.1
  eval_every: 256
  eval_maps: 200
algo:
  warmup_updates: 50
