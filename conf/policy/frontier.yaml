# Frontier exploration done right (rl_mapping.policies.planners.Frontier): passability from the
# posterior with the prior, failed moves remembered. policy.utility=gain (default) | nearest.
name: frontier
