"""What train.py and evaluate.py do around Hydra: command-line overrides checked before Hydra
composes them (one line naming a misspelt key or group option, with the allowed ones), the
run dir of a refused run removed, and the run dir named at the end; and the evaluate.py
command line that reproduces a shipped agent's row (`evaluate_command`)."""

from __future__ import annotations

import dataclasses
import difflib
import shutil
import typing
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from rl_mapping.compose import override
from rl_mapping.config import ALGOS, ConfigError, EnvConfig
from rl_mapping.runinfo import REPO, say

CONF = REPO / "conf"


def group_options(group: str, conf: Path = CONF) -> list[str]:
    """The options of a config group: the yaml files of conf/<group>/."""
    return sorted(p.stem for p in (conf / group).glob("*.yaml"))


def near(word: str, choices: list[str]) -> str:
    close = difflib.get_close_matches(word, choices, n=1)
    return f"did you mean {close[0]!r}? " if close else ""


def check_key(key: str, schema: type, algo: str | None = None) -> None:
    """`key` ("train.episodes") must name a field of `schema`, level by level; an `algo.*`
    key one of algorithm `algo`'s (None: of any algorithm, e.g. when a recipe picks it)."""
    kind: typing.Any = schema
    parts = key.split(".")
    if parts[0] == "algo" and len(parts) > 1 and "algo" in typing.get_type_hints(schema):
        kinds = [ALGOS[algo]] if algo in ALGOS else list(ALGOS.values())
        fields = sorted({f.name for kind in kinds for f in dataclasses.fields(kind)})
        if parts[1] not in fields:
            hint = near(parts[1], fields)
            where = f"algo={algo} ({kinds[0].__name__})" if algo in ALGOS else "algo"
            allowed = [f"algo.{f}" for f in fields]
            raise ConfigError(f"{key}: not a key of {where}; {hint}choose from {allowed}")
        return
    for depth, part in enumerate(parts):
        if not (isinstance(kind, type) and dataclasses.is_dataclass(kind)):
            return  # below a plain field (e.g. a dict): Hydra's own checks apply
        fields = [f.name for f in dataclasses.fields(kind)]
        if part not in fields:
            where = ".".join(parts[:depth]) or "the config"
            prefix = ".".join(parts[:depth])
            hint = near(part, fields)
            allowed = [f"{prefix}.{f}" if prefix else f for f in fields]
            raise ConfigError(f"{key}: not a key of {where}; {hint}choose from {allowed}")
        kind = typing.get_type_hints(kind)[part]


def check_overrides(argv: list[str], schema: type, conf: Path = CONF) -> None:
    """Every `key=value` of `argv` names a key of `schema`, and every `group=option` (also
    `+experiment=<name>`) an option in conf/<group>/; Hydra's flags and `hydra.*` keys pass.
    Raises ConfigError with one line naming the key and what is allowed."""
    groups = dict(arg.lstrip("+~").split("=", 1) for arg in argv if "=" in arg)
    # the algorithm whose keys algo.* may set: the chosen one, a2c by default (unknown when
    # a recipe may choose it; then Hydra checks against the recipe's algorithm)
    algo = None if "experiment" in groups else groups.get("algo", "a2c")
    for arg in argv:
        if arg.startswith("-") or "=" not in arg:
            continue
        key, value = arg.split("=", 1)
        key = key.lstrip("+~")
        if key.startswith("hydra") or "/" in key:
            continue
        if "." not in key and (conf / key).is_dir():
            options = group_options(key, conf)
            for choice in value.split(","):  # a multirun sweep lists several
                if choice and choice not in options:
                    hint = near(choice, options)
                    raise ConfigError(
                        f"{key}={choice!r} is not allowed: {hint}choose one of {options}"
                    )
            continue
        check_key(key, schema, algo)


MIN_FREE_BYTES = 50 * 2**20  # below this a run could not write its first checkpoint


def check_disk(argv: list[str], default: str = "outputs") -> None:
    """Refuse, before Hydra makes the run dir, a run whose dir (`hydra.run.dir=…`, else
    `outputs/`) lies on a full disk: one line instead of Hydra's traceback."""
    import os

    target = Path(default)
    for arg in argv:
        if arg.startswith(("hydra.run.dir=", "hydra.sweep.dir=")):
            target = Path(arg.split("=", 1)[1])
    existing = target.resolve()
    while not existing.exists() and existing != existing.parent:
        existing = existing.parent
    free = shutil.disk_usage(existing).free
    if free < MIN_FREE_BYTES:
        raise OSError(
            28,
            f"no space left: {free / 2**20:.0f} MB free (pass hydra.run.dir=<elsewhere>)",
            os.fspath(existing),
        )


