# python evaluate.py policy=myopic|infogain|random|checkpoint [policy.path=...]
defaults:
  - env: disaster
  - policy: myopic
  - eval: default
  - _self_


hydra:
  run:
    dir: outputs/eval/${policy.name}/${now:%Y-%m-%d_%H-%M-%S}
  job:
    chdir: false
