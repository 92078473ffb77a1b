# python evaluate.py policy=myopic|infogain|frontier|sweep|horizon|random|checkpoint [policy.path=...]
# Every key and its default: rl_mapping/config.py (EvalApp); the files chosen below set only
# what differs from those defaults.
defaults:
  - eval_schema
  - env: disaster
  - policy: myopic
  - eval: default
  - render: default
  - _self_

hydra:
  run:
    dir: outputs/eval/${policy.name}/${now:%Y-%m-%d_%H-%M-%S-%f}
  job:
    chdir: false
  job_logging:  # what rl_mapping prints goes to the console itself; the run dir keeps a log
    root:
      handlers: [file]
