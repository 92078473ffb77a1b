# Boustrophedon sweep over lanes 3 apart, then frontier (rl_mapping.policies.planners.Sweep).
# policy.carry_on=true (ours): on past the lane cells a detour skipped, not back to them.
name: sweep
