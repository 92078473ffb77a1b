"""The project's refusals, in a module that imports nothing, so any layer can raise them."""


class ConfigError(ValueError):
    """A config value that is not allowed; the message names the key."""
