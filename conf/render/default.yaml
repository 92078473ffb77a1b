# evaluate.py render.gif=<path.gif> [render.episode=<held-out map index>]
gif: null
episode: 0