def remove_if_empty(run_dir: Path) -> None:
    """Remove a refused run's dir when it holds nothing but Hydra's own files (its .hydra/
    and an empty or one-line log), so refusals leave no empty run dirs behind."""
    if not run_dir.is_dir():
        return
    left = [p for p in run_dir.iterdir() if p.name != ".hydra" and not p.name.endswith(".log")]
    if not left:
        shutil.rmtree(run_dir, ignore_errors=True)
        for parent in run_dir.parents:  # outputs/eval/<policy>/ made for it alone, too
            if parent.name == "outputs" or "outputs" not in parent.parts:
                break
            try:
                parent.rmdir()  # only while empty
            except OSError:
                break


@contextmanager
def no_dir_left_on_refusal(run_dir: Path) -> Iterator[None]:
    """Around `runs.exit_codes()`: a run refused at start-up (exit 2) leaves no empty run dir."""
    try:
        yield
    except SystemExit as stop:
        if stop.code == 2:
            remove_if_empty(run_dir)
        raise


HYDRA_FILES = (".hydra/config.yaml", ".hydra/hydra.yaml", ".hydra/overrides.yaml")


@contextmanager
def existing_run_kept(argv: list[str], log: str) -> Iterator[None]:
    """A command pointed at an existing dir (`hydra.run.dir=<dir>`, e.g. a refused resume)
    leaves it as it was when it is refused (exit 2): Hydra writes its .hydra/*.yaml and the
    `log` there before any check runs, so their bytes are kept and put back."""
    target = next((a.split("=", 1)[1] for a in argv if a.startswith("hydra.run.dir=")), None)
    run_dir = Path(target) if target else None
    kept: dict[Path, bytes | None] = {}
    if run_dir is not None and run_dir.is_dir():
        for name in (*HYDRA_FILES, log):
            path = run_dir / name
            kept[path] = path.read_bytes() if path.is_file() else None
    try:
        yield
    except SystemExit as stop:
        if stop.code == 2:
            for path, data in kept.items():
                if data is None:
                    path.unlink(missing_ok=True)
                else:
                    path.write_bytes(data)
        raise


@contextmanager
def refusals(*more: type[Exception]) -> Iterator[None]:
    """A refused command in one line on stderr: a bad config (or one of `more`, e.g. a bad
    checkpoint) exits 2, a file-system error (full disk, read-only dir) 1. Needs no torch:
    `refuse_early` runs it before the imports, `runs.exit_codes` around the whole run."""
    import sys

    refused: tuple[type[Exception], ...] = (ConfigError, *more)
    try:
        yield
    except refused as err:
        say(f"error: {err}", file=sys.stderr)
        sys.exit(2)
    except OSError as err:
        say(f"error: {err.strerror or err} ({err.filename or 'a file'})", file=sys.stderr)
        sys.exit(1)


def refuse_early(argv: list[str], schema: type) -> None:
    """The checks that need no torch, run before train.py and evaluate.py import it: a
    misspelt key or group option (exit 2) or a full disk (exit 1), in one line, in well under
    a second instead of after the ~3 s of importing torch and Hydra."""
    with refusals():
        check_overrides(argv, schema)
        check_disk(argv)


def env_overrides(env: EnvConfig) -> list[str]:
    """The `env.<key>=<value>` overrides that make the paper's env into `env`."""
    default = dataclasses.asdict(EnvConfig())
    return [
        override(f"env.{key}", value)
        for key, value in dataclasses.asdict(env).items()
        if default[key] != value
    ]


def evaluate_command(folder: str, env: EnvConfig, *, temperature: float = 1.0) -> str:
    """The evaluate.py command line that reproduces a shipped agent's row (`temperature`: 1
    samples from π, 0 is greedy)."""
    parts = ["python evaluate.py policy=checkpoint", f"policy.path={folder}", *env_overrides(env)]
    if temperature == 0:
        parts.append("policy.greedy=true")
    elif temperature != 1:
        parts.append(f"policy.temperature={temperature:g}")
    return " ".join(parts)
