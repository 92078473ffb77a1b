# Imitate a planner with DAgger, then act alone (rl_mapping.imitation; ours).
# Episodes, envs and evaluations come from the train group (train.episodes, ...).
name: dagger
teacher: sweep
lr: 1.0e-3
batch_size: 256
buffer: 200000
replay: 1
beta_episodes: 1000
