# The released code's CNN (model.py): 8x8/2 32 -> 4x4/2 64 -> 3x3/1 32, the 5x5 belief
# around the robot concatenated, FC 64 (rl_mapping.learners.nets.CnnReleased). Not the paper's text.
name: cnn_released
hidden: 64
