"""What this machine has: the device a run asks for and the memory its buffers need. Checked
where the entry points start a run (config.py checks a config's own values only)."""

from __future__ import annotations

import os

import torch

from rl_mapping.config import ConfigError


def check_memory(nbytes: float, key: str, what: str) -> None:
    """Refuse, before allocating, a run whose largest buffers would not fit in this machine's
    memory (on the CPU; a GPU's own limit is met with torch's error)."""
    total = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    if nbytes > 0.8 * total:
        raise ConfigError(
            f"{key}: {what} would need {nbytes / 2**30:.1f} GiB, more than this machine's "
            f"{total / 2**30:.1f} GiB allows; lower it"
        )


def resolve_device(device: str) -> str:
    """`auto` picks CUDA when present."""

    if device == "auto":
        return "cuda" if torch.cuda.is_available() else "cpu"
    if device.startswith("cuda"):
        if not torch.cuda.is_available():
            raise ConfigError(
                f"device={device!r}: this torch ({torch.__version__}) sees no CUDA GPU; use "
                "device=cpu, or install a CUDA build (`make install TORCH=cuda`, README)"
            )
        index = int(device.split(":")[1]) if ":" in device else 0
        if index >= torch.cuda.device_count():
            raise ConfigError(
                f"device={device!r}: only {torch.cuda.device_count()} CUDA device(s) here"
            )
    return device


def checked_device(device: str | torch.device) -> torch.device:
    """`device` as a torch.device this machine has: cpu, or cuda[:n] with a GPU there (mps,
    meta or a typo are refused, naming what is allowed)."""
    try:
        found = torch.device(device)
    except (RuntimeError, TypeError):
        found = None
    if found is None or found.type not in ("cpu", "cuda"):
        raise ValueError(f"device={str(device)!r} is not allowed: cpu, cuda or cuda:<index>")
    if found.type == "cuda" and (
        not torch.cuda.is_available() or (found.index or 0) >= torch.cuda.device_count()
    ):
        raise ValueError(f"device={str(device)!r}: this torch sees no such CUDA GPU; use cpu")
    return found
