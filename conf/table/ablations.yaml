# The paper's A2C one change at a time (`make ablations`; rl_mapping.experiments.ablations):
# each variant is the base recipe (conf/experiment/<base>.yaml) with its train.py overrides,
# 3 seeds each; `change` is the table's label, naming the key it changes.
base: ablation_base
variants:  # in the order they run (one_env last: 16× the updates)
  base: {change: "16 lock-step envs, the paper's hyper-parameters", overrides: []}
  lr_x16: {change: "train.lr=1.6e-3 (16 envs, lr scaled with the batch)", overrides: [train.lr=1.6e-3]}
  reward_x0.1: {change: train.reward_scale=0.1, overrides: [train.reward_scale=0.1]}
  value_coef_0.25: {change: train.value_coef=0.25, overrides: [train.value_coef=0.25]}
  bootstrap: {change: train.bootstrap_at_time_limit=true, overrides: [train.bootstrap_at_time_limit=true]}
  time_channel: {change: env.time_channel=true, overrides: [env.time_channel=true]}
  entropy_0.01: {change: train.entropy_coef=0.01, overrides: [train.entropy_coef=0.01]}
  stagger:
    change: "train.stagger=true (env i starts i·T/16 steps ahead; seeds one after another)"
    overrides: [train.stagger=true]
  one_env: {change: "train.num_envs=1 (the paper's single env: 16× the updates)", overrides: [train.num_envs=1]}
