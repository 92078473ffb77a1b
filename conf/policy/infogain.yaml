# Baseline from rl_mapping.baselines.BASELINES.
name: infogain
path: null
greedy: false
transfer: false
