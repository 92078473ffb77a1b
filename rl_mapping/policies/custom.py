"""Your own policy from a file or module: `evaluate.py policy=python policy.target=<where>`.

`<where>` is `path/to/file.py:Name` or `package.module:Name`; `Name` is a policy (a callable
`(env) -> actions [B·D]`, optionally with `reset(env)`) or a class built with no arguments.
"""

from __future__ import annotations

import importlib
import importlib.util
import inspect
from pathlib import Path

from rl_mapping.config import ConfigError


def load_policy(target: str):
    """The policy named by `target`; a bad target is one line naming it (ConfigError)."""
    where, _, name = target.rpartition(":")
    if not where or not name:
        raise ConfigError(f"policy.target={target!r}: expected <file.py or module>:<name>")
    try:
        if where.endswith(".py"):
            path = Path(where)
            if not path.is_file():
                raise ConfigError(f"policy.target={target!r}: no such file {path}")
            spec = importlib.util.spec_from_file_location(path.stem, path)
            assert spec is not None and spec.loader is not None
            module = importlib.util.module_from_spec(spec)
            spec.loader.exec_module(module)
        else:
            module = importlib.import_module(where)
    except ConfigError:
        raise
    except Exception as err:  # its own import failed: say so in one line
        raise ConfigError(f"policy.target={target!r}: importing it failed ({err!r})") from None
    found = getattr(module, name, None)
    if found is None:
        raise ConfigError(f"policy.target={target!r}: {where} has no {name!r}")
    policy = found() if inspect.isclass(found) else found
    if not callable(policy):
        raise ConfigError(f"policy.target={target!r}: {name} is not callable (env -> actions)")
    return policy
