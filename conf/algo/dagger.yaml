# Imitate a planner with DAgger, then act alone (rl_mapping.learners.imitation; ours). Its keys and
# defaults (teacher, lr, batch_size, buffer, replay, beta_episodes): rl_mapping.config.DaggerConfig.
# Episodes, envs and evaluations come from the train group (train.episodes, ...).
defaults:
  - dagger_schema  # its keys and defaults: rl_mapping/config.py
  - _self_

name: dagger
