"""Checkpoints: atomic writes, safe loads, and the pick of the last good one.

A checkpoint is a plain dict of tensors, numbers, strings and lists, saved with `torch.save`
and loaded with `torch.load(weights_only=True)`, which refuses any pickled object that could
run code.
"""

from __future__ import annotations

import io
import re
from pathlib import Path
from typing import Any

import torch

from rl_mapping.runinfo import atomic_write_bytes

FORMAT = "rl-mapping/checkpoint-v1"
CHECKPOINT_DIR = "checkpoints"
FINAL = "final.pt"


class CheckpointError(ValueError):
    """A checkpoint that cannot be used; the message names the file."""


def save(path: str | Path, state: dict[str, Any]) -> None:
    buffer = io.BytesIO()
    torch.save({"format": FORMAT, **state}, buffer)
    atomic_write_bytes(path, buffer.getvalue())


def load(path: str | Path, map_location: str | torch.device = "cpu") -> dict[str, Any]:
    path = Path(path)
    if not path.is_file():
        raise CheckpointError(f"checkpoint {path} does not exist")
    try:
        state = torch.load(path, map_location=map_location, weights_only=True)
    except Exception as err:  # truncated, corrupt, or a pickle that is not plain data
        first = str(err).strip().splitlines()[0] if str(err).strip() else type(err).__name__
        raise CheckpointError(f"checkpoint {path} cannot be read: {first[:300]}") from None
    if not isinstance(state, dict) or state.get("format") != FORMAT:
        raise CheckpointError(f"checkpoint {path} is not an rl-mapping checkpoint ({FORMAT})")
    return state


def episode_path(run_dir: str | Path, episode: int) -> Path:
    return Path(run_dir) / CHECKPOINT_DIR / f"episode_{episode:09d}.pt"


def candidates(run_dir: str | Path) -> list[Path]:
    """Checkpoints of a run, newest first: the final one, then by episode."""
    folder = Path(run_dir) / CHECKPOINT_DIR
    numbered = sorted(
        (p for p in folder.glob("episode_*.pt") if re.fullmatch(r"episode_\d+\.pt", p.name)),
        reverse=True,
    )
    final = folder / FINAL
    return ([final] if final.is_file() else []) + numbered


def load_latest(run_dir: str | Path, map_location: str | torch.device = "cpu"):
    """The newest checkpoint of `run_dir` that loads, skipping (and reporting) broken ones.
    Returns (path, state) or (None, None) when the run has none."""
    for path in candidates(run_dir):
        try:
            return path, load(path, map_location)
        except CheckpointError as err:
            print(f"warning: {err}; falling back to the previous checkpoint")
    return None, None


def resolve(path: str | Path) -> Path:
    """A checkpoint file, or a run dir → its final (else newest) checkpoint."""
    path = Path(path)
    if path.is_dir():
        found = candidates(path)
        if not found:
            raise CheckpointError(f"run dir {path} has no checkpoints in {CHECKPOINT_DIR}/")
        return found[0]
    return path


SHIPPED_KEYS = ("config", "git", "model", "episode", "update", "history")


def export(run_dir: str | Path, dest: str | Path) -> Path:
    """Copy a run's final checkpoint without the optimizer state (a third of the size), to
    ship in git: `python -m rl_mapping.checkpoint RUN_DIR models/mlp`."""
    state = load(resolve(run_dir))
    out = Path(dest) / CHECKPOINT_DIR / FINAL
    save(out, {key: state[key] for key in SHIPPED_KEYS})
    return out


if __name__ == "__main__":
    import sys

    if len(sys.argv) != 3:
        raise SystemExit("usage: python -m rl_mapping.checkpoint RUN_DIR DEST_DIR")
    print(export(sys.argv[1], sys.argv[2]))
