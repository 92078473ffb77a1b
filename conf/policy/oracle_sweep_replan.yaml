# The re-planned sweep on the TRUE map (sensing stays noisy): an oracle, a privileged teacher
# (algo=dagger algo.teacher=oracle_sweep_replan) (rl_mapping.policies.planners.Sweep(oracle, replan)).
name: oracle_sweep_replan
