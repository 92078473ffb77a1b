# Receding-horizon planner (rl_mapping.policies.horizon.Horizon): every non-reversing sequence of
# policy.horizon (default 3) moves scored by its exact expected entropy drop; the first is taken.
# policy.pull=richest (with policy.distance_cost > 0) and policy.truncate=true as for agents.
name: horizon
