# @package _global_
# Table 1's ResNet row as the paper trained it: A2C, one env, 10,000 episodes (150,000
# updates): PROFILE=paper trains it on a GPU only (~40 h of this 2-core CPU).
#   python train.py +experiment=paper_resnet seed=0 device=cuda
defaults:
  - override /arch: resnet
