# PPO with GAE(lambda) on A2C's rollouts (rl_mapping.learners.ppo; ours). Its keys and defaults (clip,
# epochs, minibatches, gae_lambda, warmup_updates, init): rl_mapping.config.PPOConfig.
# Rollout length, envs, gamma, lr and its schedule, clipping, value and entropy weights and
# train.reward_scale come from the train group. Fine-tune a DAgger agent:
#   python train.py algo=ppo arch=egocentric 'algo.init=models/dagger/seed${seed}'
defaults:
  - ppo_schema  # its keys and defaults: rl_mapping/config.py
  - _self_

name: ppo
