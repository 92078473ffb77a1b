# The paper's Disaster Mapping environment: every default of rl_mapping.config.EnvConfig
# (25x25 Bernoulli(0.1) city, 3x3 sensor right w.p. 0.8, 300 steps, 4 moves, one drone).
