# The first frontier rule (rl_mapping.policies.baselines.frontier): the old table's row.
name: frontier_classic
