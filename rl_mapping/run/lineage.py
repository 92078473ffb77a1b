"""A run's lineage: a run started from other weights (`algo.init`, a carried-on recipe, expert
iteration from a student) counts their training as its own. Each start's record (its
eval.json) names the weights it started from in turn, so a recipe carried on twice counts
both starts, each once; these functions read those records.
"""

from __future__ import annotations

import json
from pathlib import Path

from rl_mapping.runinfo import REPO


def carried_from(run: dict) -> dict | None:
    """The record (eval.json) of the weights `run` started from (`algo.init`, a run dir),
    None when it started from nothing: a carried-on recipe counts its start's training."""
    init = (run.get("config") or {}).get("algo", {}).get("init")
    if not init:
        return None
    record = (REPO / init if not Path(init).is_absolute() else Path(init)) / "eval.json"
    if not record.is_file():
        raise SystemExit(f"{record} is missing: the seconds of the weights this run started from")
    return json.loads(record.read_text())


def lineage(run: dict) -> list[dict]:
    """The records of the weights `run` started from, nearest first: a recipe carried on
    twice has two (each start's record names its own `algo.init`)."""
    starts, start = [], carried_from(run)
    while start is not None:
        starts.append(start)
        start = carried_from(start)
    return starts


def inherited_seconds(run: dict) -> float:
    """The training seconds of every weight `run` started from (0 when from nothing)."""
    return float(sum(start["train_seconds"] for start in lineage(run)))


def whole_curve(run: dict, with_start: bool = False) -> list[dict]:
    """`run`'s validation curve counted from nothing: a carried-on run's episodes and
    training seconds shifted by those of the weights it started from (`with_start`: those
    starts' own curves first, each shifted by its own starts)."""
    curve, episodes, seconds = [], 0, 0.0
    for record in [*lineage(run)[::-1], run]:
        if with_start or record is run:
            curve += [
                {
                    **e,
                    "episode": e["episode"] + episodes,
                    "train_seconds": e["train_seconds"] + seconds,
                }
                for e in record.get("evals") or []
            ]
        episodes += record.get("episodes_trained", 0)
        seconds += record.get("train_seconds", 0.0)
    return curve
