# Ours: full-resolution 15x15 crop around the drone + the whole window pooled to 7x7,
# an MLP of two layers (rl_mapping.learners.nets.Egocentric). Made for imitation (algo=dagger).
name: egocentric
