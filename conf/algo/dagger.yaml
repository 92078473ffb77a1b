# Imitate a planner with DAgger, then act alone (rl_mapping.imitation; ours). Its keys and
# defaults (teacher, lr, batch_size, buffer, replay, beta_episodes): rl_mapping.config.AlgoConfig.
# Episodes, envs and evaluations come from the train group (train.episodes, ...).
name: dagger
