# Held-out maps (rl_mapping.seeding.EVAL_EPISODES). Schema: rl_mapping.config.EvalConfig.
episodes: 1000
seed: 0
batch_size: 1000
device: auto   # auto: CUDA when present
progress: true
