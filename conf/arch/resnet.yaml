# Actor-critic trunk from rl_mapping.nets.ARCHS (paper: Architecture Design).
name: resnet
