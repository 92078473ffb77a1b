# Baseline from rl_mapping.policies.baselines (defaults of the other keys: rl_mapping.config.PolicyConfig).
name: random
