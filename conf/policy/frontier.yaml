# Frontier exploration done right (rl_mapping.planners.Frontier): passability from the
# posterior with the prior, failed moves remembered. utility: nearest | gain.
name: frontier
utility: gain       # or nearest: the nearest never-read cell
distance_cost: 0.1
