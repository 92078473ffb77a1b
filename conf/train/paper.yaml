# The paper's Training Details (SPEC.md). Schema: rl_mapping.config.TrainConfig.
episodes: 10000          # counted across envs: 10000 / num_envs lock-step batches
num_envs: 1              # one env, 20-step rollouts: 150,000 updates of 20 samples
n_steps: 20
gamma: 0.99
lr: 1.0e-4
lr_decay: 0.5
lr_decay_every: 5000     # episodes
max_grad_norm: 50.0
entropy_coef: 0.001
value_coef: 1.0
bootstrap_at_time_limit: false   # the paper treats the 300-step limit as terminal
checkpoint_every: 1000   # episodes
keep_checkpoints: 3      # newest episode checkpoints kept beside final.pt (0: all)
image_every: 1000        # episodes
eval_episodes: 1000      # held-out maps evaluated at the end
eval_every: 0            # episodes between held-out evaluations during training (0: none)
eval_maps: 200           # held-out maps of each (eval/return in TensorBoard)
resume: false            # true: continue this run dir; or the path of a run dir
progress: true
compile: false  # torch.compile the net (measured in `make bench`)
autocast: none  # none or bf16 (mixed precision for the net; measured in `make bench`)
