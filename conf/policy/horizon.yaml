# Receding-horizon planner (rl_mapping.policies.planners.Horizon): every non-reversing sequence of
# policy.horizon (default 3) moves scored by its exact expected entropy drop; the first is taken.
name: horizon
