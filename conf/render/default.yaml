# evaluate.py render.gif=<path.gif> [render.episode=<held-out map index>]: rl_mapping.config.RenderConfig.
