# Baseline from rl_mapping.baselines.BASELINES.
name: myopic
path: null
greedy: false
transfer: false
