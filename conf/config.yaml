# python train.py arch=mlp|cnn|resnet|egocentric [train=lockstep] [algo=ppo|dagger] [seed=1]
# Every key and its default: rl_mapping/config.py (TrainApp); the files chosen below set only
# what differs from those defaults. `python train.py --cfg job` prints the composed config.
defaults:
  - train_schema
  - env: disaster
  - arch: mlp
  - train: paper
  - algo: a2c
  - _self_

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
