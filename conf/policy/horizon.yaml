# Receding-horizon planner (rl_mapping.policies.horizon.Horizon): every non-reversing sequence of
# policy.horizon (default 3) actions scored by its exact expected entropy drop; the first is taken.
# With a sensor that turns (env.sensor=range env.num_actions=6) the sequences hold the turns and
# each step reads the fan where the most likely map leaves its line of sight free.
# policy.pull=richest (with policy.distance_cost > 0) and policy.truncate=true as for agents.
name: horizon
