# Frontier-based exploration (Yamauchi 1997), from rl_mapping.baselines.
name: frontier
path: null
greedy: false
transfer: false
