# Receding-horizon planner (rl_mapping.planners.Horizon): every non-reversing sequence of
# `horizon` moves scored by its exact expected entropy drop; the first move is taken.
name: horizon
horizon: 3
distance_cost: 0.1
