# The 1000 held-out maps of Table 1: every default of rl_mapping.config.EvalConfig.
