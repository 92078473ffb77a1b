# python train.py arch=mlp|cnn|resnet [train.episodes=...] [seed=...] [device=cuda]
defaults:
  - env: disaster
  - arch: mlp
  - train: paper
  - algo: a2c
  - _self_

seed: 0
device: auto   # auto: CUDA when present
threads: 0     # torch CPU threads (0: torch's default, one per core)

hydra:
  run:
    # A new dir per run; train.resume=<run dir> (or latest) trains on in an earlier one.
    dir: outputs/train/${arch.name}/seed${seed}/${now:%Y-%m-%d_%H-%M-%S-%f}
  sweep:
    dir: multirun/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${hydra.job.override_dirname}
  job:
    chdir: false
  job_logging:  # what rl_mapping prints goes to the console itself; the run dir keeps a log
    root:
      handlers: [file]
