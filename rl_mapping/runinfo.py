"""Provenance and safe writes: the git revision, atomic JSON."""

from __future__ import annotations

import json
import os
import subprocess
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

# The repository: conf/, models/ and results/ sit beside the package.
REPO = Path(__file__).resolve().parent.parent


# What `-dirty` does not look at: the generated records and pages. A table written while an
# earlier one of the same command changed results/ was still made by the committed code.
NOT_CODE = (":(exclude)results", ":(exclude)docs", ":(exclude)README.md")


def git_revision() -> str:
    """`git describe`-like revision of the code, with `-dirty` when the code (anything but
    results/, docs/ and README.md) has uncommitted changes."""
    root = REPO
    try:
        rev = subprocess.run(
            ["git", "rev-parse", "HEAD"], cwd=root, capture_output=True, text=True, check=True
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "--untracked-files=no", "--", ".", *NOT_CODE],
            cwd=root,
            capture_output=True,
            text=True,
            check=True,
        ).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"
    return rev + ("-dirty" if dirty else "")


def cpu_name() -> str:
    """The processor's model name (Linux), with the core count."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return f"{line.split(':', 1)[1].strip()}, {os.cpu_count()} cores"
    except OSError:
        pass
    return f"CPU, {os.cpu_count()} cores"


def provenance(device: str = "cpu") -> dict[str, str]:
    """What every table's meta says of where and when it was made: the device (the GPU's
    name for a CUDA device, else the processor's), the git revision and the UTC minute."""
    from datetime import datetime, timezone

    if device.startswith("cuda"):
        import torch

        name = torch.cuda.get_device_name()
    else:
        name = cpu_name()
    stamp = datetime.now(timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    return {"device": name, "git": git_revision(), "date": stamp}


def short_revision(revision: str) -> str:
    """12 hex digits, keeping a `-dirty` mark."""
    return revision[:12] + ("-dirty" if revision.endswith("-dirty") else "")


def atomic_write_bytes(path: str | Path, data: bytes) -> None:
    """Write to a temp file in the same folder, fsync, then rename over `path`: a crash
    leaves either the old file or the new one, never half of one."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    for stale in path.parent.glob(f".{path.name}.*.tmp"):  # left by a killed writer
        stale.unlink(missing_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        os.fchmod(fd, 0o644 & ~_umask())  # as an ordinary file, not mkstemp's 0600
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except OSError as err:  # a full disk while writing names no file: name the one meant
        Path(tmp).unlink(missing_ok=True)
        if err.filename is None:
            raise OSError(err.errno, err.strerror or str(err), str(path)) from err
        raise
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def read_json(path: str | Path) -> Any:
    """A JSON record; a missing or corrupt file is one line naming it (ConfigError)."""
    from rl_mapping.config import ConfigError

    try:
        return json.loads(Path(path).read_text())
    except FileNotFoundError:
        raise ConfigError(f"{path}: no such file (the command that writes it names it)") from None
    except (json.JSONDecodeError, UnicodeDecodeError) as err:
        raise ConfigError(f"{path}: not valid JSON ({err})") from None


def write_json(path: str | Path, data: Any) -> None:
    atomic_write_bytes(path, (json.dumps(data, indent=1) + "\n").encode())


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


@contextmanager
def run_lock(run_dir: str | Path) -> Iterator[None]:
    """Hold `run_dir/.lock` while a run writes there: a second process training into the same
    dir fails at once instead of mixing its checkpoints and results with this one's."""
    import fcntl

    from rl_mapping.config import ConfigError

    path = Path(run_dir)
    path.mkdir(parents=True, exist_ok=True)
    with open(path / ".lock", "a+") as handle:
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            handle.seek(0)
            raise ConfigError(
                f"run dir {path} is in use by another run (pid {handle.read().strip() or '?'})"
            ) from None
        handle.seek(0)
        handle.truncate()
        handle.write(str(os.getpid()))
        handle.flush()
        try:
            yield
        finally:  # no lock file left behind, however the run ended (while still holding it)
            (path / ".lock").unlink(missing_ok=True)
            fcntl.flock(handle, fcntl.LOCK_UN)


def say(message: str, file=None) -> None:
    """Print a line for the user and keep it in the run's log (Hydra's `<job>.log` in the run
    dir, through `logging`)."""
    import logging
    import sys

    print(message, file=file or sys.stdout, flush=True)
    logging.getLogger("rl_mapping").info(message)


def duration(seconds: float) -> str:
    """A span in the unit a person reads: 42 s, 2.5 min, 3.1 h, 2.4 days."""
    if seconds < 90:
        return f"{seconds:.0f} s"
    if seconds < 90 * 60:
        return f"{seconds / 60:.1f} min"
    if seconds < 48 * 3600:
        return f"{seconds / 3600:.1f} h"
    return f"{seconds / 86400:.1f} days"


def busy_note() -> str:
    """ " (the machine is busy: load 6.3 on 2 cores; idle, it runs faster)" when the 1-minute
    load average is above the core count, else ""."""
    import os

    try:
        load, cores = os.getloadavg()[0], os.cpu_count() or 1
    except OSError:
        return ""
    if load <= cores:
        return ""
    return f" (the machine is busy: load {load:.1f} on {cores} cores; idle, it runs faster)"
