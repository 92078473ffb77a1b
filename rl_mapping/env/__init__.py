"""The world: the belief's maths, map priors, sensors, the batched env and what it shows.

Imports only the base modules above it (config, hardware, …). `mapping_env.MappingEnv` is the
env; `gym` wraps it for Gymnasium; `render` draws it.
"""
