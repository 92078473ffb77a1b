# The sweep's first pass of lanes, then the receding-horizon search for good
# (rl_mapping.policies.handover.Handover; ours). The sweep's options (policy.carry_on,
# policy.lane_spacing, policy.skip_nats) and the search's (policy.horizon, policy.distance_cost,
# policy.pull, policy.truncate) both apply.
name: handover
carry_on: true
pull: richest
