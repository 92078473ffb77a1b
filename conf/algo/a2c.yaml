# The paper's A2C (rl_mapping.learners.a2c); its settings are the train group's.
defaults:
  - a2c_schema  # its keys and defaults: rl_mapping/config.py
  - _self_

name: a2c
