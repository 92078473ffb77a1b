# Baseline from rl_mapping.baselines (defaults of the other keys: rl_mapping.config.PolicyConfig).
name: myopic
