# The sweep re-planned every step (rl_mapping.policies.planners.Sweep(replan=True)): the pattern whose
# remaining lane cells make the shortest tour from the drone; no memory of its progress, so
# that a student imitating it (algo=dagger algo.teacher=sweep_replan) can see all it decides by.
name: sweep_replan
