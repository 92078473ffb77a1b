# python train.py arch=mlp|cnn|resnet [train.episodes=...] [seed=...] [device=cuda]
defaults:
  - env: disaster
  - arch: mlp
  - train: paper
  - _self_

seed: 0
device: auto   # auto: CUDA when present

hydra:
  run:
    # One dir per (arch, seed): train.resume=true continues it; a fresh run refuses to
    # overwrite its checkpoints. Pass hydra.run.dir=... for another.
    dir: outputs/train/${arch.name}/seed${seed}
  sweep:
    dir: multirun/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${hydra.job.override_dirname}
  job:
    chdir: false
