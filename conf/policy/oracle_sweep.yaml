# The sweep on the TRUE map (sensing stays noisy): an oracle, the reference for perfect
# knowledge of the map (rl_mapping.policies.planners.Sweep(oracle=True)).
name: oracle_sweep
