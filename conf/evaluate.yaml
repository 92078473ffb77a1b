# python evaluate.py policy=myopic|infogain|random|checkpoint [policy.path=...]
defaults:
  - env: disaster
  - policy: myopic
  - eval: default
  - render: default
  - _self_

threads: 0   # torch CPU threads (0: torch's default)

hydra:
  run:
    dir: outputs/eval/${policy.name}/${now:%Y-%m-%d_%H-%M-%S-%f}
  job:
    chdir: false
  job_logging:  # what rl_mapping prints goes to the console itself; the run dir keeps a log
    root:
      handlers: [file]
