# Boustrophedon sweep over lanes 3 apart, then frontier (rl_mapping.planners.Sweep).
name: sweep
