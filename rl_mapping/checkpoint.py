"""Checkpoints: atomic writes, safe loads, and the pick of the last good one.

A checkpoint is a plain dict of tensors, numbers, strings and lists, saved with `torch.save`
and loaded with `torch.load(weights_only=True)`, which refuses any pickled object that could
run code.
"""

from __future__ import annotations

import io
import re
from collections.abc import Sequence
from dataclasses import asdict
from pathlib import Path
from typing import Any

import torch

from rl_mapping.runinfo import atomic_write_bytes

# Train keys a resumed run may change: how long it runs and what it records, never what
# an update computes (a resumed run with another lr or γ would misreport its own history).
RESUMABLE_CHANGES = {
    "episodes",
    "resume",
    "progress",
    "checkpoint_every",
    "keep_checkpoints",
    "average_last",
    "image_every",
    "eval_episodes",
    "eval_every",
    "eval_maps",
    "eval_seed",
}

FORMAT = "rl-mapping/checkpoint-v1"
CHECKPOINT_DIR = "checkpoints"
FINAL = "final.pt"
AVERAGED = "averaged.pt"  # train.average_last: the agent of a run, when it has one


class CheckpointError(ValueError):
    """A checkpoint that cannot be used; the message names the file."""


def save(path: str | Path, state: dict[str, Any]) -> None:
    buffer = io.BytesIO()
    torch.save({"format": FORMAT, **state}, buffer)
    atomic_write_bytes(path, buffer.getvalue())


def load(path: str | Path, map_location: str | torch.device = "cpu") -> dict[str, Any]:
    path = Path(path)
    if not path.is_file():
        try:
            path.resolve(strict=True)
        except RuntimeError:  # a symlink loop
            raise CheckpointError(f"checkpoint {path} is a symlink loop") from None
        except OSError:
            raise CheckpointError(f"checkpoint {path} does not exist") from None
        raise CheckpointError(f"checkpoint {path} is not a file")
    try:
        state = torch.load(path, map_location=map_location, weights_only=True)
    except Exception as err:  # truncated, corrupt, or a pickle that is not plain data
        raise CheckpointError(f"checkpoint {path} cannot be read: {load_failure(err)}") from None
    if not isinstance(state, dict) or state.get("format") != FORMAT:
        raise CheckpointError(f"checkpoint {path} is not an rl-mapping checkpoint ({FORMAT})")
    missing = [key for key in ("config", "model", "episode") if key not in state]
    if missing:
        raise CheckpointError(f"checkpoint {path} lacks {', '.join(missing)}")
    bad = [k for k, v in state["model"].items() if v.is_floating_point() and not v.isfinite().all()]
    if bad:
        raise CheckpointError(f"checkpoint {path} has non-finite weights in {bad[0]}")
    return state


def load_failure(err: Exception) -> str:
    """The cause of a failed load in one line: for a refused pickle, the global it wanted
    (e.g. `posix.system`), without torch's advice to turn the safety check off."""
    text = str(err)
    found = re.search(r"Unsupported global: GLOBAL ([\w.]+)", text) or re.search(
        r"unsupported GLOBAL ([\w.]+)", text, re.I
    )
    if found:
        return f"it is a pickle that would load {found.group(1)}: refused, never run"
    first = text.strip().splitlines()[0] if text.strip() else type(err).__name__
    return first[:300]


def episode_path(run_dir: str | Path, episode: int) -> Path:
    return Path(run_dir) / CHECKPOINT_DIR / f"episode_{episode:09d}.pt"


def update_path(run_dir: str | Path, episode: int, update: int) -> Path:
    """A checkpoint taken after an update (a stop by signal), possibly mid-episode."""
    return Path(run_dir) / CHECKPOINT_DIR / f"episode_{episode:09d}_update_{update:09d}.pt"


NUMBERED = re.compile(r"episode_(\d+)(?:_update_(\d+))?\.pt")


def candidates(run_dir: str | Path) -> list[Path]:
    """Checkpoints of a run, newest first by the (episode, update) they were taken at,
    whatever their name: `final.pt` of a finished run that was then resumed to a larger
    budget is older than the checkpoints written after it. An episode checkpoint's update is
    not in its name: it sorts before a stop's checkpoint of the same episode; at equal
    points, final first."""
    folder = Path(run_dir) / CHECKPOINT_DIR
    found = []
    for p in folder.glob("episode_*.pt"):
        match = NUMBERED.fullmatch(p.name)
        if match:
            update = int(match.group(2)) if match.group(2) else -1
            found.append((int(match.group(1)), update, 0, p))
    final = folder / FINAL
    if final.is_file():
        found.append((*_point_of(final), 1, final))
    return [p for *_, p in sorted(found, key=lambda x: x[:3], reverse=True)]


def _point_of(path: Path) -> tuple[int, int]:
    """(episode, update) a checkpoint was taken at ((-1, -1) if unreadable: it sorts last)."""
    try:
        state = torch.load(path, map_location="cpu", weights_only=True, mmap=True)
        return int(state["episode"]), int(state.get("update", -1))
    except Exception:
        return -1, -1


def prune(run_dir: str | Path, keep: int) -> None:
    """Delete all but the newest `keep` episode checkpoints (0: keep all; final.pt stays)."""
    if keep <= 0:
        return
    numbered = [p for p in candidates(run_dir) if p.name != FINAL]
    for old in numbered[keep:]:
        old.unlink(missing_ok=True)


