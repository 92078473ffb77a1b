# The released code's README runs (MLP, CNN): lr 3e-4, 20k episodes, one env; use with
# env.num_actions=6 and arch=cnn_released for its CNN. Not the paper's Training Details.
defaults:
  - paper
  - _self_

lr: 3.0e-4
episodes: 20000
