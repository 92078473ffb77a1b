# Baseline from rl_mapping.baselines.BASELINES.
name: random
path: null
greedy: false
transfer: false