def load_latest(run_dir: str | Path, map_location: str | torch.device = "cpu"):
    """The newest checkpoint of `run_dir` that loads, skipping (and reporting) broken ones.
    Returns (path, state) or (None, None) when the run has none."""
    found = candidates(run_dir)
    for i, path in enumerate(found):
        try:
            return path, load(path, map_location)
        except CheckpointError as err:
            rest = (
                "falling back to the previous checkpoint"
                if i + 1 < len(found)
                else ("no other checkpoint to fall back to")
            )
            print(f"warning: {err}; {rest}")
    return None, None


def resolve(path: str | Path) -> Path:
    """A checkpoint file, or a run dir → its newest checkpoint (`candidates`)."""
    path = Path(path)
    if (path / CHECKPOINT_DIR / AVERAGED).is_file():
        return path / CHECKPOINT_DIR / AVERAGED
    if path.is_dir():
        found = candidates(path)
        if not found:
            raise CheckpointError(f"run dir {path} has no checkpoints in {CHECKPOINT_DIR}/")
        final = path / CHECKPOINT_DIR / FINAL
        if final.is_file() and _point_of(final) == (-1, -1):  # never an older one in silence
            older = next((p for p in found if p != final), None)
            hint = f"; to evaluate an older one, pass it: policy.path={older}" if older else ""
            raise CheckpointError(f"{final} is unreadable (truncated or corrupt){hint}")
        return found[0]
    return path


SHIPPED_KEYS = ("config", "git", "model", "episode", "update", "history", "averaged")


def export(run_dir: str | Path, dest: str | Path) -> Path:
    """Copy a run's final checkpoint without the optimizer state (a third of the size), to
    ship in git: `python -m rl_mapping.checkpoint RUN_DIR models/mlp`."""
    state = load(resolve(run_dir))
    out = Path(dest) / CHECKPOINT_DIR / FINAL
    save(out, {key: state[key] for key in SHIPPED_KEYS if key in state})
    return out


def check_same_config(saved: dict, current: dict, path) -> None:
    """Refuse a saved config of another run than `current` (to resume, or to average with):
    env, arch, learner, seed and update settings must be equal (only RESUMABLE_CHANGES may
    differ). The saved config is completed with today's defaults (keys added since)."""
    from rl_mapping.compose import validate
    from rl_mapping.config import ConfigError, TrainApp

    try:
        saved = asdict(validate(saved, TrainApp))
    except ConfigError as err:
        raise CheckpointError(f"checkpoint {path} holds a bad config: {err}") from None
    for group in ("env", "arch", "algo", "train"):
        for key, value in current[group].items():
            if group == "train" and key in RESUMABLE_CHANGES:
                continue
            old = saved.get(group, {}).get(key)
            if old != value:
                raise CheckpointError(
                    f"checkpoint {path} has {group}.{key}={old!r} but this run has {value!r}: "
                    "a resumed run must compute its updates as before (start a new run)"
                )
    if saved.get("seed") != current["seed"]:
        raise CheckpointError(
            f"checkpoint {path} has seed={saved.get('seed')!r} but this run has {current['seed']!r}"
        )


def average_run(run_dir: str | Path, last: int) -> Path | None:
    """`train.average_last`: the newest `last` saves of a run averaged into its
    checkpoints/averaged.pt, which is returned; None when there is none to write (0, or a run
    too short to have saved twice). A stale averaged.pt from an earlier end is removed."""
    out = Path(run_dir) / CHECKPOINT_DIR / AVERAGED
    out.unlink(missing_ok=True)
    saves = candidates(run_dir)[:last]
    if last and len(saves) < last:  # a smoke run: say so, and average what there is
        kept = "averaging those" if len(saves) >= 2 else "its agent is its final weights"
        print(
            f"warning: train.average_last={last} but run {run_dir} saved {len(saves)} time(s) "
            f"(train.checkpoint_every, train.keep_checkpoints): {kept}"
        )
    return average(saves[::-1], out) if len(saves) >= 2 else None


def average(files: Sequence[str | Path], out: str | Path) -> Path:
    """One run's saved nets averaged weight by weight (tail averaging: the last saves of a
    run sit in one basin, and their mean acts like their ensemble at one net's cost), written
    to `out` with the last file's config and record and the episodes averaged. Files of other
    configs, or integer buffers that differ, are refused."""
    states = [load(file) for file in files]
    if len(states) < 2:
        raise CheckpointError(f"average needs two checkpoints or more, got {len(states)}")
    last = states[-1]

    from rl_mapping.compose import validate
    from rl_mapping.config import TrainApp

    # one run: what a resume of the last save would accept (its length and records may differ)
    current = asdict(validate(last["config"], TrainApp))
    for file, state in zip(files, states, strict=True):
        try:
            check_same_config(state["config"], current, file)
        except CheckpointError as err:
            raise CheckpointError(f"cannot average with {files[-1]}: {err}") from None
        if state["model"].keys() != last["model"].keys():
            raise CheckpointError(f"checkpoint {file} holds other weights than {files[-1]}")
    model = {}
    for key, value in last["model"].items():
        values = [state["model"][key] for state in states]
        if value.is_floating_point():
            model[key] = torch.stack(values).mean(0)
        elif all(torch.equal(v, value) for v in values):
            model[key] = value
        else:
            raise CheckpointError(f"checkpoints differ in {key}, which cannot be averaged")
    shipped = {key: last[key] for key in SHIPPED_KEYS if key in last}
    save(out, {**shipped, "model": model, "averaged": [int(s["episode"]) for s in states]})
    return Path(out)


if __name__ == "__main__":
    import sys

    if len(sys.argv) != 3:
        raise SystemExit("usage: python -m rl_mapping.checkpoint RUN_DIR DEST_DIR")
    print(export(sys.argv[1], sys.argv[2]))
