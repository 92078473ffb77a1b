# Actor-critic trunk from rl_mapping.learners.nets.ARCHS (paper: Architecture Design).
name: resnet
